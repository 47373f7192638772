"""Campbell diagram figure from :class:`rotor_fe.modal.CampbellResult` (no pyplot state)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from rotor_fe.modal import CampbellResult

__all__ = ["campbell_figure"]


def campbell_figure(result: CampbellResult, title: str = "Campbell diagram") -> Figure:
    """Damped natural frequencies (Hz) over the inner rotor speed (rad/s).

    Forward-whirl points are drawn as upward triangles, backward as downward ones;
    the lines 1x omega_i and 1x |omega_o| (synchronous excitation of each rotor's
    unbalance) are drawn dashed.
    """
    fig = Figure(figsize=(7.0, 4.5))
    ax = fig.add_subplot()
    w = result.omega_inner_rad_s
    for whirl, marker in (("forward", "^"), ("backward", "v")):
        mask = result.whirl == whirl
        speeds = np.broadcast_to(w[:, None], mask.shape)[mask]
        ax.plot(speeds, result.frequencies_hz[mask], marker, ms=4, ls="none", label=whirl)
    hz = np.abs(w) / (2.0 * np.pi)
    ax.plot(w, hz, "k--", lw=0.8, label="1x omega_i")
    ax.plot(w, abs(result.speed_ratio) * hz, "k:", lw=0.8, label="1x |omega_o|")
    ax.set_xlabel("inner rotor speed omega_i (rad/s)")
    ax.set_ylabel("damped natural frequency (Hz)")
    ax.set_title(f"{title} (r_s = {result.speed_ratio:g})")
    ax.legend(loc="upper left", fontsize="small")
    ax.grid(True, lw=0.3)
    return fig
