"""Figures of one scenario run (Agg canvas, no pyplot, no global matplotlib state).

Each ``plot_*`` function writes one PNG and returns its path;
:func:`write_run_figures` writes all of them with fixed names:

* ``disk1_time_history.png``: x and y of disk 1 against t, settle time and fit window;
* ``orbits.png``: shaft-centre orbits at the nine rotor probes over the fit window;
* ``disk1_spectrum.png``: amplitude spectrum of disk 1 with the fitted m f_o ± n f_i
  components labelled (paper Figs 9–10);
* ``amb1_vertical_current.png``: AMB 1 vertical control current against the limit
  (paper Fig. 12);
* ``force_current.png``: (i_y, f_y) of each AMB over the bearing-capacity curves
  (paper Figs 9c/10c).

A long record is drawn with bounded cost (:mod:`scenarios.analysis.trace_decimation`):
time traces and the spectrum with at most ``max_points`` points each (min/max per
bucket, the peaks kept exactly), the orbits and the (i, f) trajectories over the last
:data:`~scenarios.analysis.trace_decimation.PARAMETRIC_POINTS` samples of the fit window
(the span drawn is in the title); ``max_points = None`` draws every sample.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.patches import Circle

from amb_nmcm.capacity import BearingCapacityCurves
from scenarios.analysis.figure_canvas import new_figure, save_png, tex
from scenarios.analysis.run_analysis import RunAnalysis
from scenarios.analysis.steady_state import (
    PROBES,
    ComponentFit,
    SteadyState,
    amplitude_spectrum,
    fit_components,
)
from scenarios.analysis.trace_decimation import (
    FIGURE_POINTS,
    PARAMETRIC_POINTS,
    minmax_decimate,
    tail,
)
from scenarios.cosim.master.recorder import TimeSeries

__all__ = [
    "plot_current", "plot_force_current", "plot_orbits", "plot_spectrum", "plot_time_history",
    "write_run_figures",
]

_NODE = {p: k + 1 for k, p in enumerate(PROBES)}


def _length_unit(values_m: np.ndarray) -> tuple[float, str]:
    """Factor and unit for lengths: mm from 1 mm up, µm below."""
    peak = float(np.max(np.abs(values_m))) if values_m.size else 0.0
    return (1e3, "mm") if peak >= 1e-3 else (1e6, "µm")


def _probe_title(probe: str) -> str:
    return f"{probe.replace('_', ' ')} (node {_NODE[probe]})" if probe in _NODE else probe


def plot_time_history(series: TimeSeries, probe: str, path: str | Path,
                      steady: SteadyState | None = None,
                      max_points: int | None = FIGURE_POINTS) -> Path:
    """x and y of a rotor probe against t, with the settle time and the fit window.

    Parameters
    ----------
    series : TimeSeries
        The run's record with ``rotor.x_<probe>`` and ``rotor.y_<probe>`` (m).
    probe : str
        E.g. ``"disk1"``.
    path : str or Path
        PNG to write.
    steady : SteadyState, optional
        Marks the settle time (vertical line) and shades the fit window.
    max_points : int or None
        Points per trace at most (min/max decimation; None: every sample).
    """
    t = series.t_s
    xy = [series.channel(f"rotor.{ax}_{probe}") for ax in "xy"]
    factor, unit = _length_unit(np.concatenate(xy))
    fig = new_figure(9.0, 5.5)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, name, v, colour in zip(axes, "xy", xy, ("C0", "C1"), strict=True):
        ax.plot(*minmax_decimate(t, v * factor, max_points), lw=0.6, color=colour,
                label=name)
        if steady is not None:
            span = "fit window" if steady.settled else "last window (not settled)"
            ax.axvspan(steady.fit_start_s, steady.fit_stop_s, color="C2", alpha=0.12,
                       label=span)
            if steady.settle_time_s is not None:
                ax.axvline(steady.settle_time_s, color="k", ls="--", lw=0.9,
                           label=f"settled, t = {steady.settle_time_s:.3g} s")
        ax.set_ylabel(f"{name} ({unit})")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    handles, labels = axes[0].get_legend_handles_labels()
    handles.insert(1, axes[1].get_lines()[0])
    labels.insert(1, "y")
    fig.legend(handles, labels, loc="outside upper right", ncols=len(labels), fontsize=8)
    state = "" if steady is None else (
        f" — steady from t = {steady.settle_time_s:.3g} s" if steady.settled
        else " — not settled")
    fig.suptitle(f"{_probe_title(probe)}: displacement{state}", x=0.02, ha="left")
    return save_png(fig, path)


def plot_orbits(series: TimeSeries, path: str | Path, fit_start_s: float,
                clearance_m: float | None = None,
                max_points: int | None = PARAMETRIC_POINTS) -> Path:
    """Shaft-centre orbits (µm, equal aspect) at every rotor probe over the fit window.

    Parameters
    ----------
    series : TimeSeries
        The run's record; probes without both ``rotor.x_*`` and ``rotor.y_*`` are
        marked "not recorded".
    path : str or Path
        PNG to write.
    fit_start_s : float
        Start of the fit window (s); the orbit is drawn from there to the end.
    clearance_m : float, optional
        Touchdown clearance at the AMBs (m): drawn as a circle about the bearing
        centre when the orbit would stay visible next to it, otherwise written in the
        panel.
    max_points : int or None
        Samples drawn at most: the last ones of the fit window (None: all of them).
    """
    keep = _last_of_window(series.t_s, fit_start_s, max_points)
    fig = new_figure(10.0, 10.0)
    axes = fig.subplots(3, 3)
    for ax, probe in zip(axes.ravel(), PROBES, strict=True):
        ax.set_title(_probe_title(probe), fontsize=10)
        names = [f"rotor.{c}_{probe}" for c in "xy"]
        if not all(series.has(n) for n in names):
            ax.text(0.5, 0.5, "not recorded", ha="center", va="center", transform=ax.transAxes)
            ax.set_axis_off()
            continue
        x, y = (1e6 * series.channel(n)[keep] for n in names)
        ax.plot(x, y, lw=0.6, color="C0", label="orbit")
        ax.plot(x.mean(), y.mean(), "+", color="C3", ms=8, label="mean position")
        if clearance_m is not None and probe.startswith("amb"):
            reach = float(np.max(np.hypot(x, y)))
            c_um = 1e6 * clearance_m
            if reach >= 0.1 * c_um:
                ax.add_patch(_circle(c_um))
                ax.plot([0.0], [0.0], "x", color="C3", ms=5, label="bearing centre")
            else:
                ax.set_title(f"{_probe_title(probe)}\nclearance {1e3 * clearance_m:.3g} mm "
                             "(circle off scale)", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (µm)")
        ax.set_ylabel("y (µm)")
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(useOffset=False)
    legend: dict = {}
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(lab, h)
    if legend:
        fig.legend(list(legend.values()), list(legend), loc="outside lower center",
                   ncols=len(legend), fontsize=9)
    fig.suptitle(f"Shaft-centre orbits, {_span(series.t_s, keep, fit_start_s)} (y vertical)")
    return save_png(fig, path)


def _last_of_window(t_s: np.ndarray, start_s: float, max_points: int | None) -> slice:
    """The samples from ``start_s`` on, at most the last ``max_points`` of them."""
    first = int(np.searchsorted(t_s, start_s, side="left"))
    last = tail(t_s.size - first, max_points)
    return slice(first + last.start, first + last.stop)


def _span(t_s: np.ndarray, keep: slice, start_s: float) -> str:
    """``t ≥ start`` or, when the samples drawn begin later, the span drawn."""
    drawn = t_s[keep]
    if drawn.size and keep.start > int(np.searchsorted(t_s, start_s, side="left")):
        return (f"last {drawn[-1] - drawn[0]:.3g} s (t ≥ {drawn[0]:.4g} s) of the fit "
                f"window t ≥ {start_s:.3g} s")
    return f"t ≥ {start_s:.3g} s"


def _circle(radius: float) -> Circle:
    return Circle((0.0, 0.0), radius, fill=False, ls="--", color="C3", lw=1.0,
                  label="touchdown clearance")


def plot_spectrum(series: TimeSeries, probe: str, path: str | Path,
                  fit: tuple[ComponentFit, ComponentFit] | None, f_inner_hz: float,
                  f_outer_hz: float, fit_start_s: float,
                  max_points: int | None = FIGURE_POINTS) -> Path:
    """Hann amplitude spectrum (log) of x and y of a probe with the fitted components.

    Parameters
    ----------
    series : TimeSeries
        The run's record with ``rotor.x_<probe>`` and ``rotor.y_<probe>`` (m).
    probe : str
        E.g. ``"disk1"``.
    path : str or Path
        PNG to write.
    fit : (ComponentFit, ComponentFit) or None
        Component fits of x and y over the fit window (m); fitted here when None.
    f_inner_hz, f_outer_hz : float
        f_i and f_o (Hz); the plot spans 0 … 4 f_o.
    fit_start_s : float
        Start of the fit window (s).
    max_points : int or None
        Points of each drawn spectrum at most (min/max decimation; None: every bin).

    Notes
    -----
    A fitted component is labelled when its amplitude exceeds 1e-4 of that at f_i;
    f_i and f_o are always labelled.
    """
    keep = series.t_s >= fit_start_s
    t = series.t_s[keep]
    if fit is None:
        fit = tuple(fit_components(t, series.channel(f"rotor.{ax}_{probe}")[keep],
                                   f_inner_hz, f_outer_hz) for ax in "xy")
    f_max = 4.0 * max(f_inner_hz, f_outer_hz)
    fig = new_figure(10.0, 7.0)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, name, comp in zip(axes, "xy", fit, strict=True):
        freq, amp = amplitude_spectrum(t, series.channel(f"rotor.{name}_{probe}")[keep])
        shown = freq <= f_max
        ax.semilogy(*minmax_decimate(freq[shown], 1e6 * amp[shown], max_points), lw=0.8,
                    color="C0", label="Hann spectrum (coherent gain)")
        a_fi = comp.amplitude("f_i")
        marks = [c for c in comp.components if c.frequency_hz <= f_max]
        labelled = [c for c in marks if c.amplitude > 1e-4 * a_fi or c.label in ("f_i", "f_o")]
        ax.plot([c.frequency_hz for c in marks], [1e6 * max(c.amplitude, 1e-30) for c in marks],
                "o", mfc="none", color="C3", ms=5, label="least-squares fit")
        for c in labelled:
            ax.annotate(tex(c.label), (c.frequency_hz, 1e6 * c.amplitude),
                        xytext=(0, 6), textcoords="offset points", rotation=90,
                        ha="center", va="bottom", fontsize=8)
        for f in (f_inner_hz, f_outer_hz):
            ax.axvline(f, color="0.5", ls=":", lw=0.8)
        top = 1e6 * max(float(amp[shown].max()), max(c.amplitude for c in marks))
        low = min([1e6 * c.amplitude for c in labelled] + [1e-5 * top])
        ax.set_ylim(0.3 * low, 30.0 * top)
        ax.set_xlim(0.0, f_max)
        ax.set_ylabel(f"{name} amplitude (µm)")
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("frequency (Hz)")
    fig.suptitle(f"{_probe_title(probe)}: spectrum over t ≥ {fit_start_s:.3g} s "
                 f"($f_i$ = {f_inner_hz:.2f} Hz, $f_o$ = {f_outer_hz:.2f} Hz)")
    return save_png(fig, path)


def _axis_name(channel: str) -> str:
    """``controller.i_y_amb1`` -> ``AMB 1 vertical (y)``."""
    parts = channel.split(".")[-1].split("_")
    if len(parts) == 3 and parts[0] == "i" and parts[2].startswith("amb"):
        direction = {"x": "horizontal (x)", "y": "vertical (y)"}.get(parts[1], parts[1])
        return f"AMB {parts[2][3:]} {direction}"
    return channel


def plot_current(series: TimeSeries, path: str | Path, channel: str = "controller.i_y_amb1",
                 limit_a: float = 3.0, max_points: int | None = FIGURE_POINTS) -> Path:
    """A control current against t with the ±limit lines, and the last 0.2 s zoomed.

    Parameters
    ----------
    series : TimeSeries
        The run's record.
    path : str or Path
        PNG to write.
    channel : str
        Control-current channel (A).
    limit_a : float
        Current limit (A).
    max_points : int or None
        Points per trace at most (min/max decimation; None: every sample).
    """
    t, i = series.t_s, series.channel(channel)
    fig = new_figure(9.0, 5.5)
    axes = fig.subplots(2, 1)
    zoom = t >= t[-1] - 0.2
    for ax, keep, what in ((axes[0], slice(None), "whole run"), (axes[1], zoom, "last 0.2 s")):
        ax.plot(*minmax_decimate(t[keep], i[keep], max_points), lw=0.7, color="C0",
                label="$i_c$")
        for sign in (1.0, -1.0):
            ax.axhline(sign * limit_a, color="C3", ls="--", lw=0.9,
                       label=f"±{limit_a:g} A limit" if sign > 0 else None)
        ax.set_ylim(-1.15 * limit_a, 1.15 * limit_a)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("control current (A)")
        ax.set_title(what, fontsize=10, loc="left")
        ax.grid(True, alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside upper right", ncols=2,
               fontsize=8)
    fig.suptitle(f"{_axis_name(channel)} control current", x=0.02, ha="left")
    return save_png(fig, path)


def plot_force_current(series: TimeSeries, path: str | Path,
                       capacity_curves: BearingCapacityCurves | None,
                       amb_labels: Sequence[str] = ("amb1", "amb2", "amb3"),
                       fit_start_s: float | None = None,
                       max_points: int | None = PARAMETRIC_POINTS) -> Path:
    """(i_y, f_y) of each AMB over the fit window on the bearing-capacity curves.

    Parameters
    ----------
    series : TimeSeries
        The run's record with ``controller.i_y_<amb>`` (A) and ``<amb>.fy`` (N).
    path : str or Path
        PNG to write.
    capacity_curves : BearingCapacityCurves or None
        Force against control current (NMCM solid, linear law dashed) at each
        eccentricity ratio; None draws the trajectories alone.
    amb_labels : sequence of str
        One panel per AMB.
    fit_start_s : float, optional
        Start of the fit window (s); the whole run when None.
    max_points : int or None
        Samples drawn at most: the last ones of the window (None: all of them).
    """
    start = float(series.t_s[0]) if fit_start_s is None else fit_start_s
    keep = _last_of_window(series.t_s, start, max_points)
    fig = new_figure(4.2 * len(amb_labels), 4.2)
    axes = np.atleast_1d(fig.subplots(1, len(amb_labels), squeeze=False)[0])
    for ax, amb in zip(axes, amb_labels, strict=True):
        ax.set_title(f"AMB {amb[3:]}" if amb.startswith("amb") else amb)
        if capacity_curves is not None:
            for k, e in enumerate(capacity_curves.eccentricity_ratio):
                colour = f"C{k + 1}"
                ax.plot(capacity_curves.control_current_a, capacity_curves.nmcm_force_n[k],
                        "-", color=colour, lw=1.2, label=f"NMCM, e = {100 * e:.0f} %")
                ax.plot(capacity_curves.control_current_a, capacity_curves.linear_force_n[k],
                        "--", color=colour, lw=0.8, label=f"linear, e = {100 * e:.0f} %")
        names = (f"controller.i_y_{amb}", f"{amb}.fy")
        if all(series.has(n) for n in names):
            i, f = (series.channel(n)[keep] for n in names)
            ax.plot(i, f, "-", color="k", lw=0.9, label="run $(i_y, f_y)$")
        else:
            ax.text(0.5, 0.5, "not recorded", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel("control current $i_y$ (A)")
        ax.set_ylabel("force $f_y$ (N)")
        ax.grid(True, alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(loc="upper left", fontsize=7)
    span = _span(series.t_s, keep, start)
    if fit_start_s is None and span.startswith("t ≥"):
        span = "whole run"
    fig.suptitle(f"AMB force against control current ({span}) on the bearing-capacity curves")
    return save_png(fig, path)


def write_run_figures(series: TimeSeries, analysis: RunAnalysis, out_dir: str | Path,
                      capacity_curves: BearingCapacityCurves | None = None,
                      clearance_m: float | None = None, current_limit_a: float = 3.0,
                      skipped: dict[str, str] | None = None) -> list[Path]:
    """All figures of a run into ``out_dir`` (fixed names, see the module docstring).

    A figure with nothing to draw (disk 1, the AMB 1 vertical current, or the AMB
    forces and currents with no capacity curves not recorded) is left out. A figure
    that cannot be drawn (e.g. a diverged run's non-finite values) is skipped, its
    one-line reason put into ``skipped`` (file name -> reason) if given. Returns the
    paths written.
    """
    out = Path(out_dir)
    steady = analysis.steady
    paths: list[Path] = []
    skipped = {} if skipped is None else skipped

    def draw(name: str, plot: Callable[[Path], Path]) -> None:
        try:
            paths.append(plot(out / name))
        except (ValueError, FloatingPointError, OverflowError, RuntimeError) as exc:
            (out / name).unlink(missing_ok=True)
            first = str(exc).splitlines()[0] if str(exc) else ""
            skipped[name] = f"{type(exc).__name__}: {first}"
        except BaseException:
            (out / name).unlink(missing_ok=True)  # an abort leaves no half-written figure
            raise

    disk1 = ("rotor.x_disk1", "rotor.y_disk1")
    if all(series.has(n) for n in disk1):
        draw("disk1_time_history.png", lambda p: plot_time_history(series, "disk1", p, steady))
    draw("orbits.png", lambda p: plot_orbits(series, p, steady.fit_start_s, clearance_m))
    if all(series.has(n) for n in disk1):
        fits = analysis.fits.get(disk1[0]), analysis.fits.get(disk1[1])
        draw("disk1_spectrum.png", lambda p: plot_spectrum(
            series, "disk1", p, None if None in fits else fits, analysis.f_inner_hz,
            analysis.f_outer_hz, steady.fit_start_s))
    if series.has("controller.i_y_amb1"):
        draw("amb1_vertical_current.png", lambda p: plot_current(
            series, p, "controller.i_y_amb1", current_limit_a))
    ambs = ("amb1", "amb2", "amb3")
    if capacity_curves is not None or any(
            series.has(f"controller.i_y_{a}") and series.has(f"{a}.fy") for a in ambs):
        draw("force_current.png", lambda p: plot_force_current(
            series, p, capacity_curves, ambs, steady.fit_start_s))
    return paths
