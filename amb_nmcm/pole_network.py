r"""A per-pole magnetic network of the bearing: the structure the NMCM's pair loops lack.

Diagnostic model (linear iron, no leakage) for the comparison with the 2-D FEM
(docs/guide/fem-check.md). The NMCM puts the two poles of a pair in
series, so they carry one flux. In the bearing all eight poles meet in the common yoke and in
the common rotor; here each pole j is its own branch between the yoke (magnetic potential 0)
and the rotor (potential :math:`\psi`): the coil MMF :math:`s_j F_j`
(:math:`F_j = \tfrac N2 \max(0, I_b \pm i)`, polarity :math:`s_j` N-S-S-N as in
:data:`amb_nmcm.fem.solve.POLE_POLARITY`) across the gap permeance :math:`P_j(g_j)` of
:func:`amb_nmcm.permeances.gap_permeance` (plane fringing: edge length 2 l_a, as
``NMCMForceLaw(plane=True)``), with :math:`g_j = g_0 - x\cos\theta_j - y\sin\theta_j`.
Flux conservation at the rotor, :math:`\sum_j P_j (s_j F_j - \psi) = 0`, fixes
:math:`\psi`; the pole forces are the co-energy derivatives
:math:`f_j = -\tfrac12 (s_j F_j - \psi)^2\, dP_j/dg`, along the pole axes.

Without fringing, at the centre: :math:`k_s = \mu_0 A_p N^2 I_b^2/g_0^3` (the four poles off
the displacement axis count with :math:`\cos^2 67.5°`), against the series loops'
:math:`k_s\cos^2\alpha`; k_i is the same in both.
"""

from __future__ import annotations

import numpy as np

from amb_nmcm.magnetic_circuit import pole_angles_rad
from amb_nmcm.parameters import AMBParameters
from amb_nmcm.permeances import gap_permeance, gap_permeance_slope

__all__ = ["POLE_POLARITY", "pole_network_forces", "pole_network_stiffness"]

#: Polarity of the eight poles in the order of pole_angles_rad (pairs +x, -x, +y, -y).
POLE_POLARITY = (1.0, -1.0, 1.0, -1.0, -1.0, 1.0, -1.0, 1.0)


def pole_network_forces(params: AMBParameters, x_m: float, y_m: float, i_x_a: float,
                        i_y_a: float) -> tuple[float, float]:
    """Force (fx, fy) on the rotor (N) of the per-pole network (module docstring)."""
    theta = pole_angles_rad(params.pole_half_angle_rad).ravel()
    ib = params.bias_current_a
    pair = np.maximum(np.array([ib + i_x_a, ib - i_x_a, ib + i_y_a, ib - i_y_a]), 0.0)
    mmf = np.array(POLE_POLARITY) * 0.5 * params.turns_per_pole_pair * np.repeat(pair, 2)
    gaps = params.air_gap_m - x_m * np.cos(theta) - y_m * np.sin(theta)
    edge, extent = 2.0 * params.axial_length_m, params.geometry.fringe_extent_m
    fringing = params.fringing_enabled
    perm = np.array([gap_permeance(g, params.pole_area_m2, edge, extent, fringing)
                     for g in gaps])
    slope = np.array([gap_permeance_slope(g, params.pole_area_m2, edge, extent, fringing)
                      for g in gaps])
    psi = float(np.sum(perm * mmf) / np.sum(perm))
    pull = -0.5 * (mmf - psi) ** 2 * slope
    return float(np.sum(pull * np.cos(theta))), float(np.sum(pull * np.sin(theta)))


def pole_network_stiffness(params: AMBParameters, current_step_a: float = 1e-4,
                           displacement_step_m: float = 1e-7) -> tuple[float, float]:
    """k_i (N/A) and k_s (N/m) of the network at the centre, by central differences."""
    h, d = current_step_a, displacement_step_m
    k_i = (pole_network_forces(params, 0.0, 0.0, h, 0.0)[0]
           - pole_network_forces(params, 0.0, 0.0, -h, 0.0)[0]) / (2.0 * h)
    k_s = (pole_network_forces(params, d, 0.0, 0.0, 0.0)[0]
           - pole_network_forces(params, -d, 0.0, 0.0, 0.0)[0]) / (2.0 * d)
    return k_i, k_s
