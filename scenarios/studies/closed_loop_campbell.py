r"""Campbell diagram of the conventional MSDS in closed loop, with its critical speeds.

The closed loop (FE rotor + linearized AMBs of Eq. 3-4 + PID, see
:func:`controller.closed_loop.closed_loop_state_space`) is solved for its eigenvalues
:math:`\lambda = -\zeta \omega_n + j \omega_d` at every inner speed. A mode is kept when it
oscillates: :math:`\mathrm{Im}\,\lambda > 0`, :math:`\zeta <` ``max_damping_ratio`` (the
integrator and derivative-filter roots are real at standstill and only pick up a
gyroscopic imaginary part of a few Hz at :math:`\zeta \approx 1 - 10^{-6}`; the default
0.99 drops them) and :math:`\mathrm{Im}\,\lambda / 2\pi <` ``max_frequency_hz``.

Modes are tracked from speed to speed: the eigenvalues at the next speed are assigned to
the branches by ``scipy.optimize.linear_sum_assignment`` on :math:`|\lambda_{pred} -
\lambda|`, the prediction extrapolating each branch linearly from its last two points,
so that crossing branches keep their labels. An eigenvalue left unassigned (or farther
than the gate from every prediction) opens a new branch; a branch left unassigned
ends (NaN from there on).

A critical speed is a crossing of a branch with a synchronous excitation line,
:math:`f = f_i(\omega_i) = |\omega_i|/2\pi` (inner unbalance) or :math:`f = f_o =
|r_s| f_i` (outer unbalance), located by linear interpolation between grid speeds.
Only forward-whirling modes respond to the unbalance of an isotropic rotor; the whirl
of each point is classified as in :mod:`rotor_fe.modal` and carried along.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.colors import Normalize
from scipy.optimize import linear_sum_assignment

from controller.closed_loop import ConventionalMSDS, closed_loop_state_space
from rotor_fe.elements import DOFS_PER_NODE
from scenarios.analysis.figure_canvas import new_figure, save_png

__all__ = [
    "ClosedLoopCampbell",
    "CriticalSpeed",
    "closed_loop_campbell",
    "critical_speeds",
    "oscillatory_eigenvalues",
    "plot_closed_loop_campbell",
]

_RPM_PER_RAD_S = 60.0 / (2.0 * np.pi)
_WHIRL_SHORT = {"forward": "fwd", "backward": "bwd"}


@dataclass(frozen=True)
class ClosedLoopCampbell:
    """Tracked closed-loop modes over the inner speed.

    Attributes
    ----------
    omega_inner_rad_s : ndarray (n_speed,)
        Inner rotor speeds (rad/s), increasing.
    frequencies_hz : ndarray (n_speed, n_mode)
        Damped natural frequency Im(lambda)/2 pi of each tracked branch (Hz); NaN where the
        branch is not present (out of range, not oscillatory, not yet born or ended).
    damping_ratios : ndarray (n_speed, n_mode)
        zeta = -Re(lambda)/|lambda| (-), NaN like ``frequencies_hz``.
    eigenvalues : ndarray (n_speed, n_mode) complex, optional
        lambda (1/s), NaN where absent.
    whirl : ndarray (n_speed, n_mode) of str, optional
        ``"forward"``, ``"backward"`` or ``""`` (absent or not classified).
    """

    omega_inner_rad_s: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    eigenvalues: np.ndarray | None = None
    whirl: np.ndarray | None = None

    @property
    def n_modes(self) -> int:
        """Number of tracked branches."""
        return int(self.frequencies_hz.shape[1])

    def branch_whirl(self, mode: int) -> str:
        """Majority whirl of a branch over the speeds where it is classified ("" if none)."""
        if self.whirl is None:
            return ""
        w = [s for s in self.whirl[:, mode] if s]
        if not w:
            return ""
        return max(("forward", "backward"), key=w.count)


@dataclass(frozen=True)
class CriticalSpeed:
    """A crossing of a tracked branch with a 1x excitation line.

    Attributes
    ----------
    omega_inner_rad_s : float
        Inner speed of the crossing (rad/s).
    frequency_hz : float
        Branch frequency there (Hz) = f_i or f_o.
    mode : int
        Branch index (column of :class:`ClosedLoopCampbell` arrays).
    excitation : str
        ``"f_i"`` (inner unbalance, f = f_i) or ``"f_o"`` (outer, f = |r_s| f_i).
    damping_ratio : float
        Branch damping ratio interpolated at the crossing (-), NaN if unknown.
    whirl : str
        Majority whirl of the branch (``""`` if not classified).
    """

    omega_inner_rad_s: float
    frequency_hz: float
    mode: int
    excitation: str
    damping_ratio: float = float("nan")
    whirl: str = ""

    @property
    def rpm(self) -> float:
        """Inner speed in rpm."""
        return self.omega_inner_rad_s * _RPM_PER_RAD_S


def _whirl(shape: np.ndarray) -> str:
    """Forward/backward from the circular components at the node of largest translation."""
    x, y = shape[0::DOFS_PER_NODE], shape[1::DOFS_PER_NODE]
    if np.max(np.abs(x) + np.abs(y)) <= 1e-9 * np.max(np.abs(shape)):  # pure tilt: slopes
        x, y = shape[3::DOFS_PER_NODE], -shape[2::DOFS_PER_NODE]
    k = int(np.argmax(np.abs(x) ** 2 + np.abs(y) ** 2))
    return "forward" if abs(x[k] + 1j * y[k]) >= abs(x[k] - 1j * y[k]) else "backward"


def oscillatory_eigenvalues(
    a: np.ndarray, max_frequency_hz: float, max_damping_ratio: float = 0.99,
    n_dof: int | None = None,
) -> tuple[np.ndarray, list[str]]:
    """Oscillatory eigenvalues of a state matrix below a frequency, sorted by frequency.

    Parameters
    ----------
    a : ndarray (n, n)
        State matrix (1/s).
    max_frequency_hz : float
        Keep Im(lambda)/2 pi < this (Hz).
    max_damping_ratio : float
        Keep zeta < this (-).
    n_dof : int, optional
        The first ``n_dof`` states are the rotor DOFs (4 per node): the whirl of each
        mode is classified from them; otherwise the whirl is ``""``.

    Returns
    -------
    eigenvalues : ndarray of complex
        lambda (1/s) with Im(lambda) > 0.
    whirl : list of str
    """
    if n_dof is None:
        lam, vec = np.linalg.eigvals(a), None
    else:
        lam, vec = np.linalg.eig(a)
    mag = np.abs(lam)
    with np.errstate(invalid="ignore", divide="ignore"):
        zeta = np.where(mag > 0.0, -lam.real / np.where(mag > 0.0, mag, 1.0), 1.0)
    keep = ((lam.imag > 1e-9 * max(float(mag.max(initial=0.0)), 1.0))
            & (zeta < max_damping_ratio) & (lam.imag < 2.0 * np.pi * max_frequency_hz))
    idx = np.flatnonzero(keep)
    idx = idx[np.argsort(lam[idx].imag, kind="stable")]
    whirl = [""] * idx.size if vec is None else [_whirl(vec[:n_dof, k]) for k in idx]
    return lam[idx], whirl


def _track(speeds: np.ndarray, sets: list[np.ndarray], gate_1_s: float) -> np.ndarray:
    """Indices (n_speed, n_branch) into each speed's set (-1 = absent)."""
    branches: list[list[int]] = []  # per branch: index at every speed so far
    for k, lam in enumerate(sets):
        active = [b for b in range(len(branches)) if k > 0 and branches[b][k - 1] >= 0]
        for b in branches:
            b.append(-1)
        taken = np.zeros(lam.size, dtype=bool)
        if active and lam.size:
            pred = np.empty(len(active), dtype=complex)
            for j, b in enumerate(active):
                last = sets[k - 1][branches[b][k - 1]]
                pred[j] = last
                if k > 1 and branches[b][k - 2] >= 0:
                    prev = sets[k - 2][branches[b][k - 2]]
                    step = (speeds[k] - speeds[k - 1]) / (speeds[k - 1] - speeds[k - 2])
                    pred[j] = last + step * (last - prev)
            cost = np.abs(pred[:, None] - lam[None, :])
            rows, cols = linear_sum_assignment(cost)
            for r, c in zip(rows, cols, strict=True):
                if cost[r, c] <= gate_1_s:
                    branches[active[r]][k] = int(c)
                    taken[c] = True
        for c in np.flatnonzero(~taken):
            branches.append([-1] * k + [int(c)])
    if not branches:
        return np.full((len(sets), 0), -1, dtype=int)
    return np.array(branches, dtype=int).T


def closed_loop_campbell(
    loop: ConventionalMSDS,
    omegas_rad_s: np.ndarray,
    max_frequency_hz: float = 200.0,
    max_damping_ratio: float = 0.99,
    gate_hz: float | None = None,
) -> ClosedLoopCampbell:
    """Closed-loop damped natural frequencies over the inner speed, tracked.

    Parameters
    ----------
    loop : ConventionalMSDS
        The linear loop (its ``speed_ratio`` sets omega_o).
    omegas_rad_s : ndarray
        Inner speeds (rad/s), strictly increasing.
    max_frequency_hz : float
        Modes with a damped frequency at or above this are left out (Hz).
    max_damping_ratio : float
        Modes with zeta at or above this are left out (-).
    gate_hz : float, optional
        Largest |lambda_pred - lambda| / 2 pi for a match (Hz); default 10 % of
        ``max_frequency_hz``.

    Returns
    -------
    ClosedLoopCampbell
    """
    speeds = np.asarray(omegas_rad_s, dtype=float)
    if speeds.ndim != 1 or speeds.size == 0 or np.any(np.diff(speeds) <= 0.0):
        raise ValueError("omegas_rad_s must be a non-empty, strictly increasing 1-D array")
    n_dof = loop.system.n_dof
    sets, whirls = [], []
    for w in speeds:
        lam, wh = oscillatory_eigenvalues(closed_loop_state_space(loop, float(w)).A,
                                          max_frequency_hz, max_damping_ratio, n_dof)
        sets.append(lam)
        whirls.append(wh)
    gate = 2.0 * np.pi * (0.1 * max_frequency_hz if gate_hz is None else gate_hz)
    index = _track(speeds, sets, gate)
    lam = np.full(index.shape, complex(np.nan, np.nan), dtype=complex)
    whirl = np.full(index.shape, "", dtype="<U8")
    for k, (row, s) in enumerate(zip(index, sets, strict=True)):
        ok = row >= 0
        lam[k, ok] = s[row[ok]]
        whirl[k, ok] = [whirls[k][j] for j in row[ok]]
    order = np.argsort(np.nanmin(np.where(np.isnan(lam), np.inf, lam.imag), axis=0),
                       kind="stable") if index.shape[1] else np.arange(0)
    lam, whirl = lam[:, order], whirl[:, order]
    return ClosedLoopCampbell(speeds, lam.imag / (2.0 * np.pi), -lam.real / np.abs(lam),
                              lam, whirl)


def critical_speeds(campbell: ClosedLoopCampbell, speed_ratio: float) -> list[CriticalSpeed]:
    """Crossings of every tracked branch with f = f_i and f = |r_s| f_i, sorted by speed.

    Parameters
    ----------
    campbell : ClosedLoopCampbell
        Tracked branches.
    speed_ratio : float
        r_s = omega_o / omega_i (-).

    Returns
    -------
    list of CriticalSpeed
        Linear interpolation of (branch - line) between neighbouring grid speeds where it
        changes sign, plus grid speeds where it is exactly zero at a non-zero frequency
        (the trivial f = 0 at standstill is not a crossing).
    """
    w = campbell.omega_inner_rad_s
    f_i = np.abs(w) / (2.0 * np.pi)
    found: list[CriticalSpeed] = []
    for name, line in (("f_i", f_i), ("f_o", abs(speed_ratio) * f_i)):
        for mode in range(campbell.n_modes):
            f = campbell.frequencies_hz[:, mode]
            z = campbell.damping_ratios[:, mode]
            d = f - line
            whirl = campbell.branch_whirl(mode)
            for k in np.flatnonzero((d == 0.0) & (f > 0.0)):  # on the line at a grid speed
                found.append(CriticalSpeed(float(w[k]), float(f[k]), mode, name, float(z[k]),
                                           whirl))
            for k in np.flatnonzero(d[:-1] * d[1:] < 0.0):  # NaN compares False
                s = d[k] / (d[k] - d[k + 1])
                found.append(CriticalSpeed(
                    float(w[k] + s * (w[k + 1] - w[k])), float(f[k] + s * (f[k + 1] - f[k])),
                    mode, name, float(z[k] + s * (z[k + 1] - z[k])), whirl))
    return sorted(found, key=lambda c: (c.omega_inner_rad_s, c.excitation))


def plot_closed_loop_campbell(
    path: str | Path, campbell: ClosedLoopCampbell, speed_ratio: float,
    critical: list[CriticalSpeed] | None = None,
    speed_range_rad_s: tuple[float, float] = (0.0, 400.0),
    title: str = "Closed-loop Campbell diagram of the conventional MSDS (linearized AMBs + PID)",
) -> Path:
    """Tracked branches coloured by damping ratio, the 1x lines and the critical speeds.

    Parameters
    ----------
    path : str or Path
        PNG to write.
    campbell : ClosedLoopCampbell
        Branches (Hz) over omega_i (rad/s).
    speed_ratio : float
        r_s (-): the f_o line is f = |r_s| omega_i / 2 pi.
    critical : list of CriticalSpeed, optional
        Marked and annotated (rpm and rad/s); computed with :func:`critical_speeds` if None.
        Forward-whirl crossings are filled markers, backward ones open.
    speed_range_rad_s : (float, float)
        x range (rad/s).
    title : str
        Figure title.

    Returns
    -------
    Path
    """
    if critical is None:
        critical = critical_speeds(campbell, speed_ratio)
    w = campbell.omega_inner_rad_s
    fig = new_figure(13.0, 7.0)
    ax, side = fig.subplots(1, 2, width_ratios=(1.0, 0.3))
    zeta = campbell.damping_ratios
    finite = zeta[np.isfinite(zeta)]
    norm = Normalize(0.0, float(finite.max()) if finite.size else 1.0)
    cmap = "viridis_r"
    f_top = float(np.nanmax(campbell.frequencies_hz)) if np.isfinite(
        campbell.frequencies_hz).any() else 100.0
    for mode in range(campbell.n_modes):
        f = campbell.frequencies_hz[:, mode]
        ok = np.isfinite(f)
        if not ok.any():
            continue
        ls = "--" if campbell.branch_whirl(mode) == "backward" else "-"
        ax.plot(w, f, ls, color="0.75", lw=0.8, zorder=1)
        ax.scatter(w[ok], f[ok], c=zeta[ok, mode], cmap=cmap, norm=norm, s=12, zorder=2)
    sm = ax.scatter([], [], c=[], cmap=cmap, norm=norm)
    fig.colorbar(sm, ax=ax, label="damping ratio ζ (-)", shrink=0.9)
    line_w = np.linspace(*speed_range_rad_s, 2)
    f_i = np.abs(line_w) / (2.0 * np.pi)
    ax.plot(line_w, f_i, "k-", lw=1.4, label="$f = f_i$ (1× inner)")
    ax.plot(line_w, abs(speed_ratio) * f_i, "k:", lw=1.4,
            label=f"$f = f_o = {abs(speed_ratio):g} f_i$ (1× outer)")
    for c in critical:
        forward = c.whirl != "backward"
        colour = "C3" if c.excitation == "f_i" else "C1"
        ax.plot(c.omega_inner_rad_s, c.frequency_hz, "o", ms=8, mec=colour,
                mfc=colour if forward else "none", mew=1.6, zorder=3)
        if forward:  # f_o crossings lie left of/above the f_i ones: label them apart
            left = c.excitation == "f_o"
            ax.annotate(f"{c.omega_inner_rad_s:.0f} rad/s\n{c.rpm:.0f} rpm",
                        (c.omega_inner_rad_s, c.frequency_hz),
                        xytext=(-8, 10) if left else (8, -8), textcoords="offset points",
                        ha="right" if left else "left", va="bottom" if left else "top",
                        fontsize=8, color=colour, fontweight="bold",
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                              "alpha": 0.8})
    rows = [f"{c.omega_inner_rad_s:5.0f} {c.rpm:6.0f} {c.frequency_hz:6.1f}  {c.excitation}  "
            f"{_WHIRL_SHORT.get(c.whirl, '?'):3s}  {c.damping_ratio:5.3f}" for c in critical]
    table = "\n".join([" ω_i    rpm      f  line whirl  ζ",
                        "rad/s          Hz", *rows]) if rows else "no crossing"
    side.text(0.0, 1.0, "critical speeds (crossings)\n\n" + table, va="top", ha="left",
              family="monospace", fontsize=7.5, transform=side.transAxes)
    side.set_axis_off()
    ax.plot([], [], "o", ms=8, color="C3", label="critical speed, $f_i$ (forward whirl)")
    ax.plot([], [], "o", ms=8, color="C1", label="critical speed, $f_o$ (forward whirl)")
    ax.plot([], [], "o", ms=8, mec="0.3", mfc="none", label="crossing of a backward mode")
    ax.plot([], [], "-", color="0.6", label="forward-whirl branch")
    ax.plot([], [], "--", color="0.6", label="backward-whirl branch")
    ax.set_xlim(*speed_range_rad_s)
    ax.set_ylim(0.0, 1.05 * f_top)
    ax.set_xlabel("inner rotor speed $\\omega_i$ (rad/s)")
    ax.set_ylabel("damped natural frequency (Hz)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    top = ax.secondary_xaxis("top", functions=(lambda x: x * _RPM_PER_RAD_S,
                                               lambda x: x / _RPM_PER_RAD_S))
    top.set_xlabel("inner rotor speed (rpm)")
    fig.suptitle(f"{title}, $r_s$ = {speed_ratio:g}", fontsize=11)
    return save_png(fig, path)
