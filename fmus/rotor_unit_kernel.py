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

from fmus.interface_coupling import affine_forces, predicted_currents
from kernels.compiled_kernel import kernel
from rotor_fe.step_kernel import advance_step

__all__ = ["NON_FINITE_SPEED", "OK", "rotor_unit_step"]

OK, NON_FINITE_SPEED = 0, 1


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
    (:mod:`rotor_fe.newmark_lu`); ``held``: the forces held over the last step
    (:func:`rotor_fe.step_kernel.advance_step`); ``load_direction``: (cos, sin).
    """
    wi, wo = values[scalars_vr[0]], values[scalars_vr[1]]
    if not (math.isfinite(wi) and math.isfinite(wo)):
        return NON_FINITE_SPEED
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
