"""Ideal limit of the NMCM (no leakage, no fringing, μ_iron = ∞) and the linear law.

Closed form of the ideal magnet with each pole's own gap g0 ∓ x cos α (both poles
of a pair at ±α from the pair axis, rotor displaced along x):

    f_x = μ0 A_p N² cos α / 4 · [(I_b+i)²/(g0 − x cos α)² − (I_b−i)²/(g0 + x cos α)²]

(coil currents clipped at 0). Its derivatives at the centre are

    k_i = μ0 A_p N² I_b cos α / g0²            (= Eq. 4)
    k_s = μ0 A_p N² I_b² cos² α / g0³           (= Eq. 4 × cos α)

Eq. 4 takes the displacement x as the change of every pole gap; the gap of a pole
at ±α from the displacement changes by x cos α only, hence the extra cos α.
"""

from __future__ import annotations

import math

import numpy as np
from amb_reference import ideal_parameters, reference_parameters
from numpy.testing import assert_allclose

from amb_nmcm import MU_0, linear_coefficients, linearize, make_force_law


def ideal_force_x(x: np.ndarray, i: np.ndarray) -> np.ndarray:
    p = ideal_parameters()
    ca = math.cos(p.pole_half_angle_rad)
    g0, ib = p.air_gap_m, p.bias_current_a
    scale = MU_0 * p.pole_area_m2 * p.turns_per_pole_pair**2 * ca / 4.0
    i_pos, i_neg = np.maximum(ib + i, 0.0), np.maximum(ib - i, 0.0)
    return scale * (i_pos**2 / (g0 - x * ca) ** 2 - i_neg**2 / (g0 + x * ca) ** 2)


def test_ideal_nmcm_equals_closed_form_on_grid():
    p = ideal_parameters()
    x = np.linspace(-0.6, 0.6, 25)[:, None] * p.air_gap_m
    i = np.linspace(-3.0, 3.0, 31)[None, :]
    law = make_force_law(p, "nmcm")
    fx, fy = law.forces_many(x, 0.0, i, 0.0)
    expected = ideal_force_x(x, i)
    # rtol 1e-9; atol 1e-9 of the bias-pair force for the zero crossing at x = i = 0
    assert_allclose(fx, expected, rtol=1e-9, atol=1e-9 * abs(ideal_force_x(0.0, 2.5)))
    assert_allclose(fy, 0.0, atol=1e-9 * abs(ideal_force_x(0.0, 2.5)))


def test_ideal_nmcm_y_axis_mirrors_x_axis():
    p = ideal_parameters()
    law = make_force_law(p, "nmcm")
    y = np.linspace(-0.5, 0.5, 11) * p.air_gap_m
    i = np.linspace(-2.0, 2.0, 11)
    fx, fy = law.forces_many(0.0, y, 0.0, i)
    assert_allclose(fy, ideal_force_x(y, i), rtol=1e-9, atol=1e-9)


def test_ideal_nmcm_current_stiffness_equals_eq4():
    p = ideal_parameters()
    k_i, _ = linearize(make_force_law(p, "nmcm"))
    k_i_eq4, _ = linear_coefficients(p)
    assert_allclose(k_i, k_i_eq4, rtol=1e-6)


def test_ideal_nmcm_displacement_stiffness_is_eq4_times_cos_alpha():
    # Eq. 4 neglects the projection x cos α of the displacement on the pole axis;
    # the exact derivative of the ideal magnet is Eq. 4 × cos α.
    p = ideal_parameters()
    _, k_s = linearize(make_force_law(p, "nmcm"))
    exact = (MU_0 * p.pole_area_m2 * p.turns_per_pole_pair**2 * p.bias_current_a**2
             * math.cos(p.pole_half_angle_rad) ** 2 / p.air_gap_m**3)
    assert_allclose(k_s, exact, rtol=1e-6)
    _, k_s_eq4 = linear_coefficients(p)
    assert_allclose(k_s / k_s_eq4, math.cos(p.pole_half_angle_rad), rtol=1e-6)


def test_ideal_pair_force_is_eq1():
    # Eq. 1: f_x = cos α/(μ0 A_p)·(Φ1² − Φ3²) with Φ = μ0 A_p N I / (2 g) and
    # B = Φ/A_p; evaluate reports B, so f_x = cos α A_p/μ0 (B1² − B3²).
    p = ideal_parameters()
    law = make_force_law(p, "nmcm")
    ev = law.evaluate(0.3 * p.air_gap_m, 0.0, 1.2, 0.0)
    b = ev.gap_flux_density_t
    eq1 = math.cos(p.pole_half_angle_rad) * p.pole_area_m2 / MU_0 * (b[0] ** 2 - b[1] ** 2)
    assert_allclose(ev.force_x_n, eq1, rtol=1e-12)


def test_linear_law_is_exactly_eq4():
    p = reference_parameters()
    k_i, k_s = linear_coefficients(p)
    base = MU_0 * p.pole_area_m2 * p.turns_per_pole_pair**2 * math.cos(p.pole_half_angle_rad)
    assert_allclose(k_i, base * p.bias_current_a / p.air_gap_m**2, rtol=1e-15)
    assert_allclose(k_s, base * p.bias_current_a**2 / p.air_gap_m**3, rtol=1e-15)
    assert_allclose((k_i, k_s), (89.82, 1.1228e5), rtol=1e-3)  # numbers of the brief
    law = make_force_law(p, "linear")
    assert_allclose(linearize(law), (k_i, k_s), rtol=1e-9)
    fx, fy = law.forces(2e-4, -1e-4, 1.5, -0.5)
    assert_allclose((fx, fy), (k_s * 2e-4 + k_i * 1.5, -k_s * 1e-4 - k_i * 0.5), rtol=1e-15)
