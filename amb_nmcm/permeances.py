r"""Flux-tube permeances of the NMCM (paper Fig. 4a, 4b), Roters' method.

Air gap (Fig. 4a), per pole, gap :math:`g` (uniform over the face)
-------------------------------------------------------------------
* main tube *b*, the prism under the face: :math:`P_b = \mu_0 A_p / g`;
* edge tubes *a*, one along each edge of the face (total edge length
  :math:`L_e = 2(w_p + l_a)`, the face perimeter): flux leaving the pole side
  between the face and the height :math:`t` (``fringe_extent_m``) runs on
  quarter circles centred on the rotor surface below the pole edge, radii
  :math:`g` to :math:`g + t`, entering both iron surfaces at right angles
  (Roters' quarter annulus):
  :math:`P_a = \frac{2\mu_0 L_e}{\pi}\ln\left(1 + \frac{t}{g}\right)`.

:math:`P_g = P_b + P_a` and
:math:`dP_g/dg = -\mu_0 A_p/g^2 - \frac{2\mu_0 L_e}{\pi}\frac{t}{g(g+t)}`.
The rotor surface is treated as flat under a pole and the gap as uniform over
the face (:math:`g_j = g_0 - x\cos\theta_j - y\sin\theta_j` at the pole axis).

Leakage (Fig. 4b), per pole pair, driven by the gap-branch MMF
---------------------------------------------------------------
The two poles of a pair have parallel sides, so their facing sides form a
wedge of angle :math:`\beta = 2\alpha` whose apex lies on the pair axis at
:math:`(w/2)/\sin\alpha` from the bearing centre. Along a side, measured from
the apex, the pole tip is at :math:`\rho_t` and the yoke at :math:`\rho_y`;
field lines in the slot are circular arcs about the apex (length
:math:`\beta\rho`). The magnetic-potential difference between the two sides is
the full gap-branch MMF :math:`F` at the tip and falls linearly to 0 at the
yoke over the coil height; a region with the MMF fraction :math:`u(\rho)` counts
with the energy-equivalent weight :math:`u^2`.

1. Slot leakage across the coil region :math:`\rho_c = \rho_t + h_t` to
   :math:`\rho_y` (:math:`L = \rho_y - \rho_c`, :math:`u = (\rho_y-\rho)/L`):
   :math:`P_1 = \frac{\mu_0 l_a}{\beta L^2}\left[\rho_y^2\ln\frac{\rho_y}{\rho_c}
   - 2\rho_y L + \frac{\rho_y^2-\rho_c^2}{2}\right]`, which for parallel sides
   :math:`w_s` apart reduces to the classical :math:`\mu_0 l_a L/(3 w_s)`
   (the 1/3 of a linearly distributed MMF).
2. Pole-tip leakage across the coil-free slot opening from the top of the
   fringing band to the coil (:math:`\rho_t + t` to :math:`\rho_c`, u = 1):
   :math:`P_2 = \frac{\mu_0 l_a}{\beta}\ln\frac{\rho_c}{\rho_t + t}`.
3. End leakage at both axial ends: semicircular tubes between the coplanar end
   faces (width :math:`w`) of the two poles, chord distance
   :math:`s(\rho) = 2\rho\sin(\beta/2)`, per unit length
   :math:`\frac{\mu_0}{\pi}\ln(1 + 2w/s)`:
   :math:`P_3 = 2\int_{\rho_t}^{\rho_y} \frac{\mu_0}{\pi}
   \ln\left(1+\frac{2w}{s(\rho)}\right) u(\rho)^2\,d\rho` (Gauss–Legendre).

:math:`R_k = 1/(P_1 + P_2 + P_3)`. Leakage to the poles of the neighbouring
pairs is neglected: in the N-S-S-N layout adjacent poles of different pairs
have the same polarity, so only the (small) current difference drives it.
The leakage permeance depends on the stator geometry only, not on the rotor
position, so it is computed once per bearing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from amb_nmcm.parameters import MU_0, AMBParameters
from kernels.compiled_kernel import kernel

__all__ = [
    "LeakagePermeance",
    "SlotWedge",
    "fringe_edge_length_m",
    "gap_permeance",
    "gap_permeance_curvature",
    "gap_permeance_slope",
    "leakage_permeance",
    "pole_gap_permeance",
    "slot_wedge",
]

_GAUSS_NODES = 24


@kernel
def gap_permeance(g: float, area: float, edge_length: float, extent: float,
                  fringing: bool) -> float:
    """Air-gap permeance P_g(g) of one pole (H): main tube + quarter-annulus edges."""
    p = MU_0 * area / g
    if fringing:
        p += 2.0 * MU_0 * edge_length / math.pi * math.log1p(extent / g)
    return p


@kernel
def gap_permeance_slope(g: float, area: float, edge_length: float, extent: float,
                        fringing: bool) -> float:
    """dP_g/dg of one pole (H/m), negative."""
    d = -MU_0 * area / (g * g)
    if fringing:
        d -= 2.0 * MU_0 * edge_length / math.pi * extent / (g * (g + extent))
    return d


@kernel
def gap_permeance_curvature(g: float, area: float, edge_length: float, extent: float,
                            fringing: bool) -> float:
    r"""d²P_g/dg² of one pole (H/m²), positive:
    :math:`2\mu_0 A_p/g^3 + \frac{2\mu_0 L_e}{\pi}\frac{t(2g+t)}{g^2(g+t)^2}`."""
    d = 2.0 * MU_0 * area / (g * g * g)
    if fringing:
        d += 2.0 * MU_0 * edge_length / math.pi * extent * (2.0 * g + extent) \
            / (g * g * (g + extent) * (g + extent))
    return d


def fringe_edge_length_m(params: AMBParameters) -> float:
    """Total length of the pole-face edges carrying fringing tubes, 2(w_p + l_a) (m)."""
    return 2.0 * (params.pole_width_m + params.axial_length_m)


def pole_gap_permeance(g_m: ArrayLike, params: AMBParameters) -> NDArray[np.float64]:
    """Vectorised :func:`gap_permeance` for the bearing's pole (H)."""
    g = np.asarray(g_m, dtype=float)
    p = MU_0 * params.pole_area_m2 / g
    if params.fringing_enabled:
        p = p + (2.0 * MU_0 * fringe_edge_length_m(params) / np.pi
                 * np.log1p(params.geometry.fringe_extent_m / g))
    return p


@dataclass(frozen=True)
class SlotWedge:
    """Slot between the two poles of a pair, seen from the wedge apex.

    Attributes
    ----------
    wedge_angle_rad : float
        β = 2α, angle between the facing pole sides (rad).
    tip_distance_m : float
        ρ_t, apex to the pole-tip corner along a side (m).
    coil_distance_m : float
        ρ_c = ρ_t + tip_leakage_height_m, apex to the coil top (m).
    yoke_distance_m : float
        ρ_y, apex to the yoke along a side (m).
    """

    wedge_angle_rad: float
    tip_distance_m: float
    coil_distance_m: float
    yoke_distance_m: float


def slot_wedge(params: AMBParameters) -> SlotWedge:
    """Slot wedge of a pole pair from the pole layout (see module docstring)."""
    geo = params.geometry
    half_w = 0.5 * geo.pole_body_width_m
    apex_s = half_w / math.tan(params.pole_half_angle_rad)
    bore = params.stator_bore_radius_m
    tip = math.sqrt(bore**2 - half_w**2) - apex_s
    yoke = math.sqrt((bore + geo.pole_height_m) ** 2 - half_w**2) - apex_s
    return SlotWedge(2.0 * params.pole_half_angle_rad, tip, tip + geo.tip_leakage_height_m, yoke)


@dataclass(frozen=True)
class LeakagePermeance:
    """Leakage permeances of one pole pair (H); ``total_h`` = 1/R_k."""

    slot_h: float
    tip_h: float
    end_h: float

    @property
    def total_h(self) -> float:
        """P_k = P_1 + P_2 + P_3 (H)."""
        return self.slot_h + self.tip_h + self.end_h


def _end_leakage(params: AMBParameters, wedge: SlotWedge) -> float:
    """Region 3, both axial ends, MMF-weighted (H)."""
    nodes, weights = np.polynomial.legendre.leggauss(_GAUSS_NODES)
    w = params.geometry.pole_body_width_m
    chord = 2.0 * math.sin(0.5 * wedge.wedge_angle_rad)

    def integral(a: float, b: float, coil: bool) -> float:
        rho = 0.5 * (b - a) * nodes + 0.5 * (b + a)
        per_length = MU_0 / np.pi * np.log1p(2.0 * w / (chord * rho))
        if coil:
            per_length = per_length * ((wedge.yoke_distance_m - rho)
                                       / (wedge.yoke_distance_m - wedge.coil_distance_m)) ** 2
        return float(0.5 * (b - a) * np.sum(weights * per_length))

    one_end = (integral(wedge.tip_distance_m, wedge.coil_distance_m, False)
               + integral(wedge.coil_distance_m, wedge.yoke_distance_m, True))
    return 2.0 * one_end


def leakage_permeance(params: AMBParameters) -> LeakagePermeance:
    """Leakage permeance of one pole pair, regions 1–3 of Fig. 4b (H)."""
    wedge = slot_wedge(params)
    beta, l_a = wedge.wedge_angle_rad, params.axial_length_m
    rho_c, rho_y = wedge.coil_distance_m, wedge.yoke_distance_m
    span = rho_y - rho_c
    slot = MU_0 * l_a / (beta * span**2) * (
        rho_y**2 * math.log(rho_y / rho_c) - 2.0 * rho_y * span + 0.5 * (rho_y**2 - rho_c**2))
    tip = MU_0 * l_a / beta * math.log(
        rho_c / (wedge.tip_distance_m + params.geometry.fringe_extent_m))
    return LeakagePermeance(slot, tip, _end_leakage(params, wedge))
