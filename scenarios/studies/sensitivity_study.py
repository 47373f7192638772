r"""Sensitivity functions of the six control axes and their ISO 14839-3 zones, two ways.

* **Linear model** (:func:`controller.sensitivity.sensitivity_functions`): the FE rotor on
  the linearized AMBs (Eq. 3-4) with the scenario's digital PID (Tustin, derivative
  filter, current held over the sample), at the scenario's speed, on a dense
  logarithmic grid up to 0.98 of the Nyquist frequency seeded with the closed-loop
  poles and refined at the peaks, three times: ``machine`` (the continuous rotor behind
  a zero-order hold: the machine, whose zone is the scenario's), ``machine_delay`` (the
  machine with one sample of computation delay, K(z)/z) and ``cosim_model`` (the rotor
  as the co-simulation integrates it: Newmark with the scenario's gamma, beta and
  sub-steps).
* **Measured by co-simulation** (:func:`sensitivity_point`, one sweep point per axis and
  frequency, run by the sweep engine on local processes or Dask): the scenario run
  twice, without and with a sine of ``amplitude_m`` injected at the axis's controller
  input (``[injection]``); the difference of the two runs' sensor displacement is the
  injection's response (exactly so with the linear law), fitted with the injected
  signal over whole periods after ``settle_s``, with the linear law together with the
  ``cosim_model``'s closed-loop modes still alive in the window
  (:func:`scenarios.analysis.sensitivity_estimate.estimate_sensitivity`).

Each axis's peak |S| is rated A-D (:mod:`scenarios.analysis.iso14839`). The measured
peak is the largest value on the measured grid: a stepped sine rates the peak only as
well as its grid resolves it.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controller.sensitivity import AXIS_NAMES, SensitivityFunctions, digital_pid
from controller.sensitivity import sensitivity_functions as linear_sensitivity_functions
from fmus.model_data.model import MSDSModel
from scenarios.analysis.iso14839 import sensitivity_zone
from scenarios.analysis.sensitivity_estimate import alive_modes, estimate_sensitivity
from scenarios.runs.machine_stability import (
    MACHINE_MODELS,
    linear_loop,
    newmark_steps_per_sample,
)
from scenarios.runs.plausibility import MAX_SPEED_RAD_S
from scenarios.runs.scenario_file import Scenario, load_scenario
from scenarios.runs.units_setup import controller_parameters, start_speeds
from scenarios.sweeps.point import json_ready, point_key, scenario_digest, scenario_with
from scenarios.sweeps.point_spec import PointSpec

__all__ = ["DEFAULT_FREQUENCIES_HZ", "SensitivitySettings",
           "check_frequency_range", "check_injection", "gains_sensitivity_zones",
           "linear_loop", "measured_points", "model_sensitivity", "sensitivity_point",
           "sensitivity_table"]

#: The default stepped-sine grid (Hz): coarse, logarithmic, 10 Hz to 4 kHz.
DEFAULT_FREQUENCIES_HZ = (10.0, 20.0, 50.0, 100.0, 200.0, 400.0, 700.0, 1000.0, 1400.0,
                          1700.0, 1900.0, 2200.0, 3000.0, 4000.0)


@dataclass(frozen=True)
class SensitivitySettings:
    """What a sensitivity study measures and how.

    Parameters
    ----------
    axes : tuple of str
        Axes to measure (``x_amb1`` ... ``y_amb3``).
    frequencies_hz : tuple of float
        Stepped-sine frequencies (Hz), each in (0, 1/(2 h)).
    amplitude_m : float
        Injected amplitude (m, displacement equivalent).
    amb_model : {"linear", "nmcm"}
        AMB force law of the measured runs.
    settle_s : float
        Time after the injection (and the load ramp) starts before the fit window (s).
    min_window_s : float
        Shortest fit window (s); at least 3 whole periods.
    model_points : int
        Points of the linear models' logarithmic grid.
    omega_inner_rad_s : float, optional
        Inner rotor speed (rad/s), finite, |omega| <= MAX_SPEED_RAD_S (2000); default
        the scenario's.
    refine_at_peak : bool
        Also measure each axis at the frequency of its peak in the co-simulation's
        linear model (a coarse grid misses a sharp peak).
    backend : {"native", "fmu"}
        Units in process or as FMUs.
    """

    axes: tuple[str, ...] = AXIS_NAMES
    frequencies_hz: tuple[float, ...] = DEFAULT_FREQUENCIES_HZ
    amplitude_m: float = 1.0e-7
    amb_model: str = "linear"
    settle_s: float = 0.05
    min_window_s: float = 0.02
    model_points: int = 600
    refine_at_peak: bool = True
    backend: str = "native"
    omega_inner_rad_s: float | None = None

    def __post_init__(self) -> None:
        unknown = [a for a in self.axes if a not in AXIS_NAMES]
        if unknown or not self.axes:
            raise ValueError(f"--axes: unknown axis {unknown[0] if unknown else '(none)'!r}; "
                             f"expected one or more of {', '.join(AXIS_NAMES)}")
        if not self.frequencies_hz:
            raise ValueError("--frequencies: give at least one frequency (Hz)")
        if not (np.isfinite(self.amplitude_m) and self.amplitude_m > 0.0):
            raise ValueError(f"--amplitude-m: expected a number > 0 (m), got "
                             f"{self.amplitude_m!r}")
        if self.amb_model not in ("linear", "nmcm"):
            raise ValueError(f"--amb-model: expected linear or nmcm, got {self.amb_model!r}")
        w = self.omega_inner_rad_s
        if w is not None and not (np.isfinite(w) and abs(w) <= MAX_SPEED_RAD_S):
            raise ValueError(f"--omega-inner-rad-s: {w!r} rad/s is outside the range the model "
                             f"is meant for; expected a finite speed from "
                             f"{-MAX_SPEED_RAD_S:g} to {MAX_SPEED_RAD_S:g} rad/s (the sign is "
                             "the direction of rotation)")
        if self.settle_s < 0.0 or self.min_window_s <= 0.0 or self.model_points < 2:
            raise ValueError("settle_s must be >= 0, min_window_s > 0, model_points >= 2")

    def base_overrides(self) -> dict[str, Any]:
        """The scenario fields every point changes (the speed, if chosen)."""
        if self.omega_inner_rad_s is None:
            return {}
        return {"operation.omega_inner_rad_s": float(self.omega_inner_rad_s)}

    def scenario(self, scenario_file: str | Path) -> Scenario:
        """The scenario file with :meth:`base_overrides` applied."""
        return scenario_with(load_scenario(scenario_file), self.base_overrides())

    def periods(self, frequency_hz: float) -> int:
        """Whole periods in the fit window at this frequency."""
        return int(max(3, np.ceil(self.min_window_s * frequency_hz - 1e-9)))


def sample_time(scenario: Scenario, model: MSDSModel) -> float:
    """The controller's sample time T_s (s): ``[controller] sample_time_s`` of the
    scenario, else the model's."""
    return controller_parameters(model, scenario).sample_time_s


def model_sensitivity(scenario: Scenario, model: MSDSModel, settings: SensitivitySettings
                      ) -> dict[str, SensitivityFunctions]:
    """The linear models' S (:data:`~scenarios.runs.machine_stability.MACHINE_MODELS`:
    ``machine`` zero-order hold, ``machine_delay`` the same with one sample of delay,
    ``cosim_model`` Newmark as simulated, its steps per sample
    :func:`~scenarios.runs.machine_stability.newmark_steps_per_sample`) on the dense
    grid (1 Hz to 0.98 Nyquist) and the measured frequencies,
    seeded with each loop's closed-loop poles and refined around the three highest
    peaks of each axis (:func:`controller.sensitivity.sensitivity_functions`)."""
    h = sample_time(scenario, model)
    dense = np.geomspace(1.0, 0.98 * 0.5 / h, settings.model_points)
    grid = np.unique(np.concatenate([dense, np.asarray(settings.frequencies_hz, float)]))
    wi, _ = start_speeds(scenario, model)
    loop, sim = linear_loop(scenario, model), scenario.simulation
    substeps = newmark_steps_per_sample(scenario, loop.pid)
    return {name: linear_sensitivity_functions(loop, wi, grid, h, discretisation,
                                               sim.newmark_gamma, sim.newmark_beta,
                                               substeps, refine_peaks=3)
            for name, (discretisation, _) in MACHINE_MODELS.items()}


def check_frequency_range(scenario: Scenario, model: MSDSModel,
                          settings: SensitivitySettings) -> None:
    """Every measured frequency in (0, Nyquist) of the controller's sample time, else
    a one-line :class:`ValueError` naming ``--frequencies``."""
    h = sample_time(scenario, model)
    nyquist = 0.5 / h
    for f in settings.frequencies_hz:
        if not (np.isfinite(f) and 0.0 < f < nyquist):
            raise ValueError(f"--frequencies: {f:g} Hz is outside (0, {nyquist:g}) Hz, the "
                             f"Nyquist range of the controller's sample time {h:g} s")


def check_injection(scenario: Scenario, model: MSDSModel, settings: SensitivitySettings,
                    linear: SensitivityFunctions) -> None:
    """Refuse an injection the current limit cannot follow.

    The linear model's current amplitude of the injection alone is
    :math:`|K S|\\,d` on each axis and frequency; reaching the limit is an error
    (one line with the number and the largest amplitude that stays below it).

    Raises
    ------
    ValueError
        A frequency outside (0, Nyquist), or an amplitude that saturates the current.
    """
    check_frequency_range(scenario, model, settings)
    h = sample_time(scenario, model)
    limit = controller_parameters(model, scenario).current_limit_a
    f = np.asarray(settings.frequencies_hz, dtype=float)
    K = digital_pid(linear_loop(scenario, model).pid, h)(np.exp(2j * np.pi * f * h))
    worst, where = 0.0, ("", 0.0)
    for axis in settings.axes:
        s = np.interp(f, linear.frequency_hz, linear.axis(axis).real) + 1j * np.interp(
            f, linear.frequency_hz, linear.axis(axis).imag)
        gain = np.abs(np.atleast_1d(K) * s)
        k = int(np.argmax(gain))
        if gain[k] > worst:
            worst, where = float(gain[k]), (axis, float(f[k]))
    current = worst * settings.amplitude_m
    if current >= limit:
        raise ValueError(f"--amplitude-m: {settings.amplitude_m:g} m saturates the control "
                         f"current: the linear model gives {current:.3g} A on {where[0]} at "
                         f"{where[1]:g} Hz (limit {limit:g} A); use at most "
                         f"{0.5 * limit / worst:.2g} m")


def _stop_time(scenario: Scenario, settings: SensitivitySettings, f: float) -> float:
    load = scenario.load
    ramp_end = load.start_time_s + load.ramp_time_s if load.force_n > 0.0 else 0.0
    h = scenario.simulation.step_s
    stop = ramp_end + settings.settle_s + settings.periods(f) / f
    return float(np.ceil(stop / h - 1e-9) * h)


def measured_points(scenario_file: str | Path, settings: SensitivitySettings,
                    model: SensitivityFunctions | None = None) -> list[PointSpec]:
    """One sweep point per axis and frequency (payload of :func:`sensitivity_point`);
    with ``model`` (the ``cosim_model``: the loop that is simulated) and
    ``settings.refine_at_peak`` also one at each axis's model peak (rounded to 0.1 Hz).
    With the linear law each point's payload also lists the model's closed-loop modes
    still alive in its fit window (``transient_modes_1_s``: [sigma, omega] pairs in 1/s
    and rad/s, :func:`scenarios.analysis.sensitivity_estimate.alive_modes`), fitted
    along: the response is then exactly the sine plus those modes. Not with the NMCM:
    its loaded operating point has other modes, and its difference of runs carries
    unbalance content (f_i = 31.8 Hz at 200 rad/s) that a mode column near 30 Hz would
    take up into the sine's estimate."""
    scenario = settings.scenario(scenario_file)
    digest = scenario_digest(scenario_file)
    points = []
    for axis in settings.axes:
        grid = [float(f) for f in settings.frequencies_hz]
        if model is not None and settings.refine_at_peak:
            peak = round(model.peak(axis)[1], 1)
            if all(abs(peak - f) > 1e-6 * f for f in grid):
                grid = sorted([*grid, peak])
        for f in grid:
            overrides = {**settings.base_overrides(), "injection.axis": axis,
                         "injection.frequency_hz": float(f),
                         "injection.amplitude_m": settings.amplitude_m,
                         "simulation.stop_time_s": _stop_time(scenario, settings, f)}
            payload = {"scenario_file": str(Path(scenario_file).resolve()),
                       "overrides": overrides, "amb_model": settings.amb_model,
                       "backend": settings.backend, "periods": settings.periods(f),
                       "scenario_digest": digest}
            if model is not None and settings.amb_model == "linear":
                stop = overrides["simulation.stop_time_s"]
                elapsed = stop - settings.periods(f) / f - scenario.injection.start_time_s
                payload["transient_modes_1_s"] = [[m.real, m.imag] for m in alive_modes(
                    model.mode_rates_1_s, elapsed)]
            key = point_key({"axis": axis, "f_hz": float(f)}, settings.amb_model)
            points.append(PointSpec(key, payload))
    return points


def _run(scenario: Scenario, amb_model: str, backend: str) -> Any:
    from scenarios.runs.run import prepare, run_model

    model, system = prepare(scenario)
    recorded = tuple(p for p in system.unrecorded if p != "operation.d_*")
    system = dataclasses.replace(system, unrecorded=recorded)
    result, _ = run_model(scenario, amb_model, backend, model, system)
    return result


def sensitivity_point(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one stepped-sine point: the scenario without and with the injection, and
    the estimate of S (module docstring). JSON-ready."""
    t0 = time.perf_counter()
    injected = scenario_with(load_scenario(payload["scenario_file"]), payload["overrides"])
    reference = dataclasses.replace(injected, injection=dataclasses.replace(
        injected.injection, axis=""))
    amb_model, backend = payload["amb_model"], payload.get("backend", "native")
    base = _run(reference, amb_model, backend)
    run = _run(injected, amb_model, backend)
    axis, f = injected.injection.axis, injected.injection.frequency_hz
    out: dict[str, Any] = {"axis": axis, "frequency_hz": f, "amb_model": amb_model,
                           "verdict": run.verdict.status, "reference_verdict":
                           base.verdict.status, "steps": run.steps}
    if run.steps == base.steps == round(injected.simulation.stop_time_s /
                                         injected.simulation.step_s):
        s, r = run.series, base.series
        x = s.channel(f"rotor.{axis}") - r.channel(f"rotor.{axis}")
        modes = [complex(a, b) for a, b in payload.get("transient_modes_1_s", [])]
        estimate = estimate_sensitivity(s.t_s, s.channel(f"operation.d_{axis}"), x, axis, f,
                                        int(payload["periods"]), modes_1_s=modes)
        out.update(estimate.to_dict())
        out["transient_modes_fitted"] = len(modes)
        window = s.t_s >= estimate.window_s[0]  # the fit window (not a load ramp before it)
        out["current_max_a"] = float(np.max(np.abs(s.channel(f"controller.i_{axis}")[window])))
    out["wall_time_s"] = time.perf_counter() - t0
    return json_ready(out)


def _zone(functions: SensitivityFunctions, peak_db: float) -> str:
    """The zone of a peak; an unstable sampled loop is zone D whatever its formal S."""
    return "D" if functions.stable is False else sensitivity_zone(peak_db)


def sensitivity_table(models: dict[str, SensitivityFunctions], measured: list[dict[str, Any]],
                      axes: tuple[str, ...], below_hz: float = 1000.0) -> list[dict[str, Any]]:
    """Per axis: the peak |S| (dB), its frequency and zone from each linear model
    (``<name>_peak_db``, ``_peak_hz``, ``_zone``, ``_stable``) and from the measured
    points, ``zone`` the ``machine``'s (the axis's rating), and the largest |dB|
    difference of the measured points from the ``cosim_model`` below ``below_hz`` (the
    agreement of the measurement).
    """
    rows = []
    linear = models["cosim_model"]
    for axis in axes:
        row: dict[str, Any] = {"axis": axis}
        for name, functions in models.items():
            peak_db, peak_f = functions.peak(axis)
            row.update({f"{name}_peak_db": peak_db, f"{name}_peak_hz": peak_f,
                        f"{name}_zone": _zone(functions, peak_db),
                        f"{name}_stable": functions.stable})
        if "machine" in models:
            row["zone"] = row["machine_zone"]
        points = sorted((m for m in measured if m.get("axis") == axis
                         and m.get("magnitude_db") is not None), key=lambda m: m["frequency_hz"])
        if points:
            best = max(points, key=lambda m: m["magnitude_db"])
            row.update(measured_peak_db=best["magnitude_db"], measured_peak_hz=best["frequency_hz"],
                       measured_zone=sensitivity_zone(best["magnitude_db"]))
            diffs = [abs(m["magnitude_db"] - float(20 * np.log10(np.abs(np.interp(
                m["frequency_hz"], linear.frequency_hz, np.abs(linear.axis(axis)))))))
                for m in points if m["frequency_hz"] < below_hz]
            row["max_difference_db_below_1khz"] = max(diffs) if diffs else None
        rows.append(row)
    return rows


def gains_sensitivity_zones(scenario_file: str | Path, overrides: dict[str, Any],
                            model_points: int = 100) -> dict[str, dict[str, Any]]:
    """ISO 14839-3 rating of a scenario (with ``overrides``, e.g. ``controller.kp``) from
    the linear models: per model
    (:data:`~scenarios.runs.machine_stability.MACHINE_MODELS`) the worst axis's peak |S|
    (dB), its frequency, the closed loop's spectral radius, whether it is stable and the zone.
    The ``machine``'s zone is the scenario's; the peaks are resolved whatever
    ``model_points`` (the grid is seeded with the closed-loop poles and refined)."""
    from fmus.model_data.model import load_model

    scenario = scenario_with(load_scenario(scenario_file), overrides)
    model = load_model(scenario.model_path())
    models = model_sensitivity(scenario, model, SensitivitySettings(
        frequencies_hz=(100.0,), model_points=model_points))
    out = {}
    for name, functions in models.items():
        peak_db, peak_hz = max(functions.peak(a) for a in functions.axes)
        out[name] = {"peak_db": peak_db, "peak_hz": peak_hz, "stable": functions.stable,
                     "spectral_radius": functions.spectral_radius,
                     "zone": _zone(functions, peak_db)}
    return out
