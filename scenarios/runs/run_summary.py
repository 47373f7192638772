"""The summary of one run: what ran and how it ended (:func:`base_summary`, written at
once), then the analysis of its record (:func:`add_analysis`); :func:`summarise` both.
"""

from __future__ import annotations

import dataclasses
import math
import platform
from typing import Any

from fmus.model_data.model import MSDSModel
from scenarios.analysis.iso14839 import vibration_zones
from scenarios.analysis.run_analysis import RunAnalysis, analyse_run
from scenarios.cosim.master.records import MasterResult
from scenarios.cosim.master.supervision import limit_cycle_verdict
from scenarios.runs.scenario_file import Scenario
from scenarios.runs.units_setup import controller_parameters, start_speeds

__all__ = ["add_analysis", "base_summary", "summarise"]


def summarise(scenario: Scenario, model: MSDSModel, amb_model: str, backend: str,
              result: MasterResult, stiffness: dict[str, dict[str, float]]
              ) -> tuple[dict[str, Any], RunAnalysis | None]:
    """The run's ``summary.json`` (plain JSON values) and its analysis (None if no speed)."""
    summary = base_summary(scenario, model, amb_model, backend, result, stiffness)
    return summary, add_analysis(summary, scenario, model, result)


def base_summary(scenario: Scenario, model: MSDSModel, amb_model: str, backend: str,
                 result: MasterResult, stiffness: dict[str, dict[str, float]]
                 ) -> dict[str, Any]:
    """What ran and how it ended (settings, verdict, cost): no analysis of the record,
    so it is written at once."""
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
    if result.clamped_commands:  # an external controller beyond the limit, named
        summary["clamped_commands"] = result.clamped_commands
    return summary


def add_analysis(summary: dict[str, Any], scenario: Scenario, model: MSDSModel,
                 result: MasterResult) -> RunAnalysis | None:
    """Add the record's ISO 14839-2 zones and analysis to ``summary``; return the
    analysis (None if no speed)."""
    sim = scenario.simulation
    wi, ratio = start_speeds(scenario, model)
    wo = ratio * wi
    pid = controller_parameters(model, scenario)
    series = result.series
    clearance = sim.touchdown_clearance_ratio * model.amb.air_gap_m
    analysis = None
    if wi != 0.0 and wo != 0.0 and series.t_s.size > 1:
        analysis = analyse_run(series, abs(wi) / (2 * math.pi), abs(wo) / (2 * math.pi),
                               scenario.analysis, current_limit_a=pid.current_limit_a)
    summary["iso14839_2"] = vibration_zones(
        series, clearance, steady_from_s=None if analysis is None else analysis.steady.fit_start_s)
    if analysis is not None:
        summary["analysis"] = analysis.to_dict()
        cycle = analysis.limit_cycle
        if cycle is not None and result.verdict.status == "stable":
            summary["verdict"] = limit_cycle_verdict(
                *cycle, pid.current_limit_a, analysis.steady.fit_start_s,
                analysis.steady.fit_stop_s).to_dict()
    return analysis
