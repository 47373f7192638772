"""FMU script of the DualRotor FMU (pythonfmu): :class:`fmus.dual_rotor_unit.DualRotorUnit`.

Built by :func:`fmus.build.build_fmus`; imported by module name from the FMU's
``resources`` folder at run time, so its name is unique among the three FMU scripts.
The two pythonfmu work-arounds of :mod:`fmus.fmu_bootstrap` come first.
"""

from __future__ import annotations

import ctypes
import os

ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))  # see fmus/fmu_bootstrap.py

import msds_fmu_bootstrap  # noqa: E402  (fmus/fmu_bootstrap.py, at the resources root)

msds_fmu_bootstrap.prepare_packages(os.path.dirname(os.path.abspath(__file__)), __name__)

from fmus import slave  # noqa: E402
from fmus.dual_rotor_unit import DualRotorUnit  # noqa: E402

__all__ = ["DualRotor"]


class DualRotor(slave.UnitSlave):
    """The DualRotor co-simulation slave."""

    unit_class = DualRotorUnit
    variable_step = False
    model_text = (
        "Finite-element model of the magnetically suspended dual rotor (inner and outer "
        "rotor joined by an inter-shaft bearing, Euler-Bernoulli beams, gyroscopic effects "
        "and disk unbalance) integrated with Newmark-beta at a fixed communication step. "
        "Inputs: the x, y forces of the three AMBs on the rotor (N), the two rotor speeds "
        "(rad/s) and a static disk load (N), held over each step; with amb_coupling = "
        "\"jacobian\" (the default) also the AMBs' and the controller's interface laws, "
        "applied at the rotor's own state (connect them; \"force\" applies the forces as "
        "given). Outputs: the x, y "
        "displacements (m) at the three AMB sensor locations, the four disks and both ends "
        "of the inter-shaft bearing, and the two rotor angles (rad). The model data ship in "
        "the FMU (parameter model_file selects another file). Runs Python code. The kernels "
        "are compiled ahead of time: needs Python 3.11 with numpy at run time (environment "
        "variables MSDS_FMU_PYTHON and MSDS_FMU_PACKAGES point it at another Python 3.11 "
        "and package folder)."
    )
