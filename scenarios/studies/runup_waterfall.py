"""Run-up map: short-time spectra of a displacement over the rising speed omega_i.

The run-up counterpart of the waterfalls of :mod:`scenarios.studies.paper_figures` (same map,
same lines f_i, f_o and :math:`|m f_o + n f_i|`, here functions of the speed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.signal import stft

from scenarios.analysis.figure_canvas import new_figure, save_png
from scenarios.studies.paper_figures import (
    _cbar_label,
    _draw_map,
    _f_max,
    _norm,
    combination_lines,
)

__all__ = ["plot_runup_waterfall", "runup_spectra"]


def runup_spectra(t_s: np.ndarray, omega_inner_rad_s: np.ndarray, x_m: np.ndarray,
                  window_s: float = 0.25, overlap: float = 0.75
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Short-time Hann amplitude spectra of a run-up, against omega_i at the window centre.

    Parameters
    ----------
    t_s, omega_inner_rad_s, x_m : ndarray (n,)
        Uniform sample times (s), inner speed (rad/s) and displacement (m).
    window_s : float
        Window length (s); the bins are 1/window_s apart.
    overlap : float
        Fraction of a window shared with the next, in [0, 1).

    Returns
    -------
    freq_hz : ndarray (n_f,)
    omega_centre_rad_s : ndarray (n_win,)
        |omega_i| at each window's centre (rad/s).
    amplitude_m : ndarray (n_win, n_f)
        Sine amplitude (m): a sine of amplitude A on a bin reads A.
    """
    t, x = np.asarray(t_s, dtype=float), np.asarray(x_m, dtype=float)
    dt = float(np.median(np.diff(t)))
    nper = int(round(window_s / dt))
    if nper < 8 or nper > t.size:
        raise ValueError(f"window_s = {window_s} s gives {nper} samples of {t.size}")
    freq, tc, z = stft(x - np.mean(x), fs=1.0 / dt, window="hann", nperseg=nper,
                       noverlap=min(int(round(overlap * nper)), nper - 1), boundary=None,
                       padded=False, detrend="constant")
    amp = 2.0 * np.abs(z).T  # stft divides by sum(window): a sine reads A/2 on its bin
    amp[:, 0] *= 0.5
    omega = np.abs(np.interp(t[0] + tc, t, np.asarray(omega_inner_rad_s, dtype=float)))
    return freq, omega, amp


def plot_runup_waterfall(path: str | Path, t_s: np.ndarray, omega_inner_rad_s: np.ndarray,
                         x_m: np.ndarray, speed_ratio: float, window_s: float = 0.25,
                         max_order: int = 2, title: str | None = None, decades: float = 4.0,
                         overlap: float = 0.75) -> Path:
    """Run-up map: short-time spectra over omega_i with the f_i, f_o and combination lines.

    Parameters
    ----------
    path : str or Path
        PNG to write; returned.
    t_s, omega_inner_rad_s, x_m : ndarray (n,)
        Uniform sample times (s), inner speed (rad/s, e.g. ramped 100 -> 400) and the
        displacement (m).
    speed_ratio : float
        r_s (-): f_o = |r_s| f_i.
    window_s, overlap : float
        Hann window (s) and overlap fraction (see :func:`runup_spectra`).
    max_order : int
        Combination lines up to this order; the map ends at (max_order + 0.2) max f_o.
    title : str, optional
        Figure title.
    decades : float
        Colour range below the largest amplitude (decades).
    """
    freq, omega, amp = runup_spectra(t_s, omega_inner_rad_s, x_m, window_s, overlap)
    fi = omega / (2.0 * np.pi)
    fo = abs(speed_ratio) * fi
    fig = new_figure(9.0, 6.5)
    ax = fig.add_subplot()
    norm = _norm([1e6 * amp], decades)
    mesh = _draw_map(ax, freq, omega, 1e6 * amp, norm, combination_lines(fi, fo, max_order),
                     _f_max(fi, fo, max_order))
    fig.colorbar(mesh, ax=ax, extend="min", label=_cbar_label(decades))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"inner rotor speed $\omega_i$ at the window centre (rad/s)")
    ax.set_title(f"Hann window {window_s:g} s ({1.0 / window_s:.2g} Hz bins), "
                 f"{100 * overlap:.0f} % overlap, $r_s$ = {speed_ratio:g}", fontsize=9, pad=34)
    fig.suptitle(title or "Run-up: short-time spectra of the displacement", fontsize=11)
    return save_png(fig, path)
