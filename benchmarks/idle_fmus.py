"""FMUs with the units' variables and a step that does nothing: the FMI boundary alone.

:func:`build_idle_fmus` writes one FMU script per unit (``IdleDualRotor``, ``IdleAMB``,
``IdleController``) from :data:`SCRIPT` and builds them with
:func:`fmus.build.build_script_fmus`, exactly as the units' FMUs are built. Their
variables (ports, causalities, start values) are the unit's; ``fmi2DoStep`` does no
arithmetic, so through the master they cost what the boundary costs: fmpy's ctypes
calls, the shim, pythonfmu's C++ to Python, the slave wrapper. Used by
``bench_cosim.py``.
"""

from __future__ import annotations

from pathlib import Path

from fmus.build import build_script_fmus

__all__ = ["IDLE_UNITS", "SCRIPT", "build_idle_fmus"]

#: Model identifier -> (module, unit class) of the unit it mirrors.
IDLE_UNITS = {"IdleDualRotor": ("fmus.dual_rotor_unit", "DualRotorUnit"),
              "IdleAMB": ("fmus.amb_unit", "AMBUnit"),
              "IdleController": ("fmus.controller_unit", "ControllerUnit")}

#: The FMU script; it begins like ``fmus/fmu_amb.py`` (the bootstrap).
SCRIPT = '''"""FMU script of {model}: {unit} with an idle step (benchmarks/idle_fmus.py)."""

import ctypes
import os

ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))  # see fmus/fmu_bootstrap.py

import msds_fmu_bootstrap  # noqa: E402

msds_fmu_bootstrap.prepare_packages(os.path.dirname(os.path.abspath(__file__)), __name__)

from fmus import slave  # noqa: E402
from {module} import {unit}  # noqa: E402


class _Idle({unit}):
    def do_step(self, time_s, step_s):
        """Nothing: the outputs keep their initial values."""


class {model}(slave.UnitSlave):
    """The {unit}'s variables, an idle step."""

    unit_class = _Idle
    model_text = "Benchmark only: the {unit}'s variables with a step that does nothing."
'''


def build_idle_fmus(folder: Path) -> dict[str, Path]:
    """Write the three scripts into ``folder`` and build their FMUs there; returns
    model identifier -> ``.fmu``."""
    folder = Path(folder)
    scripts = {}
    for model, (module, unit) in IDLE_UNITS.items():
        path = folder / f"fmu_{model.lower()}.py"
        path.write_text(SCRIPT.format(model=model, module=module, unit=unit))
        scripts[model] = path
    return build_script_fmus(scripts, folder / "fmus")
