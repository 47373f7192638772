"""Transient response of the dual rotor: Newmark + unbalance + rotor angles, step by step.

:class:`DualRotorStepper` advances the assembled :class:`RotorSystem` by one fixed
step ``h`` per call of :meth:`DualRotorStepper.advance`, given the AMB forces of the
step and the rotor speeds at the end of the step.

Rotor angles: over a step the speed is taken as linear from omega_n to
omega_{n+1}, so the angle is integrated exactly by the trapezoid
``phi_{n+1} = phi_n + h (omega_n + omega_{n+1}) / 2`` and the angular acceleration is
``(omega_{n+1} - omega_n) / h``. While a speed stays constant the angle is computed
from the step counter, ``phi = phi_k + omega (n - k) h`` from the step k of the last
speed change, so no round-off accumulates at constant speed.

The velocity matrix ``C + omega_i G_inner + omega_o G_outer`` uses the end-of-step
speeds, and the step operator is rebuilt only when a speed differs from the one it
was built with by more than ``speed_tolerance_rad_s`` (default 0: any change). The
compiled path keeps the operator factorised (:mod:`rotor_fe.newmark_lu`): a rebuild
there is one LU of the effective matrix (~10 us at 36 DOFs), against an inverse and two
matrix products (0.2-0.4 ms) for the reference path's explicit operator.

Forces held over the step: the AMB forces and the external force of :meth:`advance`
act unchanged over the step, from its start (a zero-order hold, as a co-simulation
unit's inputs); a change of them makes the acceleration jump at the step's start
(:meth:`rotor_fe.newmark.NewmarkIntegrator.change_held_force`), so that the step
integrates them as the constants they are. The unbalance is the rotor's own, a
continuous function of time.

AMB stiffness coupled implicitly: with ``amb_stiffness_n_m`` (one value per AMB axis,
N/m, > 0 = negative stiffness) the AMB force of a step is
``amb_forces + amb_stiffness * q_amb,n+1``, the second part at the end of the step,
inside the Newmark solve (the effective stiffness is ``K - sum k e e^T`` at the AMB
DOFs). A co-simulation unit uses it to apply the bearings' position dependence at the
rotor's own new position rather than at the one the bearings saw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from rotor_fe.assembly import RotorSystem
from rotor_fe.newmark import DEFAULT_BETA, DEFAULT_GAMMA, NewmarkIntegrator
from rotor_fe.newmark_lu import (
    BUILT_INNER,
    BUILT_OUTER,
    FACTORISATIONS,
    operator_arrays,
    rest_with_force,
)
from rotor_fe.step_kernel import advance_step, angle_state, rotor_angle_advance

__all__ = ["DualRotorStepper", "RotorAngle"]

_TWO_PI = 2.0 * math.pi
#: The rotor-angle rule's Python source (the reference path runs no compiled code).
_angle_advance = rotor_angle_advance.py_func


class RotorAngle:
    """Angle of one rotor (rad) from its signed speed, integrated without drift.

    The rule is :func:`rotor_fe.step_kernel.rotor_angle_advance`, the compiled step's;
    this class runs that function's Python source (``.py_func``: no compiled code, the
    reference path) on its own state :attr:`state`, a list of Python floats laid out as
    :func:`rotor_fe.step_kernel.angle_state`.

    Parameters
    ----------
    step_s : float
        Step h (s).
    angle0_rad, omega0_rad_s : float
        Angle and speed at step 0.
    """

    def __init__(self, step_s: float, angle0_rad: float = 0.0, omega0_rad_s: float = 0.0) -> None:
        self._h = float(step_s)
        anchor = math.fmod(angle0_rad, _TWO_PI)
        #: anchor angle (rad), speed (rad/s), angular acceleration (rad/s^2), angle (rad),
        #: anchor step
        self.state: list[float] = angle_state(anchor, float(omega0_rad_s), 0.0, anchor,
                                              0).tolist()

    @property
    def _anchor_angle(self) -> float:
        return float(self.state[0])

    @property
    def omega_rad_s(self) -> float:
        """Speed at the last step's end (rad/s)."""
        return float(self.state[1])

    @property
    def alpha_rad_s2(self) -> float:
        """Angular acceleration over the last step (rad/s^2)."""
        return float(self.state[2])

    @property
    def angle_rad(self) -> float:
        """Angle at the last step (rad)."""
        return float(self.state[3])

    def advance(self, step: int, omega_rad_s: float) -> float:
        """Angle at step ``step`` (= previous step + 1) for end-of-step speed (rad/s)."""
        return float(_angle_advance(self.state, step, omega_rad_s, self._h))


class DualRotorStepper:
    """One-step-at-a-time transient solver of the dual rotor.

    Parameters
    ----------
    system : RotorSystem
        Assembled model.
    step_s : float
        Fixed step h (s).
    output_nodes : sequence of int
        Model nodes whose (x, y) displacements :meth:`advance` returns, in order
        ``[x_n1, y_n1, x_n2, ...]`` (m). Default: the AMB nodes.
    omega_inner0_rad_s, omega_outer0_rad_s : float
        Signed speeds at t0 (rad/s).
    angle_inner0_rad, angle_outer0_rad : float
        Rotor angles at t0 (rad).
    gamma, beta : float
        Newmark parameters.
    speed_tolerance_rad_s : float
        Rebuild the step operator when a speed moved more than this from the speed it
        was built with (rad/s); 0 = on every change.
    amb_stiffness_n_m : array_like (2 n_amb,), optional
        Displacement stiffness of each AMB axis coupled implicitly (N/m), in the order
        of ``amb_forces``; default none.
    compiled : bool
        Step with the compiled kernel :func:`rotor_fe.step_kernel.advance_step` (one
        call, no allocation, the factorised operator); False: the Python reference
        path (the same numbers to round-off; its ``integrator`` holds the operator,
        which in the compiled path stays the one of the start speeds).

    Notes
    -----
    The initial state is the centred rotor at rest relative to the bearings
    (q = v = 0) with the acceleration consistent with the unbalance force at t0.
    """

    def __init__(
        self,
        system: RotorSystem,
        step_s: float,
        output_nodes: Sequence[int] | None = None,
        omega_inner0_rad_s: float = 0.0,
        omega_outer0_rad_s: float = 0.0,
        angle_inner0_rad: float = 0.0,
        angle_outer0_rad: float = 0.0,
        gamma: float = DEFAULT_GAMMA,
        beta: float = DEFAULT_BETA,
        speed_tolerance_rad_s: float = 0.0,
        amb_stiffness_n_m: Sequence[float] | None = None,
        compiled: bool = True,
    ) -> None:
        if not math.isfinite(speed_tolerance_rad_s) or speed_tolerance_rad_s < 0.0:
            raise ValueError(
                f"speed_tolerance_rad_s must be a finite number >= 0, got {speed_tolerance_rad_s!r}"
            )
        for name, value in (
            ("omega_inner0_rad_s", omega_inner0_rad_s),
            ("omega_outer0_rad_s", omega_outer0_rad_s),
            ("angle_inner0_rad", angle_inner0_rad),
            ("angle_outer0_rad", angle_outer0_rad),
        ):
            if not math.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value!r}")
        self.system = system
        self.step_s = float(step_s)
        self.speed_tolerance_rad_s = float(speed_tolerance_rad_s)
        nodes = tuple(system.model.amb_nodes if output_nodes is None else output_nodes)
        self.output_nodes = nodes
        self._out_dofs = np.array([d for n in nodes for d in system.translation_dofs(n)], np.intp)
        self._amb_dofs = np.array(
            [d for n in system.model.amb_nodes for d in system.translation_dofs(n)], np.intp
        )
        self._amb_slices = [
            (slice(int(d), int(d) + 2), slice(2 * k, 2 * k + 2))
            for k, d in enumerate(self._amb_dofs[::2])
        ]
        self.output = np.zeros(len(self._out_dofs))
        self._amb_q = np.zeros(len(self._amb_dofs))
        self._force = np.zeros(system.n_dof)
        #: the force held over the last step (row 0) and scratch (row 1), N...
        self._held = np.zeros((2, system.n_dof))
        self.inner = RotorAngle(step_s, angle_inner0_rad, omega_inner0_rad_s)
        self.outer = RotorAngle(step_s, angle_outer0_rad, omega_outer0_rad_s)
        self._built_speeds = (float(omega_inner0_rad_s), float(omega_outer0_rad_s))
        K = system.K.copy()
        if amb_stiffness_n_m is not None:
            k_amb = np.asarray(amb_stiffness_n_m, float)
            if k_amb.shape != self._amb_dofs.shape or not np.all(np.isfinite(k_amb)):
                raise ValueError(f"amb_stiffness_n_m must be {self._amb_dofs.size} finite "
                                 f"values (N/m), got {amb_stiffness_n_m!r}")
            K[self._amb_dofs, self._amb_dofs] -= k_amb
        self.integrator = NewmarkIntegrator(
            system.M, K, system.velocity_matrix(*self._built_speeds), step_s, gamma, beta
        )
        f0 = system.unbalance_force(
            self.inner.angle_rad, self.outer.angle_rad, omega_inner0_rad_s, omega_outer0_rad_s
        )
        n = system.n_dof
        self.integrator.initialise(np.zeros(n), np.zeros(n), f0)
        self.compiled = bool(compiled)
        # the compiled path's arrays (the reference path uses the objects above)
        self._angles = (angle_state(self.inner._anchor_angle, self.inner.omega_rad_s, 0.0,
                                    self.inner.angle_rad, 0),
                        angle_state(self.outer._anchor_angle, self.outer.omega_rad_s, 0.0,
                                    self.outer.angle_rad, 0))
        unbalances = system.unbalances
        self._unb = (np.array([u.dof_x for u in unbalances], np.intp),
                     np.array([u.dof_y for u in unbalances], np.intp),
                     np.array([u.mass_eccentricity_kg_m for u in unbalances], float),
                     np.array([u.rotor == "outer" for u in unbalances], np.bool_),
                     np.array([u.phase_rad for u in unbalances], float))
        self._no_load = (np.zeros(0, np.intp), np.zeros(0))
        self._operator = None
        if self.compiled:  # the factorised operator (rotor_fe.newmark_lu)
            self._operator = operator_arrays(
                system.M, system.C, system.G_inner, system.G_outer, K, step_s, gamma, beta,
                *self._built_speeds, self.speed_tolerance_rad_s)
            self._work = np.zeros(3 * n)
            # the compiled start's consistent acceleration (fmus.rotor_unit_kernel)
            rest_with_force(self.integrator._x, np.ascontiguousarray(f0, float),
                            self._operator[0])

    @property
    def angles_rad(self) -> tuple[float, float]:
        """(inner, outer) rotor angle now (rad)."""
        if self.compiled:
            return float(self._angles[0][3]), float(self._angles[1][3])
        return self.inner.angle_rad, self.outer.angle_rad

    @property
    def amb_displacements(self) -> NDArray[np.float64]:
        """x, y at the AMB nodes now (m), in the order of ``amb_forces`` (a buffer,
        overwritten at the next call)."""
        np.take(self.integrator.q, self._amb_dofs, out=self._amb_q)
        return self._amb_q

    @property
    def step_count(self) -> int:
        """Steps taken; the time is ``t0 + step_count * step_s``."""
        return self.integrator.step_count

    @property
    def factorisation_count(self) -> int:
        """Times the Newmark step operator was built (compiled: factorised)."""
        if self._operator is not None:
            return int(self._operator[2][FACTORISATIONS])
        return self.integrator.factorisation_count

    def advance(
        self,
        amb_forces: NDArray[np.float64],
        omega_inner_rad_s: float,
        omega_outer_rad_s: float,
        external_force: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """Advance one step and return the output displacements (m).

        Parameters
        ----------
        amb_forces : ndarray (6,)
            ``[fx_amb1, fy_amb1, fx_amb2, fy_amb2, fx_amb3, fy_amb3]`` (N) on the rotor
            at ``model.amb_nodes``, held over the step (with ``amb_stiffness_n_m``: the
            part of the AMB force that does not act through that stiffness).
        omega_inner_rad_s, omega_outer_rad_s : float
            Signed speeds at the end of the step (rad/s).
        external_force : ndarray (n_dof,) or (dofs, forces), optional
            Further generalised force (N...), e.g. a ramped disk load; or only its
            non-zero entries as a pair of arrays (DOF indices, N).

        Returns
        -------
        ndarray
            :attr:`output` (a preallocated buffer, overwritten by the next call):
            x, y of the output nodes at the end of the step (m).
        """
        k = self.integrator.step_count + 1
        wi, wo = float(omega_inner_rad_s), float(omega_outer_rad_s)
        if not (math.isfinite(wi) and math.isfinite(wo)):
            raise ValueError(f"speeds must be finite, got omega_inner={wi!r}, omega_outer={wo!r}")
        if self.compiled:
            return self._advance_compiled(k, amb_forces, wi, wo, external_force)
        phi_i = self.inner.advance(k, wi)
        phi_o = self.outer.advance(k, wo)
        bi, bo = self._built_speeds
        tol = self.speed_tolerance_rad_s
        if abs(wi - bi) > tol or abs(wo - bo) > tol:
            self.integrator.set_velocity_matrix(self.system.velocity_matrix(wi, wo))
            self._built_speeds = (wi, wo)
        held = self._held[1]
        held[:] = 0.0
        for dofs, forces in self._amb_slices:
            held[dofs] += amb_forces[forces]
        if isinstance(external_force, tuple):
            for dof, value in zip(*external_force, strict=True):
                held[dof] += value
        elif external_force is not None:
            held += external_force
        self.integrator.change_held_force(held - self._held[0])
        self._held[0] = held
        f = self.system.unbalance_force(
            phi_i, phi_o, wi, wo, self.inner.alpha_rad_s2, self.outer.alpha_rad_s2, out=self._force
        )
        f += held  # the unbalance at the step's end and the held forces
        self.integrator.step(f)
        np.take(self.integrator.q, self._out_dofs, out=self.output)
        return self.output

    def kernel_arrays(self) -> dict[str, object]:
        """The arrays (views, updated in place) a compiled step of this stepper uses:
        the Newmark state, the factorised operator (:mod:`rotor_fe.newmark_lu`), the
        angle states, the unbalances, the DOFs."""
        if self._operator is None:
            raise RuntimeError("kernel_arrays: this stepper is not compiled")
        mats, index, op_state = self._operator
        return {"x": self.integrator._x, "mats": mats, "index": index, "op_state": op_state,
                "f": self._force, "work": self._work, "held": self._held,
                "inner": self._angles[0],
                "outer": self._angles[1], "unbalances": self._unb,
                "amb_dofs": self._amb_dofs, "out_dofs": self._out_dofs, "output": self.output}

    @property
    def built_speeds(self) -> tuple[float, float]:
        """The speeds (rad/s) the Newmark operator was built for."""
        if self._operator is not None:
            state = self._operator[2]
            return float(state[BUILT_INNER]), float(state[BUILT_OUTER])
        return self._built_speeds

    def _advance_compiled(self, k: int, amb_forces: NDArray[np.float64], wi: float, wo: float,
                          load_dofs_forces: tuple[NDArray, NDArray] | NDArray | None
                          ) -> NDArray[np.float64]:
        """:meth:`advance` through :func:`rotor_fe.step_kernel.advance_step`."""
        if load_dofs_forces is None:
            load_dofs, load_forces = self._no_load
        elif isinstance(load_dofs_forces, tuple):
            load_dofs, load_forces = load_dofs_forces
        else:  # a full generalised force vector
            load_dofs = np.flatnonzero(load_dofs_forces)
            load_forces = load_dofs_forces[load_dofs]
        integ = self.integrator
        advance_step(integ._x, *self._operator, self._force, self._work, self._held, k,
                     self.step_s,
                     self._angles[0], self._angles[1], wi, wo, *self._unb, self._amb_dofs,
                     amb_forces, load_dofs, load_forces, self._out_dofs, self.output)
        integ.step_count += 1
        return self.output
