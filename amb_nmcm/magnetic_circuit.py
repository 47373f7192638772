r"""Equivalent magnetic circuit of a pole pair (paper Fig. 3b, Eq. 2) and the
bearing force kernel, compiled with numba.

Circuit of one pole pair
------------------------
The MMF :math:`N I` (both coils of the pair in series) drives, in series, the
yoke :math:`R_y` and the two pole bodies :math:`2R_p`, which carry the coil flux
:math:`\Phi_s`, then the leakage :math:`R_k` in parallel with the gap branch
:math:`R_{g1} + R_{g2} + R_r` (both air gaps and the rotor carry the gap flux
:math:`\Phi`). With the iron reluctances written through the B–H curve,

.. math::

    N I = H\!\left(\frac{\Phi_s}{A_y}\right) l_y
        + 2 H\!\left(\frac{\Phi_s}{A_{p,Fe}}\right) l_p + F_{gb}(\Phi),
    \qquad
    F_{gb} = \Phi (R_{g1} + R_{g2}) + H\!\left(\frac{\Phi}{A_r}\right) l_r,
    \qquad
    \Phi_s = \Phi + F_{gb}/R_k ,

the leakage flux being driven by the MMF :math:`F_{gb}` across the gap branch.
For linear iron this is exactly Eq. 2. The residual is strictly increasing and
convex in :math:`\Phi`. It is solved by Newton's method on
:math:`G(u) = \ln(F_{req}(\Phi)/N I)`, :math:`u = \ln\Phi`, where
:math:`F_{req}` is the MMF the circuit needs to carry :math:`\Phi`: in these
log–log coordinates both the linear range (slope 1) and the power-law
saturated range (slope n) are nearly straight, so a handful of iterations
suffice from the upper bound of :func:`pole_pair_flux` even deep in
saturation; :math:`G` is convex and increasing in :math:`u`, so the iterates
decrease monotonically to the root. With the power law
:math:`H(B) = B/(\mu_0\mu_{r,i}) + a B^n` (:mod:`amb_nmcm.bh_curve`) the yoke and
the poles, which carry the same coil flux, share one power:
:math:`l_y H(\Phi_s/A_y) + 2 l_p H(\Phi_s/A_{p,Fe}) = \Phi_s (a_0 + a_1 \Phi_s^{n-1})`
and :math:`H(\Phi/A_r) l_r = \Phi (r_0 + r_1 \Phi^{n-1})` with constants packed once
(:func:`circuit_residual`): two powers per iteration, not three. Within 0.1 % of the
MMF, Newton steps on :math:`\Phi` itself (no logarithm and exponential). A bisection
safeguard keeps every iterate inside the bracket ``[lo, hi]``; the iteration cap is
:data:`MAX_NEWTON_ITERATIONS` and the tolerance a relative flux step of
:data:`FLUX_TOLERANCE`.

Iron paths
----------
* yoke: :math:`A_y = t_y l_a k_{st}`, :math:`l_y = 2\alpha (R_s + h_p + t_y/2)`
  (mid-line arc between the two pole axes);
* pole: :math:`A_{p,Fe} = w_{pb} l_a k_{st}`, :math:`l_p = h_p`, two per pair;
* rotor: :math:`A_r = t_r l_a k_{st}`, :math:`l_r = 2\alpha (R_j - t_r/2)`.

Force
-----
Per pole, virtual work at constant MMF (co-energy) on the gap permeance,
:math:`f_j = \tfrac12 F_j^2 \,|dP_g/dg|_{g_j}` with :math:`F_j = \Phi/P_{g,j}`,
pulling the rotor toward the pole along its axis
:math:`(\cos\theta_j, \sin\theta_j)`. Without fringing,
:math:`f_j = \Phi^2/(2\mu_0 A_p)`, so a pair gives Eq. 1,
:math:`f = \cos\alpha\,\Phi^2/(\mu_0 A_p)`. Eq. 1 applied to the total gap flux
would count the fringing flux as if it pulled with the face pressure; virtual
work gives fringing its true (smaller) share. All eight poles are summed.

Coil currents are :math:`\max(0, I_b \pm i)`: the amplifier is unipolar, so a
coil current is clipped at 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from amb_nmcm.bh_curve import h_and_slope
from amb_nmcm.parameters import MU_0, AMBParameters
from amb_nmcm.permeances import (
    fringe_edge_length_m,
    gap_permeance,
    gap_permeance_slope,
    leakage_permeance,
)
from kernels.compiled_kernel import kernel

__all__ = [
    "FLUX_TOLERANCE",
    "MAX_NEWTON_ITERATIONS",
    "STATE_SIZE",
    "IronPaths",
    "PairFluxState",
    "bearing_forces",
    "bearing_forces_many",
    "bearing_state",
    "bearing_states_many",
    "circuit_constants",
    "circuit_residual",
    "iron_paths",
    "operating_point_status",
    "pair_flux_state",
    "pair_force",
    "pole_angles_rad",
    "pole_pair_flux",
    "pole_pair_gaps",
]

#: Iteration cap of the pole-pair Newton solver (4 on average, at most 8 over
#: gaps 0.2-3.8 mm and coil currents up to 5.5 A; 7 for gaps down to 1e-8 m).
MAX_NEWTON_ITERATIONS = 30
#: Relative flux step at which the Newton solver stops.
FLUX_TOLERANCE = 1e-14
#: Relative MMF residual below which the Newton step is taken on Φ itself (F_req is
#: convex in Φ too, so the iterates still decrease to the root), above it on ln Φ.
_NEAR = 1e-3
#: Length of a bearing state: fx, fy, four coil currents, four gap flux densities.
STATE_SIZE = 10

# Layout of the constants vector built by circuit_constants().
_G0, _TURNS, _BIAS, _AREA, _EDGE, _EXTENT, _PK = 0, 1, 2, 3, 4, 5, 6
_LY, _AY, _LP, _AP_FE, _LR, _AR = 7, 8, 9, 10, 11, 12
_INV_MU, _COEF, _EXP, _FRINGE, _SAT = 13, 14, 15, 16, 17
_SAT_BOUND = 18  # K of the saturation bound, see pole_pair_flux
_COS, _SIN = 19, 27  # eight pole cosines, eight pole sines (pair k: poles 2k, 2k+1)
# the iron MMFs as Phi_s (a0 + a1 Phi_s^(n-1)) (yoke and poles) and Phi (r0 + r1 Phi^(n-1))
_IRON_A0, _IRON_A1, _IRON_R0, _IRON_R1 = 35, 36, 37, 38
_N_CONSTANTS = 39


@dataclass(frozen=True)
class IronPaths:
    """Iron cross-sections (m²) and mean path lengths (m) of one pole pair."""

    yoke_area_m2: float
    yoke_length_m: float
    pole_area_m2: float
    pole_length_m: float
    rotor_area_m2: float
    rotor_length_m: float


def iron_paths(params: AMBParameters) -> IronPaths:
    """Iron path geometry of a pole pair (see module docstring)."""
    geo = params.geometry
    span = 2.0 * params.pole_half_angle_rad
    l_a, k = params.axial_length_m, geo.stacking_factor
    return IronPaths(
        yoke_area_m2=geo.yoke_thickness_m * l_a * k,
        yoke_length_m=span * (params.stator_bore_radius_m + geo.pole_height_m
                              + 0.5 * geo.yoke_thickness_m),
        pole_area_m2=geo.pole_body_width_m * l_a * k,
        pole_length_m=geo.pole_height_m,
        rotor_area_m2=geo.rotor_magnetic_thickness_m * l_a * k,
        rotor_length_m=span * (params.journal_outer_radius_m
                               - 0.5 * geo.rotor_magnetic_thickness_m),
    )


def pole_angles_rad(half_angle_rad: float) -> NDArray[np.float64]:
    """Pole angles θ_j (rad), shape (4, 2): pairs +x, −x, +y, −y; poles at axis ∓ α."""
    axes = np.array([0.0, math.pi, 0.5 * math.pi, 1.5 * math.pi])
    return axes[:, None] + np.array([-half_angle_rad, half_angle_rad])[None, :]


def circuit_constants(params: AMBParameters, plane: bool = False) -> NDArray[np.float64]:
    """Pack a bearing's constants into the float vector the kernels read.

    ``plane=True`` leaves out the terms a plane (2-D) field cannot have, for comparison
    with the 2-D FEM: the fringing tubes along the face edges at the stack ends (the
    edge length becomes the two long sides, 2 l_a) and the end leakage P_3.
    """
    paths = iron_paths(params)
    steel = params.steel
    c = np.zeros(_N_CONSTANTS)
    c[_G0] = params.air_gap_m
    c[_TURNS] = params.turns_per_pole_pair
    c[_BIAS] = params.bias_current_a
    c[_AREA] = params.pole_area_m2
    c[_EDGE] = 2.0 * params.axial_length_m if plane else fringe_edge_length_m(params)
    c[_EXTENT] = params.geometry.fringe_extent_m
    leak = leakage_permeance(params)
    c[_PK] = ((leak.slot_h + leak.tip_h if plane else leak.total_h)
              if params.leakage_enabled else 0.0)
    c[_LY], c[_AY] = paths.yoke_length_m, paths.yoke_area_m2
    c[_LP], c[_AP_FE] = paths.pole_length_m, paths.pole_area_m2
    c[_LR], c[_AR] = paths.rotor_length_m, paths.rotor_area_m2
    c[_INV_MU] = 1.0 / (MU_0 * steel.initial_relative_permeability)
    c[_COEF], c[_EXP] = steel.power_term_at_1t_a_m, steel.power_exponent
    c[_FRINGE] = 1.0 if params.fringing_enabled else 0.0
    c[_SAT] = 1.0 if params.saturation_enabled else 0.0
    inv_n = 1.0 / steel.power_exponent
    c[_SAT_BOUND] = min(paths.pole_area_m2 * (2.0 * paths.pole_length_m) ** -inv_n,
                        paths.yoke_area_m2 * paths.yoke_length_m**-inv_n,
                        paths.rotor_area_m2 * paths.rotor_length_m**-inv_n)
    n, a, inv_mu = steel.power_exponent, steel.power_term_at_1t_a_m, c[_INV_MU]
    ly, ay, lp, ap = paths.yoke_length_m, paths.yoke_area_m2, paths.pole_length_m, \
        paths.pole_area_m2
    c[_IRON_A0] = inv_mu * (ly / ay + 2.0 * lp / ap)
    c[_IRON_A1] = a * (ly * ay**-n + 2.0 * lp * ap**-n)
    c[_IRON_R0] = inv_mu * paths.rotor_length_m / paths.rotor_area_m2
    c[_IRON_R1] = a * paths.rotor_length_m * paths.rotor_area_m2**-n
    theta = pole_angles_rad(params.pole_half_angle_rad).ravel()
    c[_COS:_COS + 8] = np.cos(theta)
    c[_SIN:_SIN + 8] = np.sin(theta)
    return c


@kernel
def circuit_residual(phi: float, gap_reluctance: float, c: NDArray[np.float64]
                     ) -> tuple[float, float, float, float]:
    """The pair's MMF balance at the gap flux Φ (Wb) for R_g1 + R_g2 (1/H), saturating iron.

    Returns the MMF the circuit needs, F_req (A), its slope dF_req/dΦ (A/Wb), the iron's
    incremental reluctance on the coil flux S_Fe = d(l_y H_y + 2 l_p H_p)/dΦ_s (1/H) and
    dF_gb/dΦ (1/H) (module docstring; two powers, yoke and poles sharing one).
    """
    expo, pk = c[_EXP], c[_PK]
    power_r = phi ** (expo - 1.0)
    f_gb = phi * (gap_reluctance + c[_IRON_R0] + c[_IRON_R1] * power_r)
    df_gb = gap_reluctance + c[_IRON_R0] + expo * c[_IRON_R1] * power_r
    phi_s = phi + pk * f_gb
    power_s = phi_s ** (expo - 1.0)
    required = phi_s * (c[_IRON_A0] + c[_IRON_A1] * power_s) + f_gb
    iron = c[_IRON_A0] + expo * c[_IRON_A1] * power_s
    return required, iron * (1.0 + pk * df_gb) + df_gb, iron, df_gb


@kernel
def pole_pair_flux(mmf: float, gap_reluctance: float, c: NDArray[np.float64]) -> float:
    """Gap flux Φ (Wb) of a pole pair for the MMF N·I (A) and R_g1 + R_g2 (1/H).

    Solves the MMF balance of the module docstring (:func:`circuit_residual`); returns
    the exact linear solution when saturation is off (iron of infinite permeability).

    Newton starts at the bracket's upper end, the smaller of the iron-free flux
    ``mmf / gap_reluctance`` and the saturation bound: any iron part k alone
    needs ``l_k a B_k^n <= mmf``, and B_k >= Φ/A_k, so
    ``Φ <= min_k A_k l_k^(-1/n) (mmf/a)^(1/n)`` (the constant min is
    precomputed). Starting there keeps the iteration count small even
    deep in saturation (tiny gaps, large currents).
    """
    if mmf <= 0.0:
        return 0.0
    hi = mmf / gap_reluctance
    if c[_SAT] == 0.0:
        return hi
    hi = min(hi, c[_SAT_BOUND] * (mmf / c[_COEF]) ** (1.0 / c[_EXP]))
    lo = 0.0
    phi = hi
    for _ in range(MAX_NEWTON_ITERATIONS):
        required, slope, _, _ = circuit_residual(phi, gap_reluctance, c)
        if required > mmf:
            hi = phi
        elif required < mmf:
            lo = phi
        else:
            return phi
        excess = required - mmf
        if abs(excess) <= _NEAR * mmf:  # near the root: Newton on Φ, no log and exp
            step = excess / (phi * slope)
            new = phi - excess / slope
        else:
            step = math.log(required / mmf) * required / (phi * slope)
            new = phi * math.exp(-step)
        if abs(step) <= FLUX_TOLERANCE:
            return new
        if not lo < new < hi:
            new = math.sqrt(lo * hi) if lo > 0.0 else 0.5 * hi
        phi = new
    return phi


@kernel
def pole_pair_gaps(k: int, x: float, y: float, c: NDArray[np.float64]
                   ) -> tuple[float, float, float, float, float, float]:
    """Pole axes and gaps of pair k at rotor position (x, y) m: cos θa, sin θa, cos θb,
    sin θb and g = g0 − x cos θ − y sin θ (m) of both poles."""
    ca, sa = c[_COS + 2 * k], c[_SIN + 2 * k]
    cb, sb = c[_COS + 2 * k + 1], c[_SIN + 2 * k + 1]
    return ca, sa, cb, sb, c[_G0] - x * ca - y * sa, c[_G0] - x * cb - y * sb


@kernel
def _pair(k: int, current: float, x: float, y: float,
          c: NDArray[np.float64]) -> tuple[float, float, float]:
    """Force (N, N) of pole pair k on the rotor and its mean face flux density (T)."""
    fx, fy, b, _, _, _ = pair_force(k, current, x, y, c)
    return fx, fy, b


@kernel
def pair_force(k: int, current: float, x: float, y: float, c: NDArray[np.float64]
               ) -> tuple[float, float, float, float, float, float]:
    """Pair k's force fx, fy (N) and mean face flux density (T) for its coil current
    (A) at rotor position (x, y) m, and what its tangent needs again: the gap flux
    Φ (Wb) and the two gap permeances P_a, P_b (H)."""
    area, edge, ext, fringing = c[_AREA], c[_EDGE], c[_EXTENT], c[_FRINGE] != 0.0
    ca, sa, cb, sb, ga, gb = pole_pair_gaps(k, x, y, c)
    pa = gap_permeance(ga, area, edge, ext, fringing)
    pb = gap_permeance(gb, area, edge, ext, fringing)
    phi = pole_pair_flux(c[_TURNS] * current, 1.0 / pa + 1.0 / pb, c)
    mmf_a, mmf_b = phi / pa, phi / pb
    fa = -0.5 * mmf_a * mmf_a * gap_permeance_slope(ga, area, edge, ext, fringing)
    fb = -0.5 * mmf_b * mmf_b * gap_permeance_slope(gb, area, edge, ext, fringing)
    b_face = 0.5 * MU_0 * (mmf_a / ga + mmf_b / gb)
    return fa * ca + fb * cb, fa * sa + fb * sb, b_face, phi, pa, pb


@kernel
def bearing_state(x: float, y: float, ix: float, iy: float,
                  c: NDArray[np.float64]) -> tuple[float, float, float, float, float,
                                                   float, float, float, float, float]:
    """fx, fy (N), coil currents of pairs +x, −x, +y, −y (A), their gap B (T)."""
    bias = c[_BIAS]
    i0, i1 = max(bias + ix, 0.0), max(bias - ix, 0.0)
    i2, i3 = max(bias + iy, 0.0), max(bias - iy, 0.0)
    fx0, fy0, b0 = _pair(0, i0, x, y, c)
    fx1, fy1, b1 = _pair(1, i1, x, y, c)
    fx2, fy2, b2 = _pair(2, i2, x, y, c)
    fx3, fy3, b3 = _pair(3, i3, x, y, c)
    return ((fx0 + fx1) + (fx2 + fx3), (fy0 + fy1) + (fy2 + fy3),
            i0, i1, i2, i3, b0, b1, b2, b3)


@kernel
def bearing_forces(x: float, y: float, ix: float, iy: float,
                   c: NDArray[np.float64]) -> tuple[float, float]:
    """Bearing force (fx, fy) in N on the rotor at (x, y) m for currents (ix, iy) A."""
    s = bearing_state(x, y, ix, iy, c)
    return s[0], s[1]


@kernel
def operating_point_status(x: float, y: float, ix: float, iy: float, gap: float) -> int:
    """0 if (x, y, ix, iy) is admissible, 1 if a value is not finite, 2 if the
    eccentricity reaches the gap (the checks of ``check_operating_point``)."""
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(ix) and math.isfinite(iy)):
        return 1
    if math.hypot(x, y) >= gap:
        return 2
    return 0


@kernel
def bearing_forces_many(x: NDArray[np.float64], y: NDArray[np.float64],
                        ix: NDArray[np.float64], iy: NDArray[np.float64],
                        c: NDArray[np.float64], fx: NDArray[np.float64],
                        fy: NDArray[np.float64]) -> None:
    """:func:`bearing_forces` over 1-D arrays, written into ``fx``, ``fy``."""
    for k in range(x.size):
        s = bearing_state(x[k], y[k], ix[k], iy[k], c)
        fx[k] = s[0]
        fy[k] = s[1]


@kernel
def bearing_states_many(x: NDArray[np.float64], y: NDArray[np.float64],
                        ix: NDArray[np.float64], iy: NDArray[np.float64],
                        c: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """:func:`bearing_state` over 1-D arrays, written into ``out`` (n, STATE_SIZE)."""
    for k in range(x.size):
        s = bearing_state(x[k], y[k], ix[k], iy[k], c)
        for m in range(STATE_SIZE):
            out[k, m] = s[m]


@dataclass(frozen=True)
class PairFluxState:
    """Fluxes (Wb) and flux densities (T) of one pole pair, for design checks."""

    gap_flux_wb: float
    coil_flux_wb: float
    face_flux_density_t: float
    pole_flux_density_t: float
    yoke_flux_density_t: float
    rotor_flux_density_t: float


def pair_flux_state(params: AMBParameters, coil_current_a: float,
                    gap_m: float | None = None) -> PairFluxState:
    """Solve one pole pair with both gaps equal to ``gap_m`` (default g0).

    The coil flux is Φ_s = Φ + F_gb·P_k (see module docstring); the face flux
    density is μ0·F_g/g of the main tube.
    """
    g = params.air_gap_m if gap_m is None else float(gap_m)
    c = circuit_constants(params)
    fringing = c[_FRINGE] != 0.0
    p_gap = gap_permeance(g, c[_AREA], c[_EDGE], c[_EXTENT], fringing)
    rg = 2.0 / p_gap
    phi = float(pole_pair_flux(c[_TURNS] * max(coil_current_a, 0.0), rg, c))
    paths = iron_paths(params)
    f_rotor = 0.0
    if params.saturation_enabled:
        f_rotor = paths.rotor_length_m * h_and_slope(
            phi / paths.rotor_area_m2, c[_INV_MU], c[_COEF], c[_EXP])[0]
    phi_s = float(phi + c[_PK] * (phi * rg + f_rotor))
    return PairFluxState(
        gap_flux_wb=phi,
        coil_flux_wb=phi_s,
        face_flux_density_t=float(MU_0 * phi / (p_gap * g)),
        pole_flux_density_t=phi_s / paths.pole_area_m2,
        yoke_flux_density_t=phi_s / paths.yoke_area_m2,
        rotor_flux_density_t=phi / paths.rotor_area_m2,
    )
