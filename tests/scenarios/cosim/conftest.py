"""Fixtures of the SSP tests: the FMUs (built-in, PIDBoard, OperationSignals) built once."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def ssp_fmu_dir(tmp_path_factory) -> Path:
    """A build folder with every FMU of ``fmus.build`` (built once per session)."""
    from fmus.build import build_fmus

    dest = tmp_path_factory.mktemp("ssp_fmus")
    build_fmus(dest)
    return dest
