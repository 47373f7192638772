"""Damped modal analysis and Campbell diagram of the dual rotor on linear supports.

The AMBs are replaced by isotropic linear ground springs/dampers (x and y) at the
support nodes. The first-order form ``z' = A z`` with ``z = [q, q']`` and::

    A = [[0, I], [-M^-1 K, -M^-1 D]],   D = C + omega_i G_inner + omega_o G_outer

is solved with ``scipy.linalg.eig``. Modes with positive imaginary part (the
oscillating ones; over-damped real roots are dropped) are sorted by frequency.

Whirl direction: at the FE node of largest translational amplitude the orbit of
``(Re(X e^{jwt}), Re(Y e^{jwt}))`` is split into circular components; the mode is
``"forward"`` if the component turning from +x to +y (the sense of positive
omega_i) dominates, ``"backward"`` otherwise. A mode without translation (pure tilt)
is classified by the orbit of the axis slopes ``(theta_y, -theta_x)``. For a
counter-rotating outer rotor "forward" still refers to the +z sense (that of a positive
omega_i), so a mode dominated by the outer rotor and whirling with it is "backward".

At standstill (and for any isotropic system) every frequency is a double root whose
eigenvectors scipy returns in an arbitrary basis, e.g. planar modes. Such pairs are
rotated into their circular (pure forward / pure backward) combinations before the
whirl is classified, so a standstill pair is reported as one forward and one
backward mode of equal frequency.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from rotor_fe.assembly import RotorSystem, assemble_elements
from rotor_fe.elements import DOFS_PER_NODE, BearingElement

__all__ = [
    "CampbellResult",
    "ModalResult",
    "campbell",
    "modal_analysis",
    "modal_of_matrices",
    "support_matrices",
]


@dataclass(frozen=True)
class ModalResult:
    """Damped modes, sorted by frequency.

    Attributes
    ----------
    eigenvalues : ndarray (n_modes,) complex
        lambda = -zeta w_n + j w_d (1/s).
    frequencies_hz : ndarray (n_modes,)
        Damped natural frequencies Im(lambda) / 2 pi (Hz).
    damping_ratios : ndarray (n_modes,)
        zeta = -Re(lambda) / |lambda| (-).
    whirl : tuple of str
        ``"forward"`` or ``"backward"`` per mode.
    mode_shapes : ndarray (n_dof, n_modes) complex
        Displacement part of the eigenvectors, scaled to unit largest translation
        (largest slope for a mode without translation).
    """

    eigenvalues: NDArray[np.complex128]
    frequencies_hz: NDArray[np.float64]
    damping_ratios: NDArray[np.float64]
    whirl: tuple[str, ...]
    mode_shapes: NDArray[np.complex128]


def _circular_components(shape: NDArray) -> tuple[NDArray, NDArray]:
    """Forward and backward circular amplitudes X + jY, X - jY at every FE node."""
    X = shape[0::DOFS_PER_NODE]
    Y = shape[1::DOFS_PER_NODE]
    return X + 1j * Y, X - 1j * Y


def _circularise_pair(v1: NDArray, v2: NDArray) -> tuple[NDArray, NDArray] | None:
    """Pure forward and pure backward combinations of two degenerate eigenvectors."""
    V = np.column_stack([v1, v2])
    orbit = [_orbit_coordinates(V[:, k]) for k in range(2)]
    fw = np.column_stack([_circular_components(o)[0] for o in orbit])
    bw = np.column_stack([_circular_components(o)[1] for o in orbit])
    out = []
    for kill in (bw, fw):  # forward mode: no backward part, and vice versa
        _, s, vh = np.linalg.svd(kill)
        if s[-1] > 1e-6 * s[0]:
            return None  # not isotropic: no purely circular combination
        out.append(V @ vh[-1].conj())
    return out[0], out[1]


def _orbit_coordinates(shape: NDArray) -> NDArray:
    """Shape whose x, y entries are the translations or, for a pure tilt mode, the slopes.

    The slopes of the axis are ``dx/dz = theta_y`` and ``dy/dz = -theta_x``.
    """
    trans = np.abs(shape[0::DOFS_PER_NODE]) + np.abs(shape[1::DOFS_PER_NODE])
    if trans.max() > 1e-9 * np.abs(shape).max():
        return shape
    slopes = np.zeros_like(shape)
    slopes[0::DOFS_PER_NODE] = shape[3::DOFS_PER_NODE]
    slopes[1::DOFS_PER_NODE] = -shape[2::DOFS_PER_NODE]
    return slopes


def _whirl(shape: NDArray) -> str:
    orbit = _orbit_coordinates(shape)
    fw, bw = _circular_components(orbit)
    amp = np.abs(orbit[0::DOFS_PER_NODE]) ** 2 + np.abs(orbit[1::DOFS_PER_NODE]) ** 2
    k = int(np.argmax(amp))
    return "forward" if abs(fw[k]) >= abs(bw[k]) else "backward"


def modal_of_matrices(
    M: NDArray, D: NDArray, K: NDArray, degenerate_rtol: float = 1e-7
) -> ModalResult:
    """Damped modes of ``M q'' + D q' + K q = 0`` (DOFs 4 per node as in elements)."""
    n = M.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -scipy.linalg.solve(M, K, assume_a="pos")
    A[n:, n:] = -scipy.linalg.solve(M, D, assume_a="pos")
    lam, vec = scipy.linalg.eig(A)
    scale = np.max(np.abs(lam)) if lam.size else 1.0
    keep = lam.imag > 1e-9 * scale
    lam, vec = lam[keep], vec[:n, keep]
    order = np.argsort(lam.imag, kind="stable")
    lam, vec = lam[order], vec[:, order]
    k = 0
    while k < len(lam) - 1:
        if abs(lam[k + 1] - lam[k]) <= degenerate_rtol * abs(lam[k]):
            pair = _circularise_pair(vec[:, k], vec[:, k + 1])
            if pair is not None:
                vec[:, k], vec[:, k + 1] = pair
                lam[k + 1] = lam[k] = 0.5 * (lam[k] + lam[k + 1])
            k += 2
        else:
            k += 1
    whirl = []
    for j in range(vec.shape[1]):
        orbit = _orbit_coordinates(vec[:, j])
        t = np.concatenate([orbit[0::DOFS_PER_NODE], orbit[1::DOFS_PER_NODE]])
        vec[:, j] /= t[np.argmax(np.abs(t))]
        whirl.append(_whirl(vec[:, j]))
    # within a degenerate pair list backward first (it is the lower one once spinning)
    for j in range(len(lam) - 1):
        if lam[j] == lam[j + 1] and whirl[j] == "forward" and whirl[j + 1] == "backward":
            whirl[j], whirl[j + 1] = whirl[j + 1], whirl[j]
            vec[:, [j, j + 1]] = vec[:, [j + 1, j]]
    return ModalResult(
        eigenvalues=lam,
        frequencies_hz=lam.imag / (2.0 * np.pi),
        damping_ratios=-lam.real / np.abs(lam),
        whirl=tuple(whirl),
        mode_shapes=vec,
    )


def support_matrices(
    system: RotorSystem, nodes: Sequence[int], k_n_m: float, c_ns_m: float
) -> tuple[NDArray, NDArray]:
    """Stiffness and damping matrices of isotropic ground supports at model nodes.

    Parameters
    ----------
    system : RotorSystem
        Assembled rotor.
    nodes : sequence of int
        Model nodes supported.
    k_n_m, c_ns_m : float
        Stiffness (N/m) and damping (N s/m) in x and y at each node.
    """
    elements = [BearingElement(system.fe_node(n), None, k_n_m, c_ns_m) for n in nodes]
    g = assemble_elements(elements, system.n_dof)
    return g.K, g.C


def modal_analysis(
    system: RotorSystem,
    omega_inner_rad_s: float,
    speed_ratio: float,
    support_stiffness_n_m: float,
    support_damping_ns_m: float = 0.0,
    support_nodes: Sequence[int] | None = None,
) -> ModalResult:
    """Damped modes of the dual rotor on isotropic linear supports.

    Parameters
    ----------
    system : RotorSystem
        Assembled model.
    omega_inner_rad_s : float
        Inner rotor speed omega_i (rad/s); the outer turns at ``speed_ratio * omega_i``.
    speed_ratio : float
        r_s = omega_o / omega_i (-), negative for counter-rotation.
    support_stiffness_n_m, support_damping_ns_m : float
        Ground spring (N/m) and damper (N s/m) in x and y at each support node.
    support_nodes : sequence of int, optional
        Model nodes of the supports; default the AMB nodes.
    """
    nodes = system.model.amb_nodes if support_nodes is None else tuple(support_nodes)
    Ks, Cs = support_matrices(system, nodes, support_stiffness_n_m, support_damping_ns_m)
    D = system.velocity_matrix(omega_inner_rad_s, speed_ratio * omega_inner_rad_s) + Cs
    return modal_of_matrices(system.M, D, system.K + Ks)


@dataclass(frozen=True)
class CampbellResult:
    """Campbell diagram data: the lowest ``n_modes`` modes at every speed.

    Modes are ordered by frequency at each speed (no mode tracking across speeds).

    Attributes
    ----------
    omega_inner_rad_s : ndarray (n_speeds,)
    frequencies_hz, damping_ratios : ndarray (n_speeds, n_modes)
    whirl : ndarray (n_speeds, n_modes) of str
    speed_ratio : float
    """

    omega_inner_rad_s: NDArray[np.float64]
    frequencies_hz: NDArray[np.float64]
    damping_ratios: NDArray[np.float64]
    whirl: NDArray[np.str_]
    speed_ratio: float


def campbell(
    system: RotorSystem,
    omega_inner_values: Sequence[float] | NDArray,
    speed_ratio: float,
    support_stiffness_n_m: float,
    support_damping_ns_m: float = 0.0,
    support_nodes: Sequence[int] | None = None,
    n_modes: int = 8,
) -> CampbellResult:
    """Modal analysis over a range of inner rotor speeds (rad/s); see :func:`modal_analysis`."""
    speeds = np.asarray(omega_inner_values, float)
    f = np.full((len(speeds), n_modes), np.nan)
    z = np.full((len(speeds), n_modes), np.nan)
    w = np.full((len(speeds), n_modes), "", dtype="<U8")
    for i, omega in enumerate(speeds):
        r = modal_analysis(system, float(omega), speed_ratio, support_stiffness_n_m,
                           support_damping_ns_m, support_nodes)
        m = min(n_modes, len(r.frequencies_hz))
        f[i, :m] = r.frequencies_hz[:m]
        z[i, :m] = r.damping_ratios[:m]
        w[i, :m] = r.whirl[:m]
    return CampbellResult(speeds, f, z, w, float(speed_ratio))
