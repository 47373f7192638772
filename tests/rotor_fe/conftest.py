"""Fixtures of the rotor_fe tests: the reference rotor (``reference_system`` is shared)."""

from __future__ import annotations

import pytest

from rotor_fe.parameters import OperatingPoint, RotorModel


@pytest.fixture(scope="session")
def reference(reference_model) -> tuple[RotorModel, OperatingPoint]:
    """(RotorModel, OperatingPoint) of the reference MSDS."""
    return reference_model.rotor, reference_model.operation


@pytest.fixture(scope="session")
def reference_rotor(reference_model) -> RotorModel:
    """The reference RotorModel."""
    return reference_model.rotor
