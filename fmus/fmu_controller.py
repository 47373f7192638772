"""FMU script of the Controller FMU (pythonfmu): :class:`fmus.controller_unit.ControllerUnit`.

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
from fmus.controller_unit import ControllerUnit  # noqa: E402

__all__ = ["Controller"]


class Controller(slave.UnitSlave):
    """The Controller co-simulation slave."""

    unit_class = ControllerUnit
    model_text = (
        "Digital six-axis AMB controller board: one discrete (Tustin) PID per axis on the "
        "sensor voltage, with filtered derivative, amplifier gain, current limit and "
        "conditional-integration anti-windup, sampled every sample_time (default 2.5e-5 s) "
        "with the current held between samples. Inputs: the six measured journal "
        "displacements x, y at AMB 1-3 (m). Outputs: the six control currents (A). "
        "Parameters: gains, derivative filter, sensor and amplifier gains, current limit, "
        "sample time. Runs Python code. The kernels are compiled ahead of time: needs "
        "Python 3.11 with numpy at run time (environment variables MSDS_FMU_PYTHON and "
        "MSDS_FMU_PACKAGES point it at another Python 3.11 and package folder)."
    )
