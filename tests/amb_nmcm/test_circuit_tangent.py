"""The NMCM's exact tangent (implicit differentiation) against two other methods.

* the closed-form derivatives of the ideal magnet (no leakage, no fringing, linear
  iron), anywhere on the x axis:
  d f_x/dx = μ0 A N² cos²α / 2 · [I₊²/(g0 − x cos α)³ + I₋²/(g0 + x cos α)³],
  d f_x/di = μ0 A N² cos α / 2 · [I₊/(g0 − x cos α)² + I₋/(g0 + x cos α)²];
* Richardson-extrapolated central differences of the force itself, for the full
  model (leakage, fringing, M330-50A saturation) at eccentric, saturated points.
"""

from __future__ import annotations

import math

import numpy as np
from amb_reference import ideal_parameters, reference_parameters
from numpy.testing import assert_allclose

from amb_nmcm import MU_0
from amb_nmcm.circuit_tangent import TANGENT_CACHE_SIZE, bearing_outputs, bearing_tangent
from amb_nmcm.magnetic_circuit import bearing_forces, bearing_state, circuit_constants


def _richardson(f, z: float, step: float) -> float:
    """Central difference of f at z, extrapolated from steps 2·step and step (error O(step⁴))."""
    d1 = (f(z + step) - f(z - step)) / (2.0 * step)
    d2 = (f(z + 2.0 * step) - f(z - 2.0 * step)) / (4.0 * step)
    return (4.0 * d1 - d2) / 3.0


def _numerical_tangent(c, x, y, ix, iy):
    g0 = c[0]
    d, h = 2e-4 * g0, 2e-3
    return (_richardson(lambda v: bearing_forces(v, y, ix, iy, c)[0], x, d),
            _richardson(lambda v: bearing_forces(x, v, ix, iy, c)[1], y, d),
            _richardson(lambda v: bearing_forces(x, y, v, iy, c)[0], ix, h),
            _richardson(lambda v: bearing_forces(x, y, ix, v, c)[1], iy, h))


def test_ideal_magnet_tangent_equals_the_closed_form_along_x():
    p = ideal_parameters()
    c = circuit_constants(p)
    ca = math.cos(p.pole_half_angle_rad)
    g0, ib, n = p.air_gap_m, p.bias_current_a, p.turns_per_pole_pair
    k = MU_0 * p.pole_area_m2 * n**2 / 2.0
    for x in np.linspace(-0.5, 0.5, 11) * g0:
        for i in (-2.0, -0.5, 0.0, 1.0, 2.4):
            ip, im = ib + i, ib - i
            gp, gm = g0 - x * ca, g0 + x * ca
            kxx = k * ca**2 * (ip**2 / gp**3 + im**2 / gm**3)
            kix = k * ca * (ip / gp**2 + im / gm**2)
            kxx_, _, kix_, _ = bearing_tangent(x, 0.0, i, 0.0, c)
            # rtol 1e-12: the same closed form evaluated in another order
            assert_allclose([kxx_, kix_], [kxx, kix], rtol=1e-12)


def test_full_model_tangent_equals_extrapolated_differences():
    c = circuit_constants(reference_parameters())
    g0 = c[0]
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 60:
        x, y = rng.uniform(-0.55, 0.55, 2) * g0
        ix, iy = rng.uniform(-2.4, 2.4, 2)  # every coil conducts (bias 2.5 A)
        if math.hypot(x, y) > 0.6 * g0:
            continue
        exact = np.array(bearing_tangent(x, y, ix, iy, c))
        numerical = np.array(_numerical_tangent(c, x, y, ix, iy))
        # rtol 1e-7: the extrapolated differences' truncation and round-off
        assert_allclose(exact, numerical, rtol=1e-7)
        checked += 1


def test_a_coil_switched_off_contributes_no_slope():
    c = circuit_constants(reference_parameters())
    # i_x = 3 A > I_b: the -x pair carries no current; its force and slope are 0
    exact = bearing_tangent(1e-4, 0.0, 3.0, 0.0, c)
    numerical = _numerical_tangent(c, 1e-4, 0.0, 3.0, 0.0)
    assert_allclose(exact, numerical, rtol=1e-7)


def test_bearing_outputs_write_the_state_and_an_affine_law_exact_at_the_point():
    c = circuit_constants(reference_parameters())
    values = np.zeros(24)
    inputs = np.array([0, 1, 2, 3], dtype=np.intp)
    outputs = np.arange(4, 20, dtype=np.intp)
    values[:4] = (3e-4, -2e-4, 1.0, -0.5)
    cache = np.zeros(TANGENT_CACHE_SIZE)
    assert bearing_outputs(values, inputs, outputs, c, cache, 0.0, 0.0) == 0
    state = bearing_state(*values[:4], c)
    assert_allclose(values[4:14], state, rtol=0, atol=0)
    fx0, fy0, kxx, kyy, kix, kiy = values[14:20]
    assert_allclose([kxx, kyy, kix, kiy], bearing_tangent(*values[:4], c), rtol=0, atol=0)
    x, y, ix, iy = values[:4]
    # rtol 1e-14: the intercept is f - k·z, so f0 + k·z gives f back to rounding
    assert_allclose([fx0 + kxx * x + kix * ix, fy0 + kyy * y + kiy * iy], state[:2],
                    rtol=1e-14)


def test_the_tangent_is_reused_only_inside_the_tolerances():
    c = circuit_constants(reference_parameters())
    inputs = np.array([0, 1, 2, 3], dtype=np.intp)
    outputs = np.arange(4, 20, dtype=np.intp)
    cache = np.zeros(TANGENT_CACHE_SIZE)
    values = np.zeros(24)
    values[:4] = (1e-4, 0.0, 0.5, 0.0)
    bearing_outputs(values, inputs, outputs, c, cache, 1e-5, 0.01)
    first = values[16:20].copy()
    values[0] += 0.5e-5  # inside: the slopes are kept, the intercepts follow the point
    bearing_outputs(values, inputs, outputs, c, cache, 1e-5, 0.01)
    assert_allclose(values[16:20], first, rtol=0, atol=0)
    values[0] += 1e-5  # outside: taken again
    bearing_outputs(values, inputs, outputs, c, cache, 1e-5, 0.01)
    assert_allclose(values[16:20], bearing_tangent(*values[:4], c), rtol=0, atol=0)
    assert values[16] != first[0]
