"""Parameter sets shared by the amb_nmcm tests (imported, not a conftest)."""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from pathlib import Path

from amb_nmcm import AMBParameters
from fmus.model_data.model import load_model

REFERENCE_TOML = Path(__file__).parents[2] / "fmus" / "model_data" / "reference_msds.toml"


@cache
def reference_parameters() -> AMBParameters:
    """The reference AMB of the project's model file (full NMCM)."""
    return load_model(REFERENCE_TOML).amb


def ideal_parameters() -> AMBParameters:
    """Leakage off, fringing off, infinite iron permeability."""
    return replace(reference_parameters(), leakage_enabled=False, fringing_enabled=False,
                   saturation_enabled=False)
