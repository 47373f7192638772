r"""The Newmark-beta step in factorised form, compiled: cheap to step and to rebuild.

:class:`~rotor_fe.newmark.NewmarkIntegrator` steps with the explicit operator
``x_{n+1} = Phi x_n + Gamma f`` (fast in numpy at 36 DOFs, but ~12 n^2 flops a step and
an inverse plus two n^3 products, 0.2-0.4 ms, to rebuild). In compiled code the
textbook form is cheaper on both counts:

.. math::

    \tilde q = q_n + h v_n + h^2 (\tfrac12 - \beta) a_n, \qquad
    \tilde v = v_n + h (1 - \gamma) a_n,

    (M + \gamma h D + \beta h^2 K)\, a_{n+1} = f_{n+1} - D \tilde v - K \tilde q,

    q_{n+1} = \tilde q + \beta h^2 a_{n+1}, \qquad v_{n+1} = \tilde v + \gamma h a_{n+1},

with the effective matrix kept as its LU factors (partial pivoting): ~4 n^2 flops a
step, and a rebuild at a new speed, ``D = C + omega_i G_i + omega_o G_o`` and one LU,
~n^3/3 flops (~10 us at 36 DOFs): the rotor's run-up costs no more per step than its
constant speed does. The same scheme as the integrator, so the same numbers to
round-off.

The finite-element matrices are banded (a 36-DOF dual rotor: 15 % of D and K, 34 % of
the LU factors are non-zero), so each factorisation also records, row by row, the
columns where D or K and where the factors are non-zero, and the step visits only those:
a product skipped is an exact zero, so the sums are the dense loops' to the bit, in a
quarter of the flops.

Arrays (prepared by :func:`operator_arrays`): ``mats`` of shape (8, n, n) holds
M, C, G_inner, G_outer, K, D, LU and M^-1 (the acceleration jump of a held force,
:func:`held_force_change`); ``index`` (:func:`index_size` integers) the pivot
rows (the first n) and the sparsity pattern; ``state`` (7,) holds h (s), gamma, beta,
the two speeds D was built for (rad/s), the speed tolerance (rad/s) and the number of
factorisations.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from kernels.compiled_kernel import kernel

__all__ = ["BUILT_INNER", "BUILT_OUTER", "FACTORISATIONS", "TOLERANCE", "factor_operator",
           "held_force_change", "index_size", "newmark_lu_step", "newmark_parameters_valid",
           "operator_arrays", "rest_with_force", "update_operator"]

_M, _C, _GI, _GO, _K, _D, _LU, _MINV = range(8)
_H, _GAMMA, _BETA = 0, 1, 2
#: Indices into the ``state`` array.
BUILT_INNER, BUILT_OUTER, TOLERANCE, FACTORISATIONS = 3, 4, 5, 6


def index_size(n: int) -> int:
    """Length of the ``index`` array for n DOFs: n pivot rows, three row-pointer arrays
    (n + 1 each: the D-or-K pattern, L's and U's) and their columns (at most 2 n^2)."""
    return n + 3 * (n + 1) + 2 * n * n


def operator_arrays(M: NDArray, C: NDArray, G_inner: NDArray, G_outer: NDArray, K: NDArray,
                    step_s: float, gamma: float, beta: float, omega_inner_rad_s: float,
                    omega_outer_rad_s: float, speed_tolerance_rad_s: float
                    ) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64]]:
    """``(mats, index, state)`` factorised at the given speeds (see module doc).

    Parameters
    ----------
    M, C, G_inner, G_outer, K : ndarray (n, n)
        Mass (kg...), damping (N s/m...), the two gyroscopic matrices per rad/s, and the
        stiffness (N/m...; with any implicitly coupled bearing stiffness included).
    step_s : float
        Step h (s).
    gamma, beta : float
        Newmark parameters.
    omega_inner_rad_s, omega_outer_rad_s : float
        Speeds of the first factorisation (rad/s).
    speed_tolerance_rad_s : float
        Refactorise when a speed moves more than this from the built one (rad/s).
    """
    n = M.shape[0]
    mats = np.zeros((8, n, n))
    for k, mat in enumerate((M, C, G_inner, G_outer, K)):
        mats[k] = mat
    mats[_MINV] = np.linalg.inv(M)
    index = np.zeros(index_size(n), np.intp)
    state = np.array([step_s, gamma, beta, 0.0, 0.0, speed_tolerance_rad_s, 0.0])
    factor_operator(mats, index, state, float(omega_inner_rad_s), float(omega_outer_rad_s))
    return mats, index, state


@kernel
def factor_operator(mats: NDArray[np.float64], index: NDArray[np.intp],
                    state: NDArray[np.float64], wi: float, wo: float) -> None:
    """Build D at (wi, wo) (rad/s) and the LU factors of ``M + gamma h D + beta h^2 K``
    in place (Doolittle with partial pivoting, the factors in ``mats[6]``, the pivot
    rows and the sparsity pattern in ``index``)."""
    h, g, b = state[_H], state[_GAMMA], state[_BETA]
    n = mats.shape[1]
    D, A, K = mats[_D], mats[_LU], mats[_K]
    gh, bhh = g * h, b * h * h
    for i in range(n):
        for j in range(n):
            D[i, j] = mats[_C, i, j] + wi * mats[_GI, i, j] + wo * mats[_GO, i, j]
            A[i, j] = mats[_M, i, j] + gh * D[i, j] + bhh * K[i, j]
    for k in range(n):
        p, big = k, abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                p, big = i, abs(A[i, k])
        index[k] = p
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            lik = A[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= lik * A[k, j]
    rhs_ptr, l_ptr, u_ptr = n, 2 * n + 1, 3 * n + 2
    at = 4 * n + 3  # the columns, row after row: D-or-K's, then L's and U's
    for i in range(n):
        index[rhs_ptr + i] = at
        for j in range(n):
            if D[i, j] != 0.0 or K[i, j] != 0.0:
                index[at] = j
                at += 1
    index[rhs_ptr + n] = at
    for i in range(n):
        index[l_ptr + i] = at
        for j in range(i):
            if A[i, j] != 0.0:
                index[at] = j
                at += 1
    index[l_ptr + n] = at
    for i in range(n):
        index[u_ptr + i] = at
        for j in range(i + 1, n):
            if A[i, j] != 0.0:
                index[at] = j
                at += 1
    index[u_ptr + n] = at
    state[BUILT_INNER], state[BUILT_OUTER] = wi, wo
    state[FACTORISATIONS] += 1.0


@kernel
def update_operator(mats: NDArray[np.float64], index: NDArray[np.intp],
                    state: NDArray[np.float64], wi: float, wo: float) -> None:
    """Refactorise if a speed moved more than the tolerance from the built one."""
    tol = state[TOLERANCE]
    if abs(wi - state[BUILT_INNER]) > tol or abs(wo - state[BUILT_OUTER]) > tol:
        factor_operator(mats, index, state, wi, wo)


@kernel
def newmark_parameters_valid(step_s: float, gamma: float, beta: float) -> bool:
    """Whether h > 0 (s), gamma >= 1/2 and beta >= (gamma + 1/2)^2 / 4 (unconditionally
    stable average-acceleration family), all finite: the rule
    :class:`~rotor_fe.newmark.NewmarkIntegrator` checks."""
    return (math.isfinite(step_s) and step_s > 0.0 and math.isfinite(gamma) and gamma >= 0.5
            and math.isfinite(beta) and beta >= (gamma + 0.5) ** 2 / 4.0 - 1e-15)


@kernel
def rest_with_force(x: NDArray[np.float64], f: NDArray[np.float64],
                    mats: NDArray[np.float64]) -> None:
    """The state at rest under the force f (N...), in place: ``x = [0, 0, a0]`` with the
    consistent acceleration ``a0 = M^-1 f`` (m/s^2...; ``mats[7]`` is M^-1)."""
    n = f.size
    minv = mats[_MINV]
    for i in range(n):
        a0 = 0.0
        for j in range(n):
            a0 += minv[i, j] * f[j]
        x[i] = 0.0
        x[n + i] = 0.0
        x[2 * n + i] = a0


@kernel
def held_force_change(x: NDArray[np.float64], held: NDArray[np.float64],
                      mats: NDArray[np.float64]) -> None:
    """The acceleration jump of a held force (:mod:`rotor_fe.newmark`, "Forces held over
    a step"), in place: ``held[1]`` is the force (n,) held over the coming step,
    ``held[0]`` the one of the last step; ``a += M^-1 (held[1] - held[0])`` column by
    column over the changed entries, then ``held[0] = held[1]``."""
    n = held.shape[1]
    minv = mats[_MINV]
    for j in range(n):
        d = held[1, j] - held[0, j]
        if d != 0.0:
            for i in range(n):
                x[2 * n + i] += minv[i, j] * d
            held[0, j] = held[1, j]


@kernel
def newmark_lu_step(x: NDArray[np.float64], f: NDArray[np.float64],
                    work: NDArray[np.float64], mats: NDArray[np.float64],
                    index: NDArray[np.intp], state: NDArray[np.float64]) -> None:
    """One step in place: ``x = [q, v, a]`` (3n,), force f_{n+1} (n,); ``work`` (3n,)."""
    h, g, b = state[_H], state[_GAMMA], state[_BETA]
    n = f.size
    cq, cv = h * h * (0.5 - b), h * (1.0 - g)
    for i in range(n):  # work = [q~, v~, rhs]
        work[i] = x[i] + h * x[n + i] + cq * x[2 * n + i]
        work[n + i] = x[n + i] + cv * x[2 * n + i]
    D, K, A = mats[_D], mats[_K], mats[_LU]
    rhs_ptr, l_ptr, u_ptr = n, 2 * n + 1, 3 * n + 2
    for i in range(n):
        r = f[i]
        for m in range(index[rhs_ptr + i], index[rhs_ptr + i + 1]):
            j = index[m]
            r -= D[i, j] * work[n + j] + K[i, j] * work[j]
        work[2 * n + i] = r
    rhs = work[2 * n:]
    for k in range(n):  # the row swaps, then L y = P r, then U a = y
        p = index[k]
        if p != k:
            rhs[k], rhs[p] = rhs[p], rhs[k]
    for i in range(n):
        s = rhs[i]
        for m in range(index[l_ptr + i], index[l_ptr + i + 1]):
            s -= A[i, index[m]] * rhs[index[m]]
        rhs[i] = s
    for i in range(n - 1, -1, -1):
        s = rhs[i]
        for m in range(index[u_ptr + i], index[u_ptr + i + 1]):
            s -= A[i, index[m]] * rhs[index[m]]
        rhs[i] = s / A[i, i]
    bhh, gh = b * h * h, g * h
    for i in range(n):
        a = rhs[i]
        x[i] = work[i] + bhh * a
        x[n + i] = work[n + i] + gh * a
        x[2 * n + i] = a
