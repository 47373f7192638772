"""What the report of one run needs: steady state, probe amplitudes, disk-1 components,
control-current use (:func:`analyse_run`), from the record the master names.
"""

from __future__ import annotations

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

__all__ = ["ProbeResponse", "RunAnalysis", "analyse_run"]


@dataclass(frozen=True)
class ProbeResponse:
    """Steady response of one rotor probe over the fit window (None: channel not recorded).

    Attributes
    ----------
    x_fi_m, x_fo_m, y_fi_m, y_fo_m : float or None
        Amplitudes (m) at f_i and f_o in x and y.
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
    disk1_peaks_x, disk1_peaks_y : tuple of (float, float, str)
        (frequency_hz, amplitude_m, label) of every fitted component of disk 1,
        sorted by frequency (empty when not recorded).
    current_limit_a : float
        Control-current limit (A).
    current_max_fit_a, current_max_run_a : dict of str to float
        max |i| per AMB axis (``"amb1_x"`` …) over the fit window and the whole run (A).
    fraction_at_limit : float or None
        Fraction of the fit window's samples with any axis at the limit (-); None when
        no control current is recorded.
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

    def to_dict(self) -> dict:
        """Plain JSON-ready values (no numpy types); the fits enter through the peaks."""
        def peaks(p: tuple[tuple[float, float, str], ...]) -> list[dict]:
            return [{"freq_hz": float(f), "amplitude_m": float(a), "label": lab}
                    for f, a, lab in p]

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
        }


def _fo_amplitude(fit: ComponentFit) -> float:
    """Amplitude at f_o (that of f_i when the two coincide and only f_i was fitted)."""
    try:
        return fit.amplitude("f_o")
    except KeyError:
        return fit.amplitude("f_i")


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
    fits = dict(zip(rotor, fit_components_of(t[in_fit], channels, f_inner_hz, f_outer_hz, s),
                    strict=True))
    probes = {}
    for p in PROBES:
        values: dict[str, float] = {}
        for ax in "xy":
            fit = fits.get(f"rotor.{ax}_{p}")
            if fit is not None:
                values.update({f"{ax}_fi_m": fit.amplitude("f_i"),
                               f"{ax}_fo_m": _fo_amplitude(fit), f"{ax}_mean_m": fit.mean})
        if values:
            probes[p] = ProbeResponse(**values)

    def peaks(name: str) -> tuple[tuple[float, float, str], ...]:
        fit = fits.get(name)
        return () if fit is None else tuple(
            (c.frequency_hz, c.amplitude, c.label) for c in fit.components)

    current_fit, current_run, at_limit = {}, {}, np.zeros(int(in_fit.sum()), dtype=bool)
    for amb in AMB_LABELS:
        for ax in "xy":
            name = f"controller.i_{ax}_{amb}"
            if not series.has(name):
                continue
            i = np.abs(series.channel(name))
            current_fit[f"{amb}_{ax}"] = float(i[in_fit].max())
            current_run[f"{amb}_{ax}"] = float(i.max())
            at_limit |= i[in_fit] >= current_limit_a * (1.0 - 1e-9)
    fraction = float(at_limit.mean()) if current_fit else None
    return RunAnalysis(f_inner_hz, f_outer_hz, steady, probes, fits,
                       peaks("rotor.x_disk1"), peaks("rotor.y_disk1"), current_limit_a,
                       current_fit, current_run, fraction)
