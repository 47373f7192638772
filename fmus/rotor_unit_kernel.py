"""One communication step of the DualRotor unit as one compiled call.

:func:`rotor_unit_step` does what :meth:`fmus.dual_rotor_unit.DualRotorUnit.do_step`
does on the Python objects — the AMB forces from the inputs or from the interface
laws (:mod:`fmus.interface_coupling`), the disk load, ``substeps`` Newmark steps
(:func:`rotor_fe.step_kernel.advance_step`), the outputs — in the same floating-point
operations, reading and writing the unit's value array by index. A speed that left
the tolerance around the one the Newmark operator was built for refactorises it in the
call (:func:`rotor_fe.newmark_lu.update_operator`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from fmus.interface_coupling import (
    LAWS_CONNECTED,
    LAWS_MISSING,
    affine_forces,
    law_inputs_status,
    predicted_currents,
)
from kernels.compiled_kernel import kernel
from rotor_fe.newmark_lu import (
    FACTORISATIONS,
    TOLERANCE,
    factor_operator,
    newmark_parameters_valid,
    rest_with_force,
)
from rotor_fe.step_kernel import advance_step, unbalance_force

__all__ = ["BAD_NEWMARK", "BAD_START", "LAWS_NOT_CONNECTED", "NON_FINITE_SPEED", "OK",
           "STATUS_TEXT", "rotor_unit_start", "rotor_unit_step"]

OK, NON_FINITE_SPEED, BAD_START, BAD_NEWMARK, LAWS_NOT_CONNECTED = 0, 1, 2, 3, 4
#: What a status other than OK means (the unit's error message).
STATUS_TEXT = {NON_FINITE_SPEED: "speeds must be finite",
               BAD_START: "the start speeds and the implicit AMB stiffness must be finite, "
                          "speed_tolerance >= 0",
               BAD_NEWMARK: "parameters newmark_gamma, newmark_beta: gamma must be >= 0.5 and "
                            "beta >= (gamma + 1/2)^2 / 4, h > 0",
               LAWS_NOT_CONNECTED: (
                   "amb_coupling = 'jacobian' applies the AMBs' interface laws, but their "
                   "inputs (fx0_amb1, dfx_dx_amb1, dfx_dix_amb1, ...) are all 0 while the "
                   "force inputs fx_amb*/fy_amb* are not: connect the AMBs' law outputs to "
                   "them (scenarios/systems/conventional_msds.toml) or set amb_coupling = "
                   "'force'")}
_MATS_K = 4


@kernel
def rotor_unit_start(values: NDArray[np.float64], scalars_vr: NDArray[np.intp],
                     jacobian: bool, stiffness_vr: NDArray[np.intp],
                     nominal: NDArray[np.float64], k_structure: NDArray[np.float64],
                     amb_dofs: NDArray[np.intp], x: NDArray[np.float64],
                     mats: NDArray[np.float64], index: NDArray[np.intp],
                     op_state: NDArray[np.float64], held: NDArray[np.float64],
                     f: NDArray[np.float64], work: NDArray[np.float64],
                     inner: NDArray[np.float64], outer: NDArray[np.float64],
                     unb_dx: NDArray[np.intp], unb_dy: NDArray[np.intp],
                     unb_me: NDArray[np.float64], unb_outer: NDArray[np.bool_],
                     unb_phase: NDArray[np.float64], counters: NDArray[np.int64],
                     macro_step_s: float, substeps: int, gamma: float, beta: float,
                     speed_tolerance: float, step_out: NDArray[np.float64]) -> int:
    """The rotor's start at its first communication step, in place: what
    :class:`~rotor_fe.transient.DualRotorStepper` sets up for the compiled path.

    The Newmark step ``h = macro_step_s / substeps`` (s) into ``step_out[0]`` and
    ``op_state``; with the interface-Jacobian coupling (``jacobian``) the AMBs' present
    displacement stiffness ``values[stiffness_vr]`` (N/m) into ``nominal``, subtracted
    from the diagonal of the structure's stiffness ``k_structure`` at ``amb_dofs``;
    the operator factorised at the start speeds ``values[scalars_vr[0:2]]`` (rad/s);
    the rotors at angle 0 with their start speeds; the centred rotor at rest with the
    consistent acceleration ``a0 = M^-1 f0`` of the unbalance force f0 (N); no force
    held. Returns :data:`OK`, :data:`BAD_NEWMARK` or :data:`BAD_START`.
    """
    wi, wo = values[scalars_vr[0]], values[scalars_vr[1]]
    h = macro_step_s / substeps
    if not newmark_parameters_valid(h, gamma, beta):
        return BAD_NEWMARK
    if not (math.isfinite(wi) and math.isfinite(wo) and speed_tolerance >= 0.0):
        return BAD_START
    step_out[0] = h
    n = k_structure.shape[0]
    K = mats[_MATS_K]
    for i in range(n):
        for j in range(n):
            K[i, j] = k_structure[i, j]
    for k in range(amb_dofs.size):
        nominal[k] = values[stiffness_vr[k]] if jacobian else 0.0
        if not math.isfinite(nominal[k]):
            return BAD_START
        if jacobian:
            K[amb_dofs[k], amb_dofs[k]] -= nominal[k]
    op_state[0], op_state[1], op_state[2] = h, gamma, beta
    op_state[TOLERANCE] = speed_tolerance
    op_state[FACTORISATIONS] = 0.0
    factor_operator(mats, index, op_state, wi, wo)
    inner[0], inner[1], inner[2], inner[3], inner[4] = 0.0, wi, 0.0, 0.0, 0.0
    outer[0], outer[1], outer[2], outer[3], outer[4] = 0.0, wo, 0.0, 0.0, 0.0
    unbalance_force(f, 0.0, 0.0, wi, wo, 0.0, 0.0, unb_dx, unb_dy, unb_me, unb_outer,
                    unb_phase)
    rest_with_force(x, f, mats)
    held[:] = 0.0
    work[:] = 0.0
    counters[0] = 0
    counters[1] = 0
    return OK


@kernel
def rotor_unit_step(values: NDArray[np.float64], scalars_vr: NDArray[np.intp],
                    force_vr: NDArray[np.intp], out_vr: NDArray[np.intp], jacobian: bool,
                    current_idx: NDArray[np.intp], force_idx: NDArray[np.intp],
                    limit_vr: int, nominal: NDArray[np.float64], x: NDArray[np.float64],
                    mats: NDArray[np.float64], index: NDArray[np.intp],
                    op_state: NDArray[np.float64], f: NDArray[np.float64],
                    work: NDArray[np.float64], held: NDArray[np.float64],
                    counters: NDArray[np.int64], h: float,
                    substeps: int, inner: NDArray[np.float64], outer: NDArray[np.float64],
                    unb_dx: NDArray[np.intp], unb_dy: NDArray[np.intp],
                    unb_me: NDArray[np.float64], unb_outer: NDArray[np.bool_],
                    unb_phase: NDArray[np.float64], amb_dofs: NDArray[np.intp],
                    load_dofs: NDArray[np.intp], load_direction: NDArray[np.float64],
                    out_dofs: NDArray[np.intp], output: NDArray[np.float64],
                    forces: NDArray[np.float64], currents: NDArray[np.float64],
                    amb_q: NDArray[np.float64], load_values: NDArray[np.float64]) -> int:
    """One communication step in place; returns :data:`OK` or a status (module doc).

    ``scalars_vr``: value references of omega_inner, omega_outer, load_force,
    angle_inner, angle_outer; ``counters[0]``: the Newmark step count (updated);
    ``mats, index, op_state``: the factorised Newmark operator
    (:mod:`rotor_fe.newmark_lu`); ``counters[1]``: 1 once an AMB law input was not 0
    (jacobian coupling; :data:`LAWS_NOT_CONNECTED` while only forces are set);
    ``held``: the forces held over the last step
    (:func:`rotor_fe.step_kernel.advance_step`); ``load_direction``: (cos, sin).
    """
    wi, wo = values[scalars_vr[0]], values[scalars_vr[1]]
    if not (math.isfinite(wi) and math.isfinite(wo)):
        return NON_FINITE_SPEED
    if jacobian and counters[1] == 0:  # until a law input is seen: connected at all?
        laws = law_inputs_status(values, force_idx, force_vr)
        if laws == LAWS_CONNECTED:
            counters[1] = 1
        elif laws == LAWS_MISSING:
            return LAWS_NOT_CONNECTED
    for k in range(force_vr.size):
        forces[k] = values[force_vr[k]]
    load = values[scalars_vr[2]]
    n_load = 0
    if load != 0.0:
        load_values[0] = load * load_direction[0]
        load_values[1] = load * load_direction[1]
        n_load = 2
    if jacobian:
        for k in range(amb_dofs.size):
            amb_q[k] = x[amb_dofs[k]]
        predicted_currents(values, amb_q, current_idx, limit_vr, currents)
    for _ in range(substeps):
        if jacobian:
            for k in range(amb_dofs.size):
                amb_q[k] = x[amb_dofs[k]]
            affine_forces(values, amb_q, force_idx, nominal, currents, forces)
        counters[0] += 1
        advance_step(x, mats, index, op_state, f, work, held, int(counters[0]), h, inner, outer,
                     wi, wo, unb_dx, unb_dy, unb_me, unb_outer, unb_phase, amb_dofs, forces,
                     load_dofs[:n_load], load_values[:n_load], out_dofs, output)
    for k in range(out_vr.size):
        values[out_vr[k]] = output[k]
    values[scalars_vr[3]] = inner[3]
    values[scalars_vr[4]] = outer[3]
    return OK
