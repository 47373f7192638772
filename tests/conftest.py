"""Fixtures shared by the test packages: the reference model and its assembled rotor."""

import pytest

from fmus.model_data.model import load_model
from rotor_fe.assembly import assemble


@pytest.fixture(scope="session")
def reference_model():
    """The shipped reference MSDS model."""
    return load_model()


@pytest.fixture(scope="session")
def reference_system(reference_model):
    """The reference rotor assembled with the paper's 9-node mesh."""
    return assemble(reference_model.rotor)


@pytest.fixture(scope="session")
def reference_loop(reference_model, reference_system):
    """The conventional MSDS (Eq. 4 AMBs, the paper's PID) of the reference model."""
    return reference_model.conventional_loop(reference_system)


@pytest.fixture(scope="session")
def eq4_gains(reference_model):
    """(k_i, k_s) of Eq. 4 for the reference AMB (N/A, N/m)."""
    from amb_nmcm.linear_law import linear_coefficients

    return linear_coefficients(reference_model.amb)
