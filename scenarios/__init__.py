"""Everything above the units: scenario files and the layers that run and study them.

The TOML files here are data: ``fig10_loaded.toml`` (the default scenario),
``fig9_unloaded.toml`` and ``systems/conventional_msds.toml`` (the units and their
connections). The code is in one sub-package per role, each importing only those
listed before it (a test in ``tests/test_layering.py`` enforces it):

- :mod:`scenarios.cosim`: the co-simulation engine (system description, unit handles,
  master, recorder);
- :mod:`scenarios.analysis`: the analysis of one recorded run (steady state, harmonics,
  figures);
- :mod:`scenarios.runs`: one scenario end to end (scenario file, unit set-up, results
  folder);
- :mod:`scenarios.sweeps`: the resumable, parallel sweep engine;
- :mod:`scenarios.studies`: the paper's studies, the physics report, reference runs;
- :mod:`scenarios.cli`: the ``msds`` command.

Below all of them: :mod:`fmus` (the units) and the physics packages; none of those
imports :mod:`scenarios`.

The public Python API is imported from here (and only what :data:`__all__` lists is
promised; everything below stays importable)::

    from scenarios import load_scenario, run, sweep, sensitivity, export_ssp, build_fmus

    result = run(load_scenario("scenarios/fig9_unloaded.toml"), "out/fig9")
    result["nmcm"].channel("rotor.x_disk1")  # m
"""

from __future__ import annotations

import importlib
from typing import Any

#: The public Python API: name -> the module that defines it. Imported on first use
#: (PEP 562), so ``import scenarios`` stays cheap and sets nothing up.
_PUBLIC = {
    "load_scenario": "scenarios.runs.scenario_file",
    "Scenario": "scenarios.runs.scenario_file",
    "run": "scenarios.runs.run_result",
    "RunResult": "scenarios.runs.run_result",
    "ModelResult": "scenarios.runs.run_result",
    "StopRequest": "scenarios.runs.interruption",
    "export_ssp": "scenarios.runs.ssp_export",
    "sweep": "scenarios.studies.parameter_sweep",
    "SweepResult": "scenarios.studies.parameter_sweep",
    "sensitivity": "scenarios.studies.sensitivity_api",
    "SensitivityResult": "scenarios.studies.sensitivity_api",
    "SensitivitySettings": "scenarios.studies.sensitivity_study",
    "build_fmus": "fmus.build",
    "build_standalone_fmus": "fmus.standalone.build",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str) -> Any:
    if name not in _PUBLIC:
        raise AttributeError(f"module 'scenarios' has no attribute {name!r}; the public "
                             f"API is: {', '.join(__all__)}")
    return getattr(importlib.import_module(_PUBLIC[name]), name)


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
