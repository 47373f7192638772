"""The figure of a real-time run: ``realtime_latency.png`` (Agg canvas, no pyplot).

Three panels: the histogram of the step computation times (logarithmic bins) with h
marked, the histogram of the lateness against the deadlines with the deadline (0) marked,
and the lateness against the simulated time (a machine too slow for real time
falls behind along a straight line).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from scenarios.analysis.figure_canvas import new_figure, save_png
from scenarios.cosim.realtime.pacer import RealTimeReport

__all__ = ["FIGURE_NAME", "plot_realtime_latency"]

#: File name of the figure in the run folder.
FIGURE_NAME = "realtime_latency.png"


def _time_unit(values_ns: np.ndarray) -> tuple[float, str]:
    """Factor from ns and unit for durations: µs up to 10 ms, ms up to 10 s, then s."""
    peak = float(np.max(np.abs(values_ns))) if values_ns.size else 0.0
    if peak < 1e7:
        return 1e-3, "µs"
    return (1e-6, "ms") if peak < 1e10 else (1e-9, "s")


def plot_realtime_latency(computation_ns: np.ndarray, lateness_ns: np.ndarray,
                          report: RealTimeReport, path: str | Path) -> Path:
    """Write the latency figure of a paced run.

    Parameters
    ----------
    computation_ns, lateness_ns : ndarray
        Per paced step (the first after the set-up first): the computation time and
        the lateness against the deadline (ns), as recorded by
        :class:`~scenarios.cosim.realtime.pacer.RealTimePacer`.
    report : RealTimeReport
        The run's counts (title).
    path : path
        The PNG to write.
    """
    h_us = report.step_s * 1e6
    computation_us = np.asarray(computation_ns, dtype=float) / 1e3
    scale, unit = _time_unit(np.asarray(lateness_ns, dtype=float))
    lateness = np.asarray(lateness_ns, dtype=float) * scale
    fig = new_figure(13.0, 4.2)
    axes = fig.subplots(1, 3)
    ax = axes[0]
    positive = computation_us[computation_us > 0]
    if positive.size:
        low, high = min(positive.min(), h_us), max(positive.max(), h_us)
        ax.hist(positive, bins=np.geomspace(low, high * 1.0001, 80), color="C0", log=True)
    ax.set_xscale("log")
    ax.axvline(h_us, color="C3", linestyle="--", label=f"h = {h_us:g} µs")
    ax.set_xlabel("step computation (µs)")
    ax.set_ylabel("steps")
    ax.legend(loc="upper right")
    ax = axes[1]
    if lateness.size:
        ax.hist(lateness, bins=100, color="C0", log=True)
    ax.axvline(0.0, color="C3", linestyle="--", label="deadline")
    ax.set_xlabel(f"lateness against the deadline ({unit})")
    ax.set_ylabel("steps")
    ax.legend(loc="upper right")
    ax = axes[2]
    t_s = np.arange(1, lateness.size + 1) * report.step_s
    ax.plot(t_s, lateness, color="C0", linewidth=0.6)
    ax.axhline(0.0, color="C3", linestyle="--", label="deadline")
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel(f"lateness ({unit})")
    ax.legend(loc="upper left")
    title = (f"{report.steps} steps of {h_us:g} µs, {report.misses} late "
             f"({report.miss_percent:.2f} %), {report.real_time_factor:.3f} × real time")
    fig.suptitle(title + (" — too slow for real time" if report.too_slow else ""))
    return save_png(fig, path)
