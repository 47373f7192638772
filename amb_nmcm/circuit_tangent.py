r"""The NMCM's local linearisation, exact: the tangent of the bearing force by
implicit differentiation of the pole-pair circuit, and the unit's compiled hot path.

Pole pair :math:`k` carries the gap flux :math:`\Phi` that solves the MMF balance of
:mod:`amb_nmcm.magnetic_circuit`, :math:`F_{req}(\Phi, R) = N I`, with
:math:`R = 1/P_a + 1/P_b` the two gap reluctances (:math:`P = P_g(g)`,
:math:`g_a = g_0 - x\cos\theta_a - y\sin\theta_a`). Differentiating at the solution,

.. math::

    \frac{\partial\Phi}{\partial (NI)} = \frac{1}{\partial F_{req}/\partial\Phi},
    \qquad
    \frac{\partial\Phi}{\partial R} = -\frac{\partial F_{req}/\partial R}
                                            {\partial F_{req}/\partial\Phi},
    \qquad
    \frac{\partial F_{req}}{\partial R} = \Phi\,(1 + p_k\,S_{Fe}),

where :math:`S_{Fe} = l_y H'(\Phi_s/A_y)/A_y + 2 l_p H'(\Phi_s/A_p)/A_p` is the iron's
incremental reluctance on the coil flux :math:`\Phi_s` and :math:`p_k = 1/R_k` the
leakage permeance. With the pole MMF :math:`F_a = \Phi/P_a` and the pole force
:math:`f_a = -\tfrac12 F_a^2 P'_a` along the pole axis, a displacement :math:`u`
(:math:`x` or :math:`y`, :math:`dg_a/du = -\cos\theta_a` or :math:`-\sin\theta_a`) gives

.. math::

    \frac{dR}{du} = -\frac{P'_a}{P_a^2}\frac{dg_a}{du} - \frac{P'_b}{P_b^2}\frac{dg_b}{du},
    \quad
    \frac{dF_a}{du} = \frac{1}{P_a}\frac{\partial\Phi}{\partial R}\frac{dR}{du}
                      - \frac{\Phi P'_a}{P_a^2}\frac{dg_a}{du},
    \quad
    \frac{df_a}{du} = -F_a P'_a \frac{dF_a}{du} - \tfrac12 F_a^2 P''_a \frac{dg_a}{du},

and a coil current :math:`I = \max(0, I_b \pm i)` gives
:math:`dF_a/di = \pm N (\partial\Phi/\partial (NI))/P_a` while the coil conducts.
Summing the eight poles gives the diagonal of the Jacobian, dfx/dx, dfy/dy, dfx/di_x,
dfy/di_y: the same numbers as central differences of :func:`bearing_state` to their
truncation error (about 1e-9 relative, tested), at the cost of one flux solve per pair
instead of seven.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from amb_nmcm.magnetic_circuit import (
    _AREA,
    _BIAS,
    _EDGE,
    _EXTENT,
    _FRINGE,
    _G0,
    _PK,
    _SAT,
    _TURNS,
    STATE_SIZE,
    bearing_state,
    circuit_residual,
    operating_point_status,
    pair_force,
    pole_pair_gaps,
)
from amb_nmcm.permeances import gap_permeance_curvature, gap_permeance_slope
from kernels.compiled_kernel import kernel

__all__ = ["OUTPUT_SIZE", "TANGENT_CACHE_SIZE", "bearing_outputs", "bearing_tangent",
           "pair_flux_sensitivity"]

#: Length of the output row of :func:`bearing_outputs`: the state and the affine law.
OUTPUT_SIZE = STATE_SIZE + 6
#: Layout of the tangent cache of :func:`bearing_outputs`: the operating point the
#: tangent was taken at, the tangent, and a validity flag.
TANGENT_CACHE_SIZE = 9


@kernel
def pair_flux_sensitivity(phi: float, gap_reluctance: float,
                          c: NDArray[np.float64]) -> tuple[float, float]:
    """dΦ/d(NI) (Wb/A) and dΦ/dR (Wb·H) of a pole pair at its solved flux ``phi``
    (Wb) for the gap reluctance ``gap_reluctance`` = R_g1 + R_g2 (1/H)."""
    if phi <= 0.0:
        return 0.0, 0.0
    if c[_SAT] == 0.0:  # iron of infinite permeability: Φ = NI / R
        return 1.0 / gap_reluctance, -phi / gap_reluctance
    _, d_phi, iron, _ = circuit_residual(phi, gap_reluctance, c)
    return 1.0 / d_phi, -phi * (1.0 + c[_PK] * iron) / d_phi


@kernel
def _pole_slopes(m: float, p: float, dp: float, d2p: float, phi: float, dphi: float,
                 dg: float) -> float:
    """df/du of one pole: MMF ``m`` = Φ/P, permeance ``p`` and its two g-derivatives,
    dΦ/du ``dphi`` and dg/du ``dg``."""
    dm = dphi / p - phi * dp * dg / (p * p)
    return -(m * dp * dm + 0.5 * m * m * d2p * dg)


@kernel
def _pair_tangent(k: int, phi: float, pa: float, pb: float, x: float, y: float,
                  c: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """dfx/dx, dfy/dy (N/m), dfx/dI, dfy/dI (N/A) of pole pair k carrying the solved gap
    flux ``phi`` (Wb) for its coil current I, its gap permeances ``pa``, ``pb`` (H)."""
    if phi <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    area, edge, ext, fringing = c[_AREA], c[_EDGE], c[_EXTENT], c[_FRINGE] != 0.0
    ca, sa, cb, sb, ga, gb = pole_pair_gaps(k, x, y, c)
    dpa = gap_permeance_slope(ga, area, edge, ext, fringing)
    dpb = gap_permeance_slope(gb, area, edge, ext, fringing)
    d2pa = gap_permeance_curvature(ga, area, edge, ext, fringing)
    d2pb = gap_permeance_curvature(gb, area, edge, ext, fringing)
    phi_mmf, phi_r = pair_flux_sensitivity(phi, 1.0 / pa + 1.0 / pb, c)
    ma, mb = phi / pa, phi / pb
    # x: dg/dx = -cos; y: dg/dy = -sin
    dr_dx = dpa / (pa * pa) * ca + dpb / (pb * pb) * cb
    dr_dy = dpa / (pa * pa) * sa + dpb / (pb * pb) * sb
    kxx = (_pole_slopes(ma, pa, dpa, d2pa, phi, phi_r * dr_dx, -ca) * ca
           + _pole_slopes(mb, pb, dpb, d2pb, phi, phi_r * dr_dx, -cb) * cb)
    kyy = (_pole_slopes(ma, pa, dpa, d2pa, phi, phi_r * dr_dy, -sa) * sa
           + _pole_slopes(mb, pb, dpb, d2pb, phi, phi_r * dr_dy, -sb) * sb)
    dphi_di = phi_mmf * c[_TURNS]
    fa_i = -ma * dpa * dphi_di / pa
    fb_i = -mb * dpb * dphi_di / pb
    return kxx, kyy, fa_i * ca + fb_i * cb, fa_i * sa + fb_i * sb


@kernel
def _pair_with_tangent(k: int, current: float, x: float, y: float, c: NDArray[np.float64]
                       ) -> tuple[float, float, float, float, float, float, float]:
    """Pair k's force fx, fy (N) and face B (T), as
    :func:`~amb_nmcm.magnetic_circuit.bearing_state` has them (the same call), and its
    slopes dfx/dx, dfy/dy (N/m), dfx/dI, dfy/dI (N/A), from one flux solve."""
    fx, fy, b, phi, pa, pb = pair_force(k, current, x, y, c)
    if current <= 0.0:  # the coil is off: no force, no slope
        return fx, fy, b, 0.0, 0.0, 0.0, 0.0
    kxx, kyy, dfx_di, dfy_di = _pair_tangent(k, phi, pa, pb, x, y, c)
    return fx, fy, b, kxx, kyy, dfx_di, dfy_di


@kernel
def _state_and_tangent(x: float, y: float, ix: float, iy: float, c: NDArray[np.float64]
                       ) -> tuple[tuple[float, float, float, float, float, float, float,
                                        float, float, float],
                                  tuple[float, float, float, float]]:
    """:func:`~amb_nmcm.magnetic_circuit.bearing_state` (the same numbers) and the
    tangent dfx/dx, dfy/dy, dfx/di_x, dfy/di_y, from the same four flux solves."""
    bias = c[_BIAS]
    i0, i1 = max(bias + ix, 0.0), max(bias - ix, 0.0)
    i2, i3 = max(bias + iy, 0.0), max(bias - iy, 0.0)
    fx0, fy0, b0, kx0, ky0, ix0, _ = _pair_with_tangent(0, i0, x, y, c)
    fx1, fy1, b1, kx1, ky1, ix1, _ = _pair_with_tangent(1, i1, x, y, c)
    fx2, fy2, b2, kx2, ky2, _, iy2 = _pair_with_tangent(2, i2, x, y, c)
    fx3, fy3, b3, kx3, ky3, _, iy3 = _pair_with_tangent(3, i3, x, y, c)
    state = ((fx0 + fx1) + (fx2 + fx3), (fy0 + fy1) + (fy2 + fy3),
             i0, i1, i2, i3, b0, b1, b2, b3)
    return state, (kx0 + kx1 + kx2 + kx3, ky0 + ky1 + ky2 + ky3, ix0 - ix1, iy2 - iy3)


@kernel
def bearing_tangent(x: float, y: float, ix: float, iy: float,
                    c: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """dfx/dx, dfy/dy (N/m) and dfx/di_x, dfy/di_y (N/A) of the bearing at (x, y) m
    for control currents (i_x, i_y) A, exact (module docstring)."""
    return _state_and_tangent(x, y, ix, iy, c)[1]


@kernel
def bearing_outputs(values: NDArray[np.float64], inputs: NDArray[np.intp],
                    outputs: NDArray[np.intp], c: NDArray[np.float64],
                    cache: NDArray[np.float64], tolerance_m: float,
                    tolerance_a: float) -> int:
    """One bearing evaluation in place: the state and the affine law of the NMCM.

    Reads ``x, y, ix, iy = values[inputs]`` and writes ``values[outputs]``:
    :func:`~amb_nmcm.magnetic_circuit.bearing_state` (10 values) then ``fx0, fy0,
    dfx_dx, dfy_dy, dfx_dix, dfy_diy``. The tangent (:func:`bearing_tangent`) is taken
    again only when the operating point moved more than ``tolerance_m`` in x or y or
    ``tolerance_a`` in a current from where ``cache`` (:data:`TANGENT_CACHE_SIZE`
    values, updated in place; flag 0 = empty) last took it (0, 0: at every call); the
    intercepts always make the affine law exact at the present point. Returns
    :func:`~amb_nmcm.magnetic_circuit.operating_point_status` (nothing is written
    unless 0). No allocation.
    """
    x, y, ix, iy = values[inputs[0]], values[inputs[1]], values[inputs[2]], values[inputs[3]]
    status = operating_point_status(x, y, ix, iy, c[_G0])
    if status != 0:
        return status
    due = (cache[8] == 0.0 or abs(x - cache[0]) > tolerance_m
           or abs(y - cache[1]) > tolerance_m or abs(ix - cache[2]) > tolerance_a
           or abs(iy - cache[3]) > tolerance_a)
    if due:  # the state and the tangent from the same flux solves
        s, tangent = _state_and_tangent(x, y, ix, iy, c)
        cache[4], cache[5], cache[6], cache[7] = tangent
        cache[0], cache[1], cache[2], cache[3], cache[8] = x, y, ix, iy, 1.0
    else:
        s = bearing_state(x, y, ix, iy, c)
    for k in range(STATE_SIZE):
        values[outputs[k]] = s[k]
    fx, fy = s[0], s[1]
    kxx, kyy, kix, kiy = cache[4], cache[5], cache[6], cache[7]
    values[outputs[STATE_SIZE]] = fx - kxx * x - kix * ix
    values[outputs[STATE_SIZE + 1]] = fy - kyy * y - kiy * iy
    values[outputs[STATE_SIZE + 2]] = kxx
    values[outputs[STATE_SIZE + 3]] = kyy
    values[outputs[STATE_SIZE + 4]] = kix
    values[outputs[STATE_SIZE + 5]] = kiy
    return 0
