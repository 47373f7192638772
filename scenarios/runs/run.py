"""One scenario, end to end: open the units, run the master, judge, write the results.

For each AMB model of the scenario, :func:`run_scenario` writes into
``<out>/<amb_model>/``:

- ``timeseries.csv``: every recorded channel (``unit.variable (unit)``);
- ``summary.json``: settings, verdict, steady-state amplitudes, the disk-1
  components m f_o ± n f_i, current peaks, k_i and k_s of each AMB, wall time;
- the figures of :func:`scenarios.analysis.run_figures.write_run_figures`;

and ``<out>/summary.json`` with one entry per model. What was computed before a
touchdown or a failure is written too.
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fmus.model_data.model import MSDSModel, load_model
from scenarios.analysis.run_analysis import RunAnalysis, analyse_run
from scenarios.cosim.master import CoSimulation, MasterResult, MasterSettings
from scenarios.cosim.system_description import SystemDescription, load_system
from scenarios.runs.scenario_file import Scenario
from scenarios.runs.units_setup import (
    build_needed_fmus,
    check_fmu_files,
    close_all,
    controller_parameters,
    open_units,
    operation_signals,
    start_speeds,
)

__all__ = ["ModelRun", "prepare", "run_model", "run_scenario"]


@dataclass(frozen=True)
class ModelRun:
    """A finished run of one AMB model."""

    amb_model: str
    backend: str
    result: MasterResult
    summary: dict[str, Any]


def prepare(scenario: Scenario) -> tuple[MSDSModel, SystemDescription]:
    """The model and the system description (with the scenario's unit replacements)."""
    model = load_model(scenario.model_path())
    system = load_system(scenario.system_path()).replace_units(scenario.units)
    return model, system


def master_settings(scenario: Scenario, model: MSDSModel) -> MasterSettings:
    """The master's settings for a scenario."""
    sim = scenario.simulation
    return MasterSettings(
        step_s=sim.step_s, n_steps=sim.n_steps, record_every=sim.record_every,
        coupling=sim.coupling, order=sim.order,
        clearance_m=sim.touchdown_clearance_ratio * model.amb.air_gap_m,
        current_limit_a=controller_parameters(model, scenario).current_limit_a,
        saturation_hold_s=sim.saturation_hold_s,
    )


def _stiffness(handles: dict[str, Any], system: SystemDescription) -> dict[str, dict[str, float]]:
    found = {}
    for name, spec in system.units.items():
        if spec.role != "amb":
            continue
        handle = handles[name]
        if "k_i" in handle.variables and "k_s" in handle.variables:
            found[name] = {"k_i_n_a": float(handle.get_value("k_i")),
                           "k_s_n_m": float(handle.get_value("k_s"))}
    return found


def run_model(scenario: Scenario, amb_model: str, backend: str, model: MSDSModel,
              system: SystemDescription, progress: Any = None,
              fmu_dir: Path | None = None) -> tuple[MasterResult, dict[str, dict[str, float]]]:
    """Run one AMB model; the units are always freed.

    Returns
    -------
    result : MasterResult
    stiffness : dict
        k_i (N/A) and k_s (N/m) at the centre of each AMB unit that reports them.
    """
    handles = open_units(system, scenario, model, amb_model, backend, fmu_dir)
    try:
        cosim = CoSimulation(system, handles, operation_signals(scenario, model),
                             master_settings(scenario, model))
        result = cosim.run(progress)
        stiffness = _stiffness(handles, system) if result.verdict.status != "failed" else {}
    finally:
        close_all(handles)
    return result, stiffness


def summarise(scenario: Scenario, model: MSDSModel, amb_model: str, backend: str,
              result: MasterResult, stiffness: dict[str, dict[str, float]]
              ) -> tuple[dict[str, Any], RunAnalysis | None]:
    """The run's ``summary.json`` (plain JSON values) and its analysis (None if no speed)."""
    sim = scenario.simulation
    wi, ratio = start_speeds(scenario, model)
    wo = ratio * wi
    pid = controller_parameters(model, scenario)
    summary: dict[str, Any] = {
        "scenario": scenario.info.name,
        "scenario_file": scenario.source,
        "backend": backend,
        "amb_model": amb_model,
        "coupling": sim.coupling,
        "step_s": sim.step_s,
        "stop_time_s": sim.stop_time_s,
        "simulated_time_s": result.steps * sim.step_s,
        "omega_inner_rad_s": wi,
        "omega_outer_rad_s": wo,
        "run_up_to_rad_s": scenario.operation.run_up_to_rad_s,
        "f_inner_hz": abs(wi) / (2 * math.pi),
        "f_outer_hz": abs(wo) / (2 * math.pi),
        "load": {"disk": scenario.load.disk, "force_n": scenario.load.force_n,
                 "direction_rad": scenario.load.direction_rad,
                 "ramp_time_s": scenario.load.ramp_time_s},
        "controller": dataclasses.asdict(pid),
        "verdict": result.verdict.to_dict(),
        "amb_stiffness_at_centre": stiffness,
        "wall_time_s": result.wall_time_s,
        "macro_step_us": result.macro_step_us,
        "steps": result.steps,
        "host": {"python": platform.python_version(), "machine": platform.machine()},
    }
    series = result.series
    analysis = None
    if wi != 0.0 and wo != 0.0 and series.t_s.size > 1:
        analysis = analyse_run(series, abs(wi) / (2 * math.pi), abs(wo) / (2 * math.pi),
                               scenario.analysis, current_limit_a=pid.current_limit_a)
        summary["analysis"] = analysis.to_dict()
    return summary, analysis


def run_scenario(scenario: Scenario, out_dir: Path, backend: str | None = None,
                 show_progress: bool = True, fmu_dir: Path | None = None) -> list[ModelRun]:
    """Run every AMB model of a scenario and write the results (see module docstring)."""
    from amb_nmcm.capacity import bearing_capacity_curves
    from scenarios.analysis.run_figures import write_run_figures
    from scenarios.runs.progress import progress_bar

    backend = backend or scenario.simulation.backend
    model, system = prepare(scenario)
    build_needed_fmus(system, backend, fmu_dir)
    check_fmu_files(system, scenario)  # a bad FMU is refused before anything is written
    out_dir.mkdir(parents=True, exist_ok=True)
    curves = bearing_capacity_curves(model.amb)
    runs = []
    for amb_model in scenario.info.amb_models:
        label = f"{scenario.info.name} [{amb_model}, {backend}]"
        with progress_bar(scenario.simulation.n_steps, label, show_progress) as bar:
            result, stiffness = run_model(scenario, amb_model, backend, model, system,
                                          bar.update_to, fmu_dir)
            bar.update_to(result.steps)
        t0 = time.perf_counter()
        summary, analysis = summarise(scenario, model, amb_model, backend, result, stiffness)
        folder = out_dir / amb_model
        folder.mkdir(parents=True, exist_ok=True)
        result.series.write_csv(folder / "timeseries.csv")
        if analysis is not None:
            figures = write_run_figures(
                result.series, analysis, folder, capacity_curves=curves,
                clearance_m=scenario.simulation.touchdown_clearance_ratio * model.amb.air_gap_m,
                current_limit_a=summary["controller"]["current_limit_a"])
            summary["figures"] = [p.name for p in figures]
        summary["postprocessing_s"] = time.perf_counter() - t0
        (folder / "summary.json").write_text(json.dumps(summary, indent=2))
        runs.append(ModelRun(amb_model, backend, result, summary))
    combined = {r.amb_model: r.summary for r in runs}
    (out_dir / "summary.json").write_text(json.dumps(combined, indent=2))
    return runs
