"""What the report of one run needs: steady state, probe amplitudes, disk-1 components,
control-current use (:func:`analyse_run`), from the record the master names.

A fit is reported only where it is determined: a channel whose fitted amplitude (of
any component) exceeds the peak-to-peak range of the analysed segment, or whose
fitted mean lies more than that range outside it, is the product of an
ill-conditioned fit (components cancelling each other), not of the signal: a sine of
amplitude A alone spans 2 A. Such a channel's values are None and its reason is in
``not_determined``.

The current limit is judged over the fit window: ``fraction_near_limit`` is, per
coil axis (``amb1_x`` ...), the fraction of samples with |i| within
:data:`NEAR_LIMIT` (1 %) of the limit, ``fraction_any_near_limit`` that of the
samples with any axis so; above :data:`LIMIT_CYCLE_FRACTION` (half the window) the
currents sit at the limits most of the time: ``limit_cycle``. (Currents that swing
from limit to limit spend the swings between the limits, each axis alone less than
half the time: on the N09 case, ki = 1e7, 0.29-0.38 per axis of AMB 1-2, 0.81 any.)
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass

import numpy as np

from scenarios.analysis.steady_state import (
    AMB_LABELS,
    PROBES,
    ComponentFit,
    SteadyState,
    SteadyStateSettings,
    fit_components_of,
    judge_steady_state,
)
from scenarios.cosim.master.recorder import TimeSeries

__all__ = ["LIMIT_CYCLE_FRACTION", "NEAR_LIMIT", "ProbeResponse", "RunAnalysis", "analyse_run",
           "undetermined_reason"]

#: A current within this fraction of its limit counts as at the limit (-).
NEAR_LIMIT = 0.01
#: More than this fraction of the fit window's samples near the limit on one coil
#: axis: the currents sit at the limit most of the time (-).
LIMIT_CYCLE_FRACTION = 0.5


@dataclass(frozen=True)
class ProbeResponse:
    """Steady response of one rotor probe over the fit window (None: channel not recorded).

    Attributes
    ----------
    x_fi_m, x_fo_m, y_fi_m, y_fo_m : float or None
        Amplitudes (m) at f_i and f_o in x and y (None: not recorded, or the fit not
        determined, see ``RunAnalysis.not_determined``).
    x_mean_m, y_mean_m : float or None
        Means (m).
    """

    x_fi_m: float | None = None
    x_fo_m: float | None = None
    y_fi_m: float | None = None
    y_fo_m: float | None = None
    x_mean_m: float | None = None
    y_mean_m: float | None = None


@dataclass(frozen=True)
class RunAnalysis:
    """What the analysis of one run yields.

    Attributes
    ----------
    f_inner_hz, f_outer_hz : float
        f_i and f_o (Hz).
    steady : SteadyState
        Judged on every ``rotor.x_*``/``rotor.y_*`` channel present.
    probes : dict of str to ProbeResponse
        Per probe present, in node order.
    fits : dict of str to ComponentFit
        Component fit over the fit window of every rotor channel present (m).
    disk1_peaks_x, disk1_peaks_y : tuple of (float, float or None, str)
        (frequency_hz, amplitude_m, label) of every fitted component of disk 1,
        sorted by frequency (empty when not recorded; amplitude None when the fit is
        not determined).
    current_limit_a : float
        Control-current limit (A).
    current_max_fit_a, current_max_run_a : dict of str to float
        max |i| per AMB axis (``"amb1_x"`` …) over the fit window and the whole run (A).
    fraction_at_limit : float or None
        Fraction of the fit window's samples with any axis at the limit (-); None when
        no control current is recorded.
    fraction_near_limit : dict of str to float
        Per AMB axis, the fraction of the fit window's samples with |i| >= (1 -
        NEAR_LIMIT) x the limit (-).
    fraction_any_near_limit : float or None
        The fraction of the fit window's samples with any axis so (-); None when no
        control current is recorded.
    not_determined : dict of str to str
        Per rotor channel whose fit is not determined (absent from ``fits``), why.
    """

    f_inner_hz: float
    f_outer_hz: float
    steady: SteadyState
    probes: dict[str, ProbeResponse]
    fits: dict[str, ComponentFit]
    disk1_peaks_x: tuple[tuple[float, float, str], ...]
    disk1_peaks_y: tuple[tuple[float, float, str], ...]
    current_limit_a: float
    current_max_fit_a: dict[str, float]
    current_max_run_a: dict[str, float]
    fraction_at_limit: float | None
    fraction_near_limit: dict[str, float] = dataclasses.field(default_factory=dict)
    fraction_any_near_limit: float | None = None
    not_determined: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def limit_cycle(self) -> tuple[str, float] | None:
        """(the axis most often near its limit, ``fraction_any_near_limit``) when the
        latter is more than LIMIT_CYCLE_FRACTION; else None."""
        fraction = self.fraction_any_near_limit
        if not self.fraction_near_limit or fraction is None or \
                not fraction > LIMIT_CYCLE_FRACTION:
            return None
        return max(self.fraction_near_limit, key=self.fraction_near_limit.__getitem__), fraction

    def to_dict(self) -> dict:
        """Plain JSON-ready values (no numpy types); the fits enter through the peaks."""
        def peaks(p: tuple[tuple[float, float, str], ...]) -> list[dict]:
            return [{"freq_hz": float(f), "amplitude_m": None if a is None else float(a),
                     "label": lab} for f, a, lab in p]

        return {
            "f_inner_hz": float(self.f_inner_hz), "f_outer_hz": float(self.f_outer_hz),
            "steady_state": {k: (float(v) if isinstance(v, float | np.floating) else v)
                             for k, v in asdict(self.steady).items()},
            "probes": {p: {k: (None if v is None else float(v)) for k, v in asdict(r).items()}
                       for p, r in self.probes.items()},
            "disk1_peaks": {"x": peaks(self.disk1_peaks_x), "y": peaks(self.disk1_peaks_y)},
            "current_limit_a": float(self.current_limit_a),
            "current_max_fit_a": {k: float(v) for k, v in self.current_max_fit_a.items()},
            "current_max_run_a": {k: float(v) for k, v in self.current_max_run_a.items()},
            "fraction_at_limit": (None if self.fraction_at_limit is None
                                  else float(self.fraction_at_limit)),
            "fraction_near_limit": {k: float(v) for k, v in self.fraction_near_limit.items()},
            "fraction_any_near_limit": (None if self.fraction_any_near_limit is None
                                        else float(self.fraction_any_near_limit)),
            "not_determined": dict(self.not_determined),
        }


def _fo_amplitude(fit: ComponentFit) -> float:
    """Amplitude at f_o (that of f_i when the two coincide and only f_i was fitted)."""
    try:
        return fit.amplitude("f_o")
    except KeyError:
        return fit.amplitude("f_i")


def undetermined_reason(fit: ComponentFit, segment: np.ndarray, unit: str = "m") -> str | None:
    """Why ``fit`` of ``segment`` (the analysed samples) is not determined, or None.

    Not determined: an amplitude above the segment's peak-to-peak range, or a mean more
    than that range outside the segment's span (module docstring). Values a relative
    1e-9 of the segment's magnitude above it are rounding, not a failure.
    """
    x = np.asarray(segment, dtype=float)
    low, high = float(x.min()), float(x.max())
    span = high - low
    slack = 1e-9 * max(abs(low), abs(high))
    for c in fit.components:
        if not c.amplitude <= span + slack:  # also NaN
            return (f"fitted amplitude {c.amplitude:.3g} {unit} at {c.label} exceeds the "
                    f"analysed segment's peak-to-peak range {span:.3g} {unit}: the fit is "
                    "ill-conditioned (window too short to separate the frequencies)")
    if not low - span - slack <= fit.mean <= high + span + slack:
        return (f"fitted mean {fit.mean:.3g} {unit} lies outside the analysed segment's "
                f"range [{low:.3g}, {high:.3g}] {unit} by more than its span")
    return None


def analyse_run(series: TimeSeries, f_inner_hz: float, f_outer_hz: float,
                settings: SteadyStateSettings | None = None, current_limit_a: float = 3.0
                ) -> RunAnalysis:
    """Steady state, probe amplitudes, disk-1 peaks and control-current use of one run.

    Parameters
    ----------
    series : TimeSeries
        The run's record as the master names its channels (``rotor.x_<probe>``,
        ``rotor.y_<probe>`` in m, ``controller.i_x_amb1`` … in A); missing channels are
        skipped.
    f_inner_hz, f_outer_hz : float
        f_i and f_o (Hz).
    settings : SteadyStateSettings, optional
        Judging windows and fitted orders.
    current_limit_a : float
        Control-current limit (A), > 0.

    Returns
    -------
    RunAnalysis
    """
    if not current_limit_a > 0.0:
        raise ValueError(f"current_limit_a must be > 0 A, got {current_limit_a!r}")
    s = settings or SteadyStateSettings()
    rotor = [f"rotor.{ax}_{p}" for p in PROBES for ax in "xy" if series.has(f"rotor.{ax}_{p}")]
    if not rotor:
        raise ValueError("the record holds no rotor.x_<probe>/rotor.y_<probe> channel")
    steady = judge_steady_state(series, rotor, f_inner_hz, f_outer_hz, s)
    t = series.t_s
    in_fit = t >= steady.fit_start_s
    channels = np.column_stack([series.channel(name)[in_fit] for name in rotor])
    fitted = fit_components_of(t[in_fit], channels, f_inner_hz, f_outer_hz, s)
    fits: dict[str, ComponentFit] = {}
    unsure: dict[str, ComponentFit] = {}  # not determined: only its labels are reported
    not_determined: dict[str, str] = {}
    for j, (name, fit) in enumerate(zip(rotor, fitted, strict=True)):
        reason = undetermined_reason(fit, channels[:, j])
        if reason is None:
            fits[name] = fit
        else:
            unsure[name], not_determined[name] = fit, reason
    probes = {}
    for p in PROBES:
        values: dict[str, float | None] = {}
        for ax in "xy":
            name = f"rotor.{ax}_{p}"
            fit = fits.get(name)
            if fit is not None:
                values.update({f"{ax}_fi_m": fit.amplitude("f_i"),
                               f"{ax}_fo_m": _fo_amplitude(fit), f"{ax}_mean_m": fit.mean})
            elif name in unsure:
                values.update(dict.fromkeys((f"{ax}_fi_m", f"{ax}_fo_m", f"{ax}_mean_m")))
        if values:
            probes[p] = ProbeResponse(**values)

    def peaks(name: str) -> tuple[tuple[float, float | None, str], ...]:
        fit = fits.get(name)
        if fit is None:
            return tuple((c.frequency_hz, None, c.label)
                         for c in (unsure[name].components if name in unsure else ()))
        return tuple((c.frequency_hz, c.amplitude, c.label) for c in fit.components)

    current_fit, current_run, at_limit = {}, {}, np.zeros(int(in_fit.sum()), dtype=bool)
    near: dict[str, float] = {}
    any_near = np.zeros_like(at_limit)
    for amb in AMB_LABELS:
        for ax in "xy":
            name = f"controller.i_{ax}_{amb}"
            if not series.has(name):
                continue
            i = np.abs(series.channel(name))
            current_fit[f"{amb}_{ax}"] = float(i[in_fit].max())
            current_run[f"{amb}_{ax}"] = float(i.max())
            at_limit |= i[in_fit] >= current_limit_a * (1.0 - 1e-9)
            close = i[in_fit] >= current_limit_a * (1.0 - NEAR_LIMIT)
            near[f"{amb}_{ax}"] = float(close.mean())
            any_near |= close
    fraction = float(at_limit.mean()) if current_fit else None
    fraction_any = float(any_near.mean()) if current_fit else None
    return RunAnalysis(f_inner_hz, f_outer_hz, steady, probes, fits,
                       peaks("rotor.x_disk1"), peaks("rotor.y_disk1"), current_limit_a,
                       current_fit, current_run, fraction, near, fraction_any,
                       not_determined)
