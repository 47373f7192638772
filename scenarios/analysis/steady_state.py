r"""Steady state of a run, judged from the record, and the frequency content of it.

The steady state is judged, not assumed. The record is cut, counting back from its
end, into consecutive non-overlapping windows :math:`W_0` (the last), :math:`W_1`,
:math:`W_2`, ... of length ``window_s`` (a partial window at the start is left out).
In each window and for every judged channel :math:`x`, the mean :math:`c` and the
complex amplitudes :math:`X_i, X_o` at the rotation frequencies f_i and f_o are
fitted jointly by least squares (:func:`~scenarios.analysis.harmonics.fit_harmonics`), together
with every combination frequency :math:`|m f_o + n f_i|` (:math:`|m| + |n| \le`
``max_order``) that the window resolves (spacing :math:`\ge 1/T_W`) as nuisance terms,
so that steady combination content does not leak into :math:`c, X_i, X_o`. The
rest amplitude :math:`r = \sqrt{2}\,\mathrm{RMS}\bigl(x - c - \mathrm{Re}(X_i
e^{j 2\pi f_i t}) - \mathrm{Re}(X_o e^{j 2\pi f_o t})\bigr)`, all but the mean and the
two rotation components, is steady in a steady state and catches a transient at any
other frequency (e.g. a decaying natural mode).
Window :math:`W_k` agrees with the last one when, for every channel,

.. math::

    \max\bigl(|c_k - c_0|,\ |X_{i,k} - X_{i,0}|,\ |X_{o,k} - X_{o,0}|,\ |r_k - r_0|\bigr)
    \le \varepsilon\, s,
    \qquad
    s = \max\bigl(|X_{i,0}|,\ |X_{o,0}|,\ \mathrm{RMS}_{W_0}(x - \bar x)\bigr),

with :math:`\varepsilon` = ``tolerance``; the scale :math:`s` is the largest of the
two rotation components and the RMS of the channel about its mean in the last window,
so a tiny component does not make the criterion impossible. The amplitudes are
complex (phases referred to t = 0), so a drifting phase counts as a change too. The
response is settled from the start of :math:`W_K`, the earliest window such that
:math:`W_1 \dots W_K` all agree with :math:`W_0`; it is settled only if :math:`K \ge 1`
(at least the last two windows agree).

Because a window's fit averages over :math:`T_W`, a transient with a decaying envelope
:math:`a(t)` is accepted once its window average falls below :math:`\varepsilon s`: the
judged settle time lies after :math:`t^* - T_W/2`, :math:`a(t^*) = \varepsilon s`
(convexity of the envelope), and, the windows being a grid, not later than
:math:`t^* + T_W`.

The settled span is then analysed by :func:`fit_components` (all combination
frequencies at once, no scalloping) and :func:`amplitude_spectrum` (Hann window,
coherent-gain scaled); :func:`scenarios.analysis.run_analysis.analyse_run` gathers what a run's
report needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.signal import get_window

from scenarios.analysis.harmonics import (
    CombinationFrequency,
    combination_frequencies,
    fit_harmonics,
)
from scenarios.cosim.master.recorder import TimeSeries

__all__ = [
    "AMB_LABELS", "PROBES", "RESOLUTION_PERIODS", "Component", "ComponentFit", "SteadyState",
    "SteadyStateSettings", "WindowNeed", "amplitude_spectrum", "fit_components",
    "fit_components_of", "fitted_combinations", "judge_steady_state", "shortest_window",
]

PROBES = ("amb1", "disk1", "isb_inner", "disk2", "amb2", "amb3", "disk3", "disk4", "isb_outer")
"""Rotor probes in FE node order 1…9 (channels ``rotor.x_<probe>``, ``rotor.y_<probe>``)."""
AMB_LABELS = ("amb1", "amb2", "amb3")
_QUANTITIES = ("mean", "amplitude at f_i", "amplitude at f_o", "rest amplitude")


@dataclass(frozen=True)
class SteadyStateSettings:
    """How the steady state is judged and which components are fitted.

    Parameters
    ----------
    window_s : float
        Length of one judging window (s), > 0.
    tolerance : float
        Relative agreement of a window with the last one (-), 0 < tolerance < 1.
    max_order : int
        Largest |m| + |n| of the combination frequencies m f_o ± n f_i fitted (-), >= 1.
    min_separation_hz : float
        Combination frequencies closer than this to a lower-order one are dropped (Hz).
    drift_order : int
        Degree of the polynomial drift of the mean fitted with the components over the
        settled span (0 = a constant mean). The static offset of a loaded rotor decays
        under the PID's integral action (time constant about 0.4 s at the paper's gains);
        what is left of it after settling would otherwise leak into the lowest
        combination frequency, f_o - f_i.
    """

    window_s: float = 0.3
    tolerance: float = 0.01
    max_order: int = 3
    min_separation_hz: float = 0.5
    drift_order: int = 2

    def __post_init__(self) -> None:
        if not (math.isfinite(self.window_s) and self.window_s > 0.0):
            raise ValueError(f"window_s must be a finite length > 0 s, got {self.window_s!r}")
        if not 0.0 < self.tolerance < 1.0:
            raise ValueError(f"tolerance must be in (0, 1), got {self.tolerance!r}")
        if isinstance(self.max_order, bool) or not isinstance(self.max_order, int) \
                or self.max_order < 1:
            raise ValueError(f"max_order must be an integer >= 1, got {self.max_order!r}")
        if isinstance(self.drift_order, bool) or not isinstance(self.drift_order, int) \
                or not 0 <= self.drift_order <= 4:
            raise ValueError(f"drift_order must be an integer 0-4, got {self.drift_order!r}")
        if not (math.isfinite(self.min_separation_hz) and self.min_separation_hz > 0.0):
            raise ValueError("min_separation_hz must be a finite frequency > 0 Hz, got "
                             f"{self.min_separation_hz!r}")


@dataclass(frozen=True)
class SteadyState:
    """The judged steady state of a record.

    Attributes
    ----------
    settled : bool
        True when at least the last two windows agree.
    settle_time_s : float or None
        Start of the earliest agreeing window (s); None when not settled.
    fit_start_s, fit_stop_s : float
        Span to fit (s): from the settle time (or the start of the last window when
        not settled) to the end of the record.
    windows : int
        Windows in the fit span (the agreeing ones, the last included).
    reason : str
        One line: why it is (not) settled.
    """

    settled: bool
    settle_time_s: float | None
    fit_start_s: float
    fit_stop_s: float
    windows: int
    reason: str


def _judge_frequencies(f_i: float, f_o: float, s: SteadyStateSettings, window_s: float,
                       nyquist_hz: float) -> tuple[np.ndarray, bool]:
    """f_i, f_o (one of them when closer than the separation), then resolvable combinations."""
    separation = max(s.min_separation_hz, 1.0 / window_s)
    single = abs(f_o - f_i) < s.min_separation_hz
    found = [f_i] if single else [f_i, f_o]
    for order in range(2, s.max_order + 1):
        for m in range(-order, order + 1):
            for n in {order - abs(m), abs(m) - order}:
                f = abs(m * f_o + n * f_i)
                if separation <= f < nyquist_hz - separation and all(
                        abs(f - g) >= separation for g in found):
                    found.append(f)
    return np.array(found), single


def _window_states(t: np.ndarray, x: np.ndarray, freqs: np.ndarray, single: bool
                   ) -> np.ndarray:
    """(c, X_i, X_o, r) of one window, complex, per channel: ``x`` (n, m) -> (m, 4)."""
    amps, mean = fit_harmonics(t, x, freqs)
    k = 1 if single else 2
    rotation = np.real(np.exp(2j * np.pi * np.outer(t, freqs[:k])) @ amps[:k])  # (n, m)
    rest = math.sqrt(2.0) * np.sqrt(np.mean((x - mean[None, :] - rotation) ** 2, axis=0))
    return np.column_stack([mean, amps[0], amps[k - 1], rest]).astype(complex)


def judge_steady_state(series: TimeSeries, channels: Sequence[str], f_inner_hz: float,
                       f_outer_hz: float, settings: SteadyStateSettings | None = None
                       ) -> SteadyState:
    """Judge from the record when the response at f_i and f_o has settled (module docstring).

    Parameters
    ----------
    series : TimeSeries
        The run's record (uniformly sampled).
    channels : sequence of str
        Channels judged together (all must be recorded), e.g. every ``rotor.x_*``.
    f_inner_hz, f_outer_hz : float
        Rotation frequencies f_i = |ω_i|/2π and f_o = |ω_o|/2π (Hz).
    settings : SteadyStateSettings, optional
        Window length, tolerance and fitted orders.

    Returns
    -------
    SteadyState
    """
    s = settings or SteadyStateSettings()
    names = list(channels)
    if not names:
        raise ValueError("channels must name at least one recorded channel")
    t = np.asarray(series.t_s, dtype=float)
    stop = float(t[-1]) if t.size else 0.0
    dt = (t[-1] - t[0]) / (t.size - 1) if t.size > 1 else math.inf
    n_per = max(int(round(s.window_s / dt)), 1) if math.isfinite(dt) else t.size + 1
    n_win = t.size // n_per
    if n_win < 2:
        start = float(t[-n_per]) if n_win == 1 else (float(t[0]) if t.size else 0.0)
        return SteadyState(False, None, start, stop, n_win,
                           f"record of {t.size * dt if t.size > 1 else 0.0:.3g} s is "
                           f"shorter than two {s.window_s:g} s windows")
    freqs, single = _judge_frequencies(f_inner_hz, f_outer_hz, s, n_per * dt, 0.5 / dt)
    if n_per <= 2 * freqs.size + 1:
        raise ValueError(f"window_s = {s.window_s:g} s holds only {n_per} samples; the fit "
                         f"needs more than {2 * freqs.size + 1}")
    data = np.column_stack([np.asarray(series.channel(name), dtype=float) for name in names])

    def states(k: int) -> np.ndarray:
        """(channel, quantity) of window k from the end: every channel in one fit."""
        sl = slice(t.size - (k + 1) * n_per, t.size - k * n_per)
        return _window_states(t[sl], data[sl], freqs, single)

    last = states(0)
    scales = []
    for x, st in zip(data.T, last, strict=True):
        rms = float(np.std(x[t.size - n_per:]))
        scales.append(max(abs(st[1]), abs(st[2]), rms))

    def worst_change(k: int) -> tuple[float, str, str]:
        worst = (0.0, names[0], _QUANTITIES[0])
        for name, st, st0, scale in zip(names, states(k), last, scales, strict=True):
            diff = np.abs(st - st0)
            rel = diff / scale if scale > 0.0 else np.where(diff == 0.0, 0.0, np.inf)
            q = int(np.argmax(rel))
            if rel[q] > worst[0]:
                worst = (float(rel[q]), name, _QUANTITIES[q])
        return worst

    k_agree, largest = 0, (0.0, names[0], _QUANTITIES[0])
    first_disagreement = None
    for k in range(1, n_win):
        change = worst_change(k)
        if change[0] > s.tolerance:
            first_disagreement = change
            break
        k_agree = k
        largest = max(largest, change)
    window_start = float(t[t.size - (k_agree + 1) * n_per])
    tol_pct = 100.0 * s.tolerance
    if k_agree == 0:
        rel, name, quantity = first_disagreement
        return SteadyState(False, None, window_start, stop, 1,
                           f"{quantity} still changing by {100.0 * rel:.3g} % between the "
                           f"last two {s.window_s:g} s windows ({name}; tolerance "
                           f"{tol_pct:g} %)")
    note = " (from the earliest window of the record)" if k_agree == n_win - 1 else ""
    return SteadyState(True, window_start, window_start, stop, k_agree + 1,
                       f"mean and amplitudes at f_i, f_o of {len(names)} channel(s) agree "
                       f"within {tol_pct:g} % over the last {k_agree + 1} windows of "
                       f"{s.window_s:g} s{note}; largest change {100.0 * largest[0]:.2g} % "
                       f"({largest[2]}, {largest[1]})")


@dataclass(frozen=True)
class Component:
    """One fitted sine ``amplitude · cos(2π f t + phase_rad)`` at f = m f_o + n f_i.

    Attributes
    ----------
    m, n : int
        Orders of f_o and f_i (n may be negative).
    label : str
        E.g. ``"f_i"``, ``"2f_o-f_i"``.
    frequency_hz : float
        Frequency (Hz).
    amplitude : float
        Amplitude (unit of the signal), >= 0.
    phase_rad : float
        Phase at t = 0 (rad).
    """

    m: int
    n: int
    label: str
    frequency_hz: float
    amplitude: float
    phase_rad: float


@dataclass(frozen=True)
class ComponentFit:
    """Mean and combination components of a signal, fitted jointly.

    Attributes
    ----------
    mean : float
        Fitted constant (unit of the signal).
    components : tuple of Component
        Sorted by frequency.
    """

    mean: float
    components: tuple[Component, ...]

    def component(self, label: str) -> Component:
        """The component of that label (``KeyError`` when not fitted)."""
        for c in self.components:
            if c.label == label:
                return c
        raise KeyError(f"no component {label!r}; fitted: "
                       f"{', '.join(c.label for c in self.components)}")

    def amplitude(self, label: str) -> float:
        """Amplitude of the component of that label (unit of the signal)."""
        return self.component(label).amplitude


#: Periods of the closest spacing of the fitted frequencies that one analysis window must
#: hold (-): the shortest window is ``RESOLUTION_PERIODS / spacing``. The joint
#: least-squares fit of the Fig. 10 frequencies (f_i, f_o and every combination of
#: order <= 3, the mean and a quadratic drift, all 6.37 Hz apart) amplifies white
#: noise in an amplitude, against isolated sines, by 9.7 at 0.75 periods, 3.8 at 1,
#: 1.34 at 1.5 and 1.07 at 1.91 (the default 0.3 s window); below about half a period
#: the fit is singular (amplitudes of metres from micrometres of response). 1.5
#: keeps that amplification below 1.4.
RESOLUTION_PERIODS = 1.5


@dataclass(frozen=True)
class WindowNeed:
    """The shortest analysis window that separates the fitted frequencies.

    Attributes
    ----------
    window_s : float
        ``RESOLUTION_PERIODS / spacing_hz`` (s); 0 when nothing is fitted.
    spacing_hz : float
        Closest spacing of the fitted frequencies and 0 Hz (the mean) (Hz).
    pair : str
        The closest pair, e.g. ``"f_i and f_o"`` or ``"f_o-f_i and the mean"``.
    """

    window_s: float
    spacing_hz: float
    pair: str


def fitted_combinations(f_inner_hz: float, f_outer_hz: float, settings: SteadyStateSettings,
                        nyquist_hz: float) -> list[CombinationFrequency]:
    """The combination frequencies :func:`fit_components_of` fits: those of
    :func:`~scenarios.analysis.harmonics.combination_frequencies` below ``nyquist_hz`` (Hz)."""
    combos = combination_frequencies(f_inner_hz, f_outer_hz, settings.max_order,
                                     settings.min_separation_hz)
    return [c for c in combos if c.frequency_hz < nyquist_hz]


def shortest_window(f_inner_hz: float, f_outer_hz: float, settings: SteadyStateSettings,
                    nyquist_hz: float) -> WindowNeed:
    """The shortest window that separates what :func:`fit_components_of` fits.

    A window of length T resolves two frequencies Δf apart when it holds
    :data:`RESOLUTION_PERIODS` periods of their beat, T Δf >= RESOLUTION_PERIODS; the
    mean (and drift) counts as a component at 0 Hz.

    Parameters
    ----------
    f_inner_hz, f_outer_hz : float
        f_i and f_o (Hz), > 0.
    settings : SteadyStateSettings
        ``max_order`` and ``min_separation_hz`` of the fitted frequencies.
    nyquist_hz : float
        Nyquist frequency of the record (Hz): frequencies at or above it are not fitted.

    Returns
    -------
    WindowNeed
    """
    combos = fitted_combinations(f_inner_hz, f_outer_hz, settings, nyquist_hz)
    if not combos:
        return WindowNeed(0.0, math.inf, "")
    points = [(0.0, "the mean"), *((c.frequency_hz, c.label) for c in combos)]
    gaps = [(b[0] - a[0], a[1], b[1]) for a, b in zip(points[:-1], points[1:], strict=True)]
    smallest = min(g[0] for g in gaps)
    gap, low, high = next(g for g in gaps if g[0] <= smallest * (1.0 + 1e-9))  # the lowest
    return WindowNeed(RESOLUTION_PERIODS / gap, gap,
                      f"{high} and the mean" if low == "the mean" else f"{low} and {high}")


def fit_components(t_s: np.ndarray, x: np.ndarray, f_inner_hz: float, f_outer_hz: float,
                   settings: SteadyStateSettings | None = None) -> ComponentFit:
    """:func:`fit_components_of` of one channel (see there)."""
    return fit_components_of(t_s, np.asarray(x, dtype=float)[:, None], f_inner_hz, f_outer_hz,
                             settings)[0]


def fit_components_of(t_s: np.ndarray, x: np.ndarray, f_inner_hz: float, f_outer_hz: float,
                      settings: SteadyStateSettings | None = None) -> list[ComponentFit]:
    """Joint least-squares fit of the mean and of f_i, f_o and their combinations.

    Parameters
    ----------
    t_s : ndarray
        Sample times (s), 1-D.
    x : ndarray
        Samples (any unit), shape (len(t_s), m): m channels fitted at once.
    f_inner_hz, f_outer_hz : float
        f_i and f_o (Hz).
    settings : SteadyStateSettings, optional
        ``max_order`` and ``min_separation_hz`` of
        :func:`~scenarios.analysis.harmonics.combination_frequencies`; frequencies at or above
        the Nyquist frequency of the samples are left out.

    Returns
    -------
    list of ComponentFit
        One per channel (column of ``x``).
    """
    s = settings or SteadyStateSettings()
    t = np.asarray(t_s, dtype=float)
    nyquist = 0.5 * (t.size - 1) / (t[-1] - t[0]) if t.size > 1 else math.inf
    combos = fitted_combinations(f_inner_hz, f_outer_hz, s, nyquist)
    amps, means = fit_harmonics(t, np.asarray(x, dtype=float),
                                np.array([c.frequency_hz for c in combos]),
                                drift_order=s.drift_order)
    return [ComponentFit(float(means[j]), tuple(
        Component(c.m, c.n, c.label, c.frequency_hz, float(abs(a)), float(np.angle(a)))
        for c, a in zip(combos, amps[:, j], strict=True))) for j in range(amps.shape[1])]


def amplitude_spectrum(t_s: np.ndarray, x: np.ndarray, window: str = "hann"
                       ) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum, mean removed, scaled by the window's coherent gain.

    A sine of amplitude A on a bin reads A; between bins it reads less (scalloping,
    at most 1.42 dB for Hann).

    Parameters
    ----------
    t_s, x : ndarray
        Uniform sample times (s) and samples, 1-D, same length (>= 2).
    window : str
        Any name :func:`scipy.signal.get_window` accepts (periodic form).

    Returns
    -------
    freq_hz : ndarray
        Bin frequencies 0 … f_s/2 (Hz).
    amplitude : ndarray
        Amplitude per bin (unit of x).
    """
    t = np.asarray(t_s, dtype=float)
    y = np.asarray(x, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 2:
        raise ValueError(f"t_s and x must be 1-D of equal length >= 2, got {t.shape}, {y.shape}")
    w = get_window(window, t.size)
    spectrum = np.abs(np.fft.rfft((y - y.mean()) * w)) / w.sum()
    spectrum[1:] *= 2.0
    if t.size % 2 == 0:
        spectrum[-1] *= 0.5  # the Nyquist bin has no mirror
    return np.fft.rfftfreq(t.size, (t[-1] - t[0]) / (t.size - 1)), spectrum
