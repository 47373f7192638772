"""One point of a parameter sweep: a scenario with some fields replaced, run and reduced.

A point's payload (JSON) names the scenario file, the replaced fields as dotted
names of the scenario file (``load.force_n``, ``operation.omega_inner_rad_s``,
``controller.kp``, ``simulation.stop_time_s`` ...), the AMB model and the backend.
:func:`run_point` runs it and returns a compact, JSON-ready result: the verdict, the
judged steady state, the probe amplitudes, the fitted components of disks 1 and 4,
their windowed spectra up to ``spectrum_max_hz`` and the control-current peaks -- what
the waterfalls, trends and stability studies need, without the time series.
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from pathlib import Path
from typing import Any

import numpy as np

from fmus.model_data.records import ModelFileError, build_record
from scenarios.runs.scenario_digest import scenario_digest
from scenarios.runs.scenario_file import Scenario, load_scenario

__all__ = ["json_ready", "point_key", "point_payload", "run_point", "scenario_digest",
           "scenario_with"]

#: Scenario tables a sweep may change, and the Scenario field holding each.
_TABLES = {"scenario": "info", "operation": "operation", "load": "load",
           "controller": "controller", "simulation": "simulation", "analysis": "analysis",
           "injection": "injection"}
#: Probes whose spectra and components a point keeps.
SPECTRUM_PROBES = ("disk1", "disk4")


def scenario_with(scenario: Scenario, overrides: dict[str, Any]) -> Scenario:
    """A copy of ``scenario`` with dotted fields replaced, checked like the file.

    Raises
    ------
    ModelFileError
        Unknown table or field, or a value the record rejects; names the field.
    """
    name = Path(scenario.source).name
    by_table: dict[str, dict[str, Any]] = {}
    for dotted, value in overrides.items():
        table, _, field = dotted.partition(".")
        if table not in _TABLES or not field:
            raise ModelFileError(f"{name}: {dotted}: a swept parameter is <table>.<field> with "
                                 f"table one of {', '.join(_TABLES)}")
        by_table.setdefault(table, {})[field] = value
    records: dict[str, Any] = {}
    for table, changes in by_table.items():  # a table's fields change together
        current = getattr(scenario, _TABLES[table])
        values = {f.name: getattr(current, f.name) for f in dataclasses.fields(current)}
        values = {k: (list(v) if isinstance(v, tuple) else v) for k, v in values.items()
                  if v is not None}
        values.update(changes)
        records[_TABLES[table]] = build_record(type(current), values, f"{name}: {table}")
    changed = dataclasses.replace(scenario, **records)
    changed.injection.check_step(changed.simulation.step_s, name)
    return changed


def _exact(value: float) -> str:
    """The shortest text that reads back as ``value`` exactly (``repr``), without a
    trailing ``.0``: 200.0 -> ``200``, 0.1 -> ``0.1``, 1e-05 -> ``1e-05``."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") else text


def point_key(overrides: dict[str, Any], amb_model: str) -> str:
    """A file-safe key, e.g. ``load.force_n=200__nmcm``; numbers are written exactly,
    so two different values never share a key."""
    parts = [f"{k}={_exact(v)}" if isinstance(v, float) else f"{k}={v}"
             for k, v in overrides.items()]
    key = "__".join([*parts, amb_model])
    return re.sub(r"[^A-Za-z0-9._=+-]", "-", key)


def point_payload(scenario_file: str | Path, overrides: dict[str, Any], amb_model: str,
                  backend: str = "native", spectrum_max_hz: float = 160.0,
                  digest: str | None = None) -> dict[str, Any]:
    """The JSON payload :func:`run_point` takes; ``digest`` is
    :func:`scenario_digest` of the file (computed if not given)."""
    return {"scenario_file": str(Path(scenario_file).resolve()), "overrides": dict(overrides),
            "amb_model": amb_model, "backend": backend, "spectrum_max_hz": spectrum_max_hz,
            "scenario_digest": digest or scenario_digest(scenario_file)}


def _spectra(series: Any, fit_start_s: float, max_hz: float) -> dict[str, list[float]]:
    from scenarios.analysis.steady_state import amplitude_spectrum

    t = series.t_s
    sel = t >= fit_start_s
    out: dict[str, list[float]] = {}
    if sel.sum() < 16:
        return out
    for probe in SPECTRUM_PROBES:
        for axis in "xy":
            name = f"rotor.{axis}_{probe}"
            if not series.has(name):
                continue
            f, a = amplitude_spectrum(t[sel], series.channel(name)[sel])
            keep = f <= max_hz
            out.setdefault("freq_hz", [float(v) for v in f[keep]])
            out[f"{probe}_{axis}"] = [float(v) for v in a[keep]]
    return out


def run_point(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one sweep point (see the module docstring) and return its JSON-ready result."""
    from scenarios.runs.run import prepare, run_model, summarise

    t0 = time.perf_counter()
    scenario = scenario_with(load_scenario(payload["scenario_file"]), payload["overrides"])
    amb_model, backend = payload["amb_model"], payload.get("backend", "native")
    model, system = prepare(scenario)
    result, stiffness = run_model(scenario, amb_model, backend, model, system)
    summary, analysis = summarise(scenario, model, amb_model, backend, result, stiffness)
    out: dict[str, Any] = {
        "params": dict(payload["overrides"]),
        "amb_model": amb_model,
        "backend": backend,
        "verdict": summary["verdict"],
        "omega_inner_rad_s": summary["omega_inner_rad_s"],
        "f_inner_hz": summary["f_inner_hz"],
        "f_outer_hz": summary["f_outer_hz"],
        "load_n": scenario.load.force_n,
        "simulated_time_s": summary["simulated_time_s"],
        "steps": result.steps,
        "macro_step_us": result.macro_step_us,
        "iso14839_2": summary["iso14839_2"],
    }
    if analysis is not None:
        a = summary["analysis"]
        out["settled"] = a["steady_state"]["settled"]
        out["settle_time_s"] = a["steady_state"]["settle_time_s"]
        out["probes"] = a["probes"]
        out["current_max_fit_a"] = a["current_max_fit_a"]
        out["current_max_run_a"] = a["current_max_run_a"]
        out["current_limit_a"] = summary["controller"]["current_limit_a"]
        out["fraction_at_limit"] = a.get("fraction_at_limit")
        out["components"] = {
            probe: {axis: [{"label": c.label, "freq_hz": c.frequency_hz,
                            "amplitude_m": c.amplitude}
                           for c in analysis.fits[f"rotor.{axis}_{probe}"].components]
                    for axis in "xy" if f"rotor.{axis}_{probe}" in analysis.fits}
            for probe in SPECTRUM_PROBES}
        out["spectrum"] = _spectra(result.series, analysis.steady.fit_start_s,
                                   float(payload.get("spectrum_max_hz", 160.0)))
    out["wall_time_s"] = time.perf_counter() - t0
    return json_ready(out)


def json_ready(value: Any) -> Any:
    """JSON-ready copy (numpy scalars to floats, NaN kept as None)."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
