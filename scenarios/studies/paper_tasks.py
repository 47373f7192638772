"""The tasks of ``msds paper``, as picklable functions of a JSON payload.

One entry point, :func:`paper_task`, so that a single sweep (local processes or a Dask
cluster) runs every kind of work of the paper's studies:

``point``     a scenario point reduced to spectra and components (:func:`run_point`);
``scenario``  a whole scenario run with its files and figures (the Figs 9-12 cases);
``run_up``    a run-up of omega_i, returning a decimated time history for its waterfall.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.sweeps.point import json_ready, run_point, scenario_with

__all__ = ["paper_task", "run_up_task", "scenario_task"]


def scenario_task(payload: dict[str, Any]) -> dict[str, Any]:
    """Run a scenario file into ``payload["out_dir"]``; return its summaries."""
    from scenarios.runs.run import run_scenario
    from scenarios.runs.scenario_file import load_scenario

    scenario = scenario_with(load_scenario(payload["scenario_file"]),
                             payload.get("overrides", {}))
    runs = run_scenario(scenario, Path(payload["out_dir"]), payload.get("backend", "native"),
                        show_progress=False)
    return json_ready({r.amb_model: r.summary for r in runs})


def run_up_task(payload: dict[str, Any]) -> dict[str, Any]:
    """A run-up: omega_i(t), x and y of disk 1 and disk 4, every ``decimate``-th step."""
    from scenarios.runs.run import prepare, run_model
    from scenarios.runs.scenario_file import load_scenario

    t0 = time.perf_counter()
    scenario = scenario_with(load_scenario(payload["scenario_file"]), payload["overrides"])
    model, system = prepare(scenario)
    result, _ = run_model(scenario, payload["amb_model"], payload.get("backend", "native"),
                          model, system)
    s = result.series
    k = int(payload.get("decimate", 2))
    out = {"t_s": s.t_s[::k], "omega_inner_rad_s": s.channel("operation.omega_inner")[::k]}
    for name in ("x_disk1", "y_disk1", "x_disk4", "y_disk4"):
        out[name] = s.channel(f"rotor.{name}")[::k]
    return json_ready({
        "amb_model": payload["amb_model"], "verdict": result.verdict.to_dict(),
        "speed_ratio": float(s.channel("operation.omega_outer")[0]
                             / s.channel("operation.omega_inner")[0]),
        "series": {key: np.asarray(v).tolist() for key, v in out.items()},
        "wall_time_s": time.perf_counter() - t0,
    })


def paper_task(payload: dict[str, Any]) -> dict[str, Any]:
    """Dispatch on ``payload["kind"]``: ``point``, ``scenario`` or ``run_up``."""
    kind = payload.get("kind", "point")
    if kind == "point":
        return run_point(payload)
    if kind == "scenario":
        return scenario_task(payload)
    if kind == "run_up":
        return run_up_task(payload)
    raise ValueError(f"paper task kind must be point, scenario or run_up, got {kind!r}")
