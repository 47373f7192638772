"""Nonlinear magnetic-circuit (NMCM) and linearised force laws of the radial AMBs.

Physics only (no FMI). Paper §2.1 (Eq. 1–4, Figs 3–5); the NMCM follows Wang et
al., IET Electr. Power Appl. 2017, 11, 1548–1557, reconstructed as a magnetic
equivalent circuit with Roters-style flux-tube permeances.

Typical use::

    from amb_nmcm import make_force_law, linearize
    from fmus.model_data.amb_section import load_amb
    params = load_amb()                      # the [amb] table of the model file
    law = make_force_law(params)             # params.model: "nmcm" | "linear"
    fx, fy = law.forces(1e-5, 0.0, 0.5, 0.0)
    k_i, k_s = linearize(law)

Plotting lives in :mod:`amb_nmcm.capacity_plot` (imports matplotlib).
"""

from amb_nmcm.capacity import BearingCapacityCurves, bearing_capacity_curves
from amb_nmcm.errors import OperatingPointError, ParameterError
from amb_nmcm.force_interface import BearingEvaluation, ForceLaw
from amb_nmcm.force_law import linearize, make_force_law
from amb_nmcm.linear_law import LinearForceLaw, linear_coefficients
from amb_nmcm.nmcm_law import NMCMForceLaw
from amb_nmcm.parameters import MODELS, MU_0, AMBParameters, NMCMGeometry, SteelBHCurve

__all__ = [
    "MODELS",
    "MU_0",
    "AMBParameters",
    "BearingCapacityCurves",
    "BearingEvaluation",
    "ForceLaw",
    "LinearForceLaw",
    "NMCMForceLaw",
    "NMCMGeometry",
    "OperatingPointError",
    "ParameterError",
    "SteelBHCurve",
    "bearing_capacity_curves",
    "linear_coefficients",
    "linearize",
    "make_force_law",
]
