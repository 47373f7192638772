"""``msds sensitivity``: the study of :mod:`scenarios.studies.sensitivity_study` into a folder.

:func:`run_sensitivity` writes, into a folder replaced whole at the end
(:class:`~scenarios.runs.results_folder.ResultsFolder`):

* ``sensitivity.json`` first: the settings, the zone table (per axis the peak |S| in dB,
  its frequency and zone, from the three linear models (the machine, the machine with
  one sample of delay, the co-simulation's model) and measured, the axis's zone (the
  machine's), and the largest difference of the measured points from the
  co-simulation's model below 1 kHz), the closed-loop spectral radii, the linear models'
  S on their grid, every measured point and the wall times of both ways;
* ``sensitivity.png``: one panel per axis, the linear models' |S| (lines) and the
  measured points (markers) over the ISO 14839-3 zone bands;
* ``points/``: the sweep's point records.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from controller.sensitivity import SensitivityFunctions
from fmus.model_data.model import load_model
from scenarios.analysis.figure_canvas import new_figure, save_png
from scenarios.analysis.iso14839 import sensitivity_zone_limits_db
from scenarios.runs.machine_stability import MACHINE_MODELS
from scenarios.runs.results_folder import ResultsFolder, check_replaceable
from scenarios.runs.units_setup import controller_parameters, start_speeds
from scenarios.studies.sensitivity_study import (
    SensitivitySettings,
    check_frequency_range,
    check_injection,
    measured_points,
    model_sensitivity,
    sample_time,
    sensitivity_point,
    sensitivity_table,
)
from scenarios.sweeps.engine import run_points

__all__ = ["SensitivityOutcome", "least_damped_mode", "plot_sensitivity", "run_sensitivity"]

#: colour, line width, style, z-order: the machine (the rating) on top
_MODEL_STYLES = {"machine": ("C0", 1.5, "-", 4), "machine_delay": ("C2", 1.0, "--", 3),
                 "cosim_model": ("C7", 2.2, "-", 2)}
_ZONE_COLOURS = (("A", "#d9f0d3"), ("B", "#fff7bc"), ("C", "#fdd49e"), ("D", "#fcbba1"))


def least_damped_mode(functions: SensitivityFunctions) -> dict[str, float] | None:
    r"""The oscillatory closed-loop pole of smallest damping ratio
    :math:`\zeta = -\sigma/|s|`: its damped frequency (Hz), :math:`\sigma` (1/s) and
    :math:`\zeta` (-); None without poles. (The spectral radius is the slowest pole,
    here the integral action's real one near z = 1; this is the resonance margin.)"""
    s = functions.mode_rates_1_s
    s = s[s.imag > 0.0]
    if s.size == 0:
        return None
    k = int(np.argmin(-s.real / np.abs(s)))
    return {"frequency_hz": float(s[k].imag / (2 * np.pi)), "sigma_1_s": float(s[k].real),
            "damping_ratio": float(-s[k].real / abs(s[k]))}


class SensitivityOutcome:
    """What :func:`run_sensitivity` found: ``summary`` (the JSON), the folder and the
    linear models' sensitivity functions by name (``linear``)."""

    def __init__(self, summary: dict[str, Any], folder: Path,
                 set_aside: Path | None = None,
                 linear: dict[str, SensitivityFunctions] | None = None) -> None:
        self.summary = summary
        self.folder = folder
        self.set_aside = set_aside  # where --force kept a folder of the user's
        self.linear = linear or {}


def plot_sensitivity(path: Path, models: dict[str, SensitivityFunctions],
                     measured: list[dict[str, Any]], axes: tuple[str, ...], title: str) -> Path:
    """|S| (dB) of each axis: the linear models, the measured points, the zone bands."""
    linear = models["cosim_model"]
    rows = (len(axes) + 1) // 2
    fig = new_figure(11.0, 2.6 * rows + 0.6)
    panels = fig.subplots(rows, 2 if len(axes) > 1 else 1, squeeze=False, sharex=True)
    limits = sensitivity_zone_limits_db()
    f = linear.frequency_hz
    top = max(min(float(np.max(linear.magnitude_db)), 40.0), limits[-1] + 4.0,
              *[m["magnitude_db"] + 2.0 for m in measured if m.get("magnitude_db") is not None])
    bottom = min(-30.0, float(np.min(linear.magnitude_db)))
    edges = (bottom, *limits, top)
    for k, ax in enumerate(panels.flat):
        if k >= len(axes):
            ax.set_visible(False)
            continue
        axis = axes[k]
        for (zone, colour), lo, hi in zip(_ZONE_COLOURS, edges[:-1], edges[1:], strict=True):
            ax.axhspan(lo, hi, color=colour, zorder=0)
            ax.text(f[0] * 1.1, 0.5 * (max(lo, limits[0] - 6.0) + min(hi, top)), zone,
                    fontsize=7, va="center")
        for name, functions in models.items():
            text = "linear model, " + MACHINE_MODELS[name][1] if name in MACHINE_MODELS else name
            if functions.stable is False:
                text += " - unstable loop, formal S"
            colour, width, style, order = _MODEL_STYLES.get(name, ("C1", 1.0, ":", 2))
            ax.semilogx(functions.frequency_hz, 20 * np.log10(np.abs(functions.axis(axis))),
                        color=colour, lw=width, ls=style, zorder=order, label=text)
        pts = sorted((m for m in measured if m.get("axis") == axis
                      and m.get("magnitude_db") is not None), key=lambda m: m["frequency_hz"])
        if pts:
            ax.semilogx([m["frequency_hz"] for m in pts], [m["magnitude_db"] for m in pts],
                        "o", color="C3", ms=5, zorder=5, label="co-simulation (stepped sine)")
        ax.set_ylim(bottom, top)
        ax.set_title(axis.replace("_amb", ", AMB "), fontsize=9)
        ax.set_ylabel("|S| (dB)")
        ax.grid(True, which="both", lw=0.3)
        if k == 0:
            ax.legend(fontsize=7, loc="lower right")
    for ax in panels[-1]:
        ax.set_xlabel("frequency (Hz)")
    fig.suptitle(title, fontsize=10)
    return save_png(fig, path)


def run_sensitivity(scenario_file: str | Path, out_dir: Path, settings: SensitivitySettings,
                    *, workers: int | None = None, scheduler: Any = None,
                    progress: bool = True, in_process: bool = False,
                    measure: bool = True, force: bool = False) -> SensitivityOutcome:
    """The linear and the measured sensitivity of the scenario's axes (module docstring).

    ``measure=False`` computes the linear models only (no co-simulation). An interrupt
    (Ctrl-C) leaves the old folder as it was (the sweep is short; it is not resumed).

    Raises
    ------
    ValueError
        A frequency outside (0, Nyquist) or a saturating amplitude, before anything runs;
        an ``out_dir`` holding files msds did not write, unless ``force``
        (:class:`~scenarios.runs.results_folder.ForeignFolderError`).
    """
    check_replaceable(out_dir, force)
    scenario = settings.scenario(scenario_file)
    model = load_model(scenario.model_path())
    check_frequency_range(scenario, model, settings)
    if measure and scenario.simulation.coupling != "gauss-seidel":
        raise ValueError(f"{Path(scenario.source).name}: simulation.coupling: the measured "
                         "sensitivity pairs the recorded d and x of one row, the controller's "
                         f"sample under Gauss-Seidel only; got {scenario.simulation.coupling!r}"
                         " (use --model-only, or a gauss-seidel copy of the scenario)")
    t0 = time.perf_counter()
    linear = model_sensitivity(scenario, model, settings)
    linear_s = time.perf_counter() - t0
    check_injection(scenario, model, settings, linear["cosim_model"])
    limit = controller_parameters(model, scenario).current_limit_a
    folder = ResultsFolder(out_dir, f"msds sensitivity {scenario_file}", force)
    try:
        t1 = time.perf_counter()
        points = measured_points(scenario_file, settings, linear["cosim_model"]) \
            if measure else []
        outcome = run_points(points, sensitivity_point,
                             folder.work, workers=workers, scheduler=scheduler,
                             progress=progress, label="sensitivity", in_process=in_process)
        measured_s = time.perf_counter() - t1
        measured = [r["result"] for r in outcome.records.values() if r["status"] == "ok"]
        failed = {k: r["error"] for k, r in outcome.records.items() if r["status"] != "ok"}
        saturated = [f"{m['axis']} at {m['frequency_hz']:g} Hz: {m['current_max_a']:.3g} A"
                     for m in measured if m.get("current_max_a") is not None
                     and m["current_max_a"] >= 0.999 * limit]
        wi, ratio = start_speeds(scenario, model)
        summary = {
            "scenario": scenario.info.name, "scenario_file": str(scenario.source),
            "omega_inner_rad_s": wi, "speed_ratio": ratio,
            "sample_time_s": sample_time(scenario, model), "amb_model": settings.amb_model,
            "amplitude_m": settings.amplitude_m,
            "zone_limits_db": list(sensitivity_zone_limits_db()),
            "method": ("linear: S_jj = [(I + P(z) K(z))^-1]_jj at z = exp(j w h), P the "
                       "rotor behind a zero-order hold (machine; machine_delay: K(z)/z, one "
                       "sample of computation delay) or as Newmark integrates it "
                       "(cosim_model), K the digital PID; grid seeded with the closed-loop "
                       "poles' frequencies and refined at the peaks; the zone of an axis is "
                       "the machine's; "
                       "measured: stepped sine at the controller input, difference to a run "
                       "without injection, least-squares fit over whole periods of the sine "
                       "with (linear law) the cosim_model's closed-loop modes alive in the "
                       "window, "
                       "S = (D - X) / D"),
            "table": sensitivity_table(linear, measured, settings.axes),
            "closed_loop_spectral_radius": {k: v.spectral_radius for k, v in linear.items()},
            "least_damped_mode": {k: least_damped_mode(v) for k, v in linear.items()},
            "wall_time_s": {"linear_model": linear_s, "measured_sweep": measured_s,
                            "points_run": outcome.ran, "points_from_disk": outcome.skipped},
            "failed_points": failed,
            "saturated_points": saturated,
            "measured": measured,
            "linear": {name: {"frequency_hz": m.frequency_hz.tolist(), **{
                a: {"magnitude_db": (20 * np.log10(np.abs(m.axis(a)))).tolist(),
                    "phase_deg": np.degrees(np.angle(m.axis(a))).tolist()}
                for a in settings.axes}} for name, m in linear.items()},
        }
        (folder.work / "sensitivity.json").write_text(json.dumps(summary, indent=1))
        title = (f"{scenario.info.name}: sensitivity at the controller input, "
                 f"omega_i = {wi:g} rad/s, {settings.amb_model} law (ISO 14839-3 zones)")
        plot_sensitivity(folder.work / "sensitivity.png", linear, measured, settings.axes,
                         title)
    except BaseException:
        folder.discard()
        raise
    folder.commit()
    return SensitivityOutcome(summary, out_dir, folder.set_aside, linear)
