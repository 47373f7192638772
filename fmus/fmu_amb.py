"""FMU script of the AMB FMU (pythonfmu): :class:`fmus.amb_unit.AMBUnit`.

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
from fmus.amb_unit import AMBUnit  # noqa: E402

__all__ = ["AMB"]


class AMB(slave.UnitSlave):
    """The AMB co-simulation slave (one instance per bearing)."""

    unit_class = AMBUnit
    model_text = (
        "One eight-pole radial active magnetic bearing: the force on the rotor from the "
        "nonlinear magnetic circuit method (leakage, fringing, iron saturation, eccentric "
        "rotor), from the linearised law or from the FEM force table, parameter model = "
        "\"nmcm\" | \"linear\" | \"fem-map\". "
        "Memoryless: the outputs follow the inputs of the step. Inputs: journal position x, "
        "y (m) and control currents i_x, i_y (A). Outputs: force fx, fy (N), the four pole "
        "pairs' coil currents (A) and gap flux densities (T); calculated parameters: the "
        "current and displacement stiffness k_i (N/A) and k_s (N/m) at the centre. The "
        "bearing data of the shipped model file are the parameter defaults. Runs Python "
        "code. The kernels are compiled ahead of time: needs Python 3.11 with numpy at run "
        "time, and scipy for model = \"fem-map\" (environment variables MSDS_FMU_PYTHON and "
        "MSDS_FMU_PACKAGES point it at another Python 3.11 and package folder)."
    )
