"""One step of :class:`~rotor_fe.transient.DualRotorStepper` as one compiled call.

:func:`advance_step` does what :meth:`DualRotorStepper.advance` does with the Python
objects (the rotor angles of :class:`~rotor_fe.transient.RotorAngle`, the unbalance
force of :meth:`RotorSystem.unbalance_force`, the AMB and load forces, the Newmark
step, the output displacements) with no allocation: the hot path of the rotor unit.
The Newmark step is the factorised form of :mod:`rotor_fe.newmark_lu` (refactorised in
the call when a speed leaves the tolerance), the same scheme as the reference path's
explicit operator, so the same numbers to round-off. Arrays are prepared once by the stepper.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from kernels.compiled_kernel import kernel
from rotor_fe.newmark_lu import held_force_change, newmark_lu_step, update_operator

__all__ = ["ANGLE_STATE_SIZE", "advance_step", "angle_state", "rotor_angle_advance",
           "unbalance_force"]

_TWO_PI = 2.0 * math.pi
#: Per rotor: anchor angle (rad), speed (rad/s), angular acceleration (rad/s^2),
#: angle (rad), anchor step.
ANGLE_STATE_SIZE = 5
_ANCHOR, _OMEGA, _ALPHA, _ANGLE, _STEP = range(5)


def angle_state(anchor_angle_rad: float, omega_rad_s: float, alpha_rad_s2: float,
                angle_rad: float, anchor_step: int) -> NDArray[np.float64]:
    """A rotor angle's state for :func:`rotor_angle_advance`."""
    return np.array([anchor_angle_rad, omega_rad_s, alpha_rad_s2, angle_rad,
                     float(anchor_step)])


@kernel
def rotor_angle_advance(a: NDArray[np.float64], step: int, omega: float, h: float) -> float:
    """:meth:`rotor_fe.transient.RotorAngle.advance` on the state array ``a``."""
    if omega != a[_OMEGA]:
        a[_ANCHOR] = np.fmod(a[_ANGLE] + 0.5 * h * (a[_OMEGA] + omega), _TWO_PI)
        a[_STEP] = float(step)
        a[_ALPHA] = (omega - a[_OMEGA]) / h
        a[_OMEGA] = omega
        a[_ANGLE] = a[_ANCHOR]
    else:
        a[_ALPHA] = 0.0
        n = step - int(a[_STEP])
        if n >= 100_000:
            a[_ANCHOR] = np.fmod(a[_ANCHOR] + omega * n * h, _TWO_PI)
            a[_STEP] = float(step)
            n = 0
        a[_ANGLE] = a[_ANCHOR] + omega * n * h
    return a[_ANGLE]


@kernel
def unbalance_force(f: NDArray[np.float64], phi_i: float, phi_o: float, wi: float, wo: float,
                    alpha_i: float, alpha_o: float, unb_dx: NDArray[np.intp],
                    unb_dy: NDArray[np.intp], unb_me: NDArray[np.float64],
                    unb_outer: NDArray[np.bool_], unb_phase: NDArray[np.float64]) -> None:
    """The unbalance force (N) into ``f`` (zeroed first), as
    :meth:`rotor_fe.assembly.RotorSystem.unbalance_force`: per unbalance of m e (kg m)
    at phase p on a rotor at angle phi (rad), speed w (rad/s) and angular acceleration
    alpha (rad/s^2), ``f_x = m e (w^2 cos(phi + p) + alpha sin(phi + p))`` and
    ``f_y = m e (w^2 sin(phi + p) - alpha cos(phi + p))``."""
    f[:] = 0.0
    for k in range(unb_me.size):
        if unb_outer[k]:
            phi, w, a = phi_o + unb_phase[k], wo, alpha_o
        else:
            phi, w, a = phi_i + unb_phase[k], wi, alpha_i
        c, s = math.cos(phi), math.sin(phi)
        f[unb_dx[k]] += unb_me[k] * (w * w * c + a * s)
        f[unb_dy[k]] += unb_me[k] * (w * w * s - a * c)


@kernel
def advance_step(x: NDArray[np.float64], mats: NDArray[np.float64], index: NDArray[np.intp],
                 op_state: NDArray[np.float64], f: NDArray[np.float64],
                 work: NDArray[np.float64], held: NDArray[np.float64], step: int, h: float,
                 inner: NDArray[np.float64], outer: NDArray[np.float64], wi: float,
                 wo: float, unb_dx: NDArray[np.intp], unb_dy: NDArray[np.intp],
                 unb_me: NDArray[np.float64], unb_outer: NDArray[np.bool_],
                 unb_phase: NDArray[np.float64], amb_dofs: NDArray[np.intp],
                 amb_forces: NDArray[np.float64], load_dofs: NDArray[np.intp],
                 load_forces: NDArray[np.float64], out_dofs: NDArray[np.intp],
                 out: NDArray[np.float64]) -> None:
    """One Newmark step of the dual rotor, in place (``x`` is [q, v, a]).

    ``mats, index, op_state``: the factorised operator of :mod:`rotor_fe.newmark_lu`,
    refactorised here when a speed left its tolerance; ``work`` (3n,) scratch; ``held``
    (2, n): the AMB and load forces held over the last step (row 0, updated) and
    scratch (row 1), for the held force's acceleration jump
    (:func:`rotor_fe.newmark_lu.held_force_change`);
    ``step`` is the step's number (the integrator's count + 1); ``inner``/``outer``
    the angle states; ``unb_*`` the unbalances (DOFs, m e in kg m, on the outer rotor?,
    phase in rad); ``amb_forces`` (N) act at ``amb_dofs``, ``load_forces`` (N) at
    ``load_dofs`` (empty = no load); ``out`` receives ``q[out_dofs]``.
    """
    update_operator(mats, index, op_state, wi, wo)
    g = held[1]
    g[:] = 0.0
    for k in range(amb_dofs.size):
        g[amb_dofs[k]] += amb_forces[k]
    for k in range(load_dofs.size):
        g[load_dofs[k]] += load_forces[k]
    held_force_change(x, held, mats)
    phi_i = rotor_angle_advance(inner, step, wi, h)
    phi_o = rotor_angle_advance(outer, step, wo, h)
    unbalance_force(f, phi_i, phi_o, wi, wo, inner[_ALPHA], outer[_ALPHA], unb_dx, unb_dy,
                    unb_me, unb_outer, unb_phase)
    for i in range(f.size):  # the unbalance at the step's end and the held forces
        f[i] += g[i]
    newmark_lu_step(x, f, work, mats, index, op_state)
    for k in range(out_dofs.size):
        out[k] = x[out_dofs[k]]
