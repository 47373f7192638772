r"""Newmark-beta time integration of ``M q'' + D q' + K q = f``, one step at a time.

Scheme (fixed step h, force held constant over the step and used as f_{n+1})::

    q~ = q_n + h v_n + h^2 (1/2 - beta) a_n
    v~ = v_n + h (1 - gamma) a_n
    (M + gamma h D + beta h^2 K) a_{n+1} = f_{n+1} - D v~ - K q~
    q_{n+1} = q~ + beta h^2 a_{n+1}
    v_{n+1} = v~ + gamma h a_{n+1}

Defaults gamma = 1/2, beta = 1/4: the average-acceleration (trapezoidal) rule,
unconditionally stable for linear systems, second-order accurate and free of numerical
dissipation (the amplification of every undamped mode has modulus 1). Its only error
is a period elongation of about (omega h)^2 / 12: 4e-6 at 38 Hz and 1 % at 2 kHz for
h = 2.5e-5 s. The damping of the model is the rotor's own (Rayleigh damping in the
model file), not the integrator's. ``gamma > 1/2`` with ``beta = (gamma + 1/2)^2 / 4``
adds algorithmic damping, ratio ~ (gamma - 1/2) omega h / 2 for small omega h, at the
price of first-order accuracy; the paper's variant of the model
(``scenarios/fig10_paper_controller.toml``) needs gamma = 0.6 to stay bounded, which is
why it is not the default (docs/guide/numerical-choices.md).

Implementation
--------------
The step is linear in the state ``x = [q, v, a]`` and the force, so it is evaluated as
``x_{n+1} = Phi x_n + Gamma f_{n+1}`` with ``Phi`` (3n x 3n) and ``Gamma`` (3n x n)
built once from the inverse (``numpy.linalg.inv``: LAPACK's LU) of the effective
matrix ``M + gamma h D + beta h^2 K``, and rebuilt only when the velocity matrix D
changes (:meth:`NewmarkIntegrator.set_velocity_matrix`, e.g. during a run-up).
For the reference mesh (36 DOFs) a step costs ~3 us, against ~15 us for the textbook
step with ``lu_solve`` on the reused factorisation plus two matrix-vector products,
whose Python call overhead dominates at this size; the two break even near 120 DOFs
(4 elements per span), beyond which the operator's 12 n^2 flops lose to the ~4 n^2 of
the LU step (see ``benchmarks/bench_newmark.py``). Rebuilding the operator costs
~0.1 ms at 36 DOFs. The products act on the last axis of the state, so a batch of
states of shape ``(n_batch, 3 n)`` needs no change of the step formula.

Forces held over a step
-----------------------
A co-simulation unit's inputs are held over the communication step (FMI's zero-order
hold): the AMB force computed at t_n acts unchanged on [t_n, t_{n+1}), and jumps at t_n.
The acceleration a_n of the state is the one of the end of the last step, with the
force held over it; with the new held force it jumps too (the equilibrium at t_n^+).
:meth:`NewmarkIntegrator.change_held_force` applies that jump, a_n += M^-1 (g_n -
g_{n-1}), before the step; the step then integrates the held force over the step as
the constant it is, and the scheme is second order for a zero-order-hold input. Without
the jump the end-point scheme would spread the new force over the step from the old
one, a lag of half a step: at h = 2.5e-5 s it put the steady unbalance response of the
default scenario 0.45 % above the exact sampled loop's (with the jump: 0.001 %).
:attr:`NewmarkIntegrator.held_step_operator` is the one-step map of the same scheme
for loop analyses.

Time is not stored as a float: the integrator counts steps (:attr:`step_count`);
callers form ``t = t0 + k h``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rotor_fe.newmark_lu import newmark_parameters_valid

__all__ = ["DEFAULT_BETA", "DEFAULT_GAMMA", "NewmarkIntegrator", "initial_acceleration"]

#: Average acceleration: no numerical damping (module docstring).
DEFAULT_GAMMA = 0.5
DEFAULT_BETA = 0.25


def initial_acceleration(
    M: ArrayLike, D: ArrayLike, K: ArrayLike, q0: ArrayLike, v0: ArrayLike, f0: ArrayLike
) -> NDArray[np.float64]:
    """Acceleration ``a0 = M^-1 (f0 - D v0 - K q0)`` (m/s^2...) consistent with the ODE."""
    M, D, K = (np.asarray(x, float) for x in (M, D, K))
    rhs = np.asarray(f0, float) - np.asarray(v0, float) @ D.T - np.asarray(q0, float) @ K.T
    return np.linalg.solve(M, rhs.T).T


class NewmarkIntegrator:
    """Fixed-step Newmark-beta integrator with explicit, settable state.

    Parameters
    ----------
    M, K : array_like (n, n)
        Mass and stiffness matrices.
    velocity_matrix : array_like (n, n)
        D = C + omega_i G_inner + omega_o G_outer (N s/m...).
    step_s : float
        Time step h (s), > 0.
    gamma, beta : float
        Newmark parameters; need gamma >= 1/2 and beta >= (gamma + 1/2)^2 / 4 for
        unconditional stability (checked).
    batch_shape : tuple of int
        Leading shape of the state arrays, ``()`` for one system.

    Attributes
    ----------
    q, v, a : ndarray (*batch_shape, n)
        Views of the current displacement, velocity and acceleration; write into
        them (``q[...] = ...``) or use :meth:`set_state`.
    step_count : int
        Steps taken since construction or the last :meth:`set_state`.
    factorisation_count : int
        Number of times the step operator was built (effective matrix factorised).
    """

    def __init__(
        self,
        M: ArrayLike,
        K: ArrayLike,
        velocity_matrix: ArrayLike,
        step_s: float,
        gamma: float = DEFAULT_GAMMA,
        beta: float = DEFAULT_BETA,
        batch_shape: tuple[int, ...] = (),
    ) -> None:
        if not math.isfinite(step_s) or step_s <= 0.0:
            raise ValueError(f"step_s must be a finite number > 0, got {step_s!r}")
        if not math.isfinite(gamma) or gamma < 0.5:
            raise ValueError(f"gamma must be >= 0.5, got {gamma!r}")
        if not newmark_parameters_valid.py_func(step_s, gamma, beta):  # the compiled rule
            raise ValueError(
                f"beta must be >= (gamma + 1/2)^2 / 4 = {(gamma + 0.5) ** 2 / 4.0!r}, got {beta!r}"
            )
        self._M = np.array(M, float)
        self._K = np.array(K, float)
        n = self._M.shape[0]
        for name, mat in (("M", self._M), ("K", self._K)):
            if mat.shape != (n, n) or not np.all(np.isfinite(mat)):
                raise ValueError(f"{name} must be a finite ({n}, {n}) matrix, got {mat.shape}")
        self.n_dof = n
        self.step_s = float(step_s)
        self.gamma = float(gamma)
        self.beta = float(beta)
        self.factorisation_count = 0
        self.step_count = 0
        self._x = np.zeros((*batch_shape, 3 * n))
        self._tmp = np.zeros_like(self._x)
        self._tmp_f = np.zeros_like(self._x)
        self.q = self._x[..., :n]
        self.v = self._x[..., n : 2 * n]
        self.a = self._x[..., 2 * n :]
        self._D = np.zeros((n, n))
        self._eye = np.eye(n)
        self._Minv = np.linalg.inv(self._M)
        self._PhiT = np.zeros((3 * n, 3 * n))
        self._GammaT = np.zeros((n, 3 * n))
        self.set_velocity_matrix(velocity_matrix)

    @property
    def velocity_matrix(self) -> NDArray[np.float64]:
        """The current D (read-only copy)."""
        return self._D.copy()

    def set_velocity_matrix(self, velocity_matrix: ArrayLike) -> None:
        """Set D and rebuild the step operator (one LU factorisation)."""
        D = np.asarray(velocity_matrix, float)
        n, h, g, b = self.n_dof, self.step_s, self.gamma, self.beta
        if D.shape != (n, n) or not np.all(np.isfinite(D)):
            raise ValueError(f"velocity_matrix must be a finite ({n}, {n}) matrix")
        self._D[...] = D
        c_q, c_v = h * h * (0.5 - b), h * (1.0 - g)       # predictor coefficients of a_n
        A_inv = np.linalg.inv(self._M + g * h * D + b * h * h * self._K)
        AK, AD = A_inv @ self._K, A_inv @ D
        # a_{n+1} = A^-1 f + Pq q_n + Pv v_n + Pa a_n
        P = (-AK, -(h * AK + AD), -(c_q * AK + c_v * AD))
        eye = self._eye
        pred_q = (eye, h * eye, c_q * eye)                  # q~ = sum pred_q[j] x_j
        pred_v = (0.0 * eye, eye, c_v * eye)                # v~ = sum pred_v[j] x_j
        PhiT = self._PhiT                                   # PhiT[col block, row block]
        for j in range(3):
            cols = slice(j * n, (j + 1) * n)
            PhiT[cols, :n] = (pred_q[j] + b * h * h * P[j]).T
            PhiT[cols, n : 2 * n] = (pred_v[j] + g * h * P[j]).T
            PhiT[cols, 2 * n :] = P[j].T
        self._GammaT[:, :n] = (b * h * h * A_inv).T
        self._GammaT[:, n : 2 * n] = (g * h * A_inv).T
        self._GammaT[:, 2 * n :] = A_inv.T
        self.factorisation_count += 1

    @property
    def step_operator(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Copies of ``(Phi, Gamma)``: ``[q, v, a]_{n+1} = Phi [q, v, a]_n + Gamma f_{n+1}``.

        For stability analysis of loops closed around the integrator (the eigenvalues
        of a one-step map).
        """
        return self._PhiT.T.copy(), self._GammaT.T.copy()

    @property
    def held_step_operator(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        r"""``(Phi, Gamma_h)`` of the scheme with a force g held over each step.

        With the held force's acceleration jump (:meth:`change_held_force`) at each
        step's start, the state :math:`\tilde x = (q, v, a - M^{-1} g_{n-1})` (the
        acceleration less the part of the last held force) obeys

        .. math::

            \tilde x_{n+1} = \Phi \tilde x_n + \Gamma_h g_n, \qquad
            \Gamma_h = \Phi S + \Gamma - S, \quad S = (0, 0, M^{-1})^T,

        (plus :math:`\Gamma u_{n+1}` for a force u taken at the step's end): the
        one-step map of a loop whose inputs reach the rotor through a zero-order hold.
        q and v are the scheme's own.
        """
        Phi, Gamma = self.step_operator
        n = self.n_dof
        S = np.zeros((3 * n, n))
        S[2 * n:] = self._Minv
        return Phi, Phi @ S + Gamma - S

    def change_held_force(self, delta_f: NDArray[np.float64]) -> None:
        """The force held over the coming steps changed by ``delta_f`` (N...) at the
        present time: the acceleration jumps by M^-1 delta_f (module docstring, "Forces
        held over a step"). Column by column over the non-zero entries, as the compiled
        path does (the same numbers)."""
        a = self.a
        for j in np.flatnonzero(delta_f):
            a += self._Minv[:, j] * delta_f[j]

    def initialise(self, q0: ArrayLike, v0: ArrayLike, f0: ArrayLike) -> None:
        """Set q, v and the consistent acceleration from the force f0; reset the counter."""
        a0 = initial_acceleration(self._M, self._D, self._K, q0, v0, f0)
        self.set_state(q0, v0, a0)

    def set_state(
        self, q: ArrayLike, v: ArrayLike, a: ArrayLike, step_count: int = 0
    ) -> None:
        """Overwrite the state (m, m/s, m/s^2...) and the step counter."""
        for name, value, view in (("q", q, self.q), ("v", v, self.v), ("a", a, self.a)):
            arr = np.asarray(value, float)
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"state {name} must be finite, got a non-finite value")
            view[...] = arr
        self.step_count = int(step_count)

    def get_state(self) -> tuple[NDArray, NDArray, NDArray, int]:
        """Copies of ``(q, v, a, step_count)``."""
        return self.q.copy(), self.v.copy(), self.a.copy(), self.step_count

    def step(self, force: NDArray[np.float64]) -> None:
        """Advance one step with the force f_{n+1} (N...), held over the step.

        ``force`` has shape ``(n,)`` or the state's shape. No allocation.
        """
        np.matmul(self._x, self._PhiT, out=self._tmp)
        np.matmul(force, self._GammaT, out=self._tmp_f)
        np.add(self._tmp, self._tmp_f, out=self._x)
        self.step_count += 1
