"""The M330-50A power-law fit against its published magnetisation points."""

from __future__ import annotations

import numpy as np
from amb_reference import reference_parameters
from numpy.testing import assert_allclose

from amb_nmcm.bh_curve import (
    M330_50A_FIELD_A_M,
    dh_db,
    field_strength,
    field_strength_slope,
    fit_power_law,
    flux_density,
    h_of_b,
    m330_50a_flux_density_t,
)
from amb_nmcm.parameters import MU_0


def test_fit_reproduces_published_points_in_flux_density():
    # The quantity the circuit cares about: B at the published H within 0.05 T at all
    # 15 points (0.5-1.9 T; largest deviations 0.049 T at 1.9 T and 0.042 T at 0.5 T),
    # within 0.04 T from 0.6 to 1.8 T.
    steel = reference_parameters().steel
    b_data = m330_50a_flux_density_t()
    b_fit = flux_density(M330_50A_FIELD_A_M, steel)
    assert_allclose(b_fit, b_data, atol=0.05, rtol=0)
    assert_allclose(b_fit[1:-1], b_data[1:-1], atol=0.04, rtol=0)


def test_fit_reproduces_published_points_in_field_strength():
    # H(B) of a single power law: rms ln error 0.143, every point within 40 %.
    steel = reference_parameters().steel
    h_fit = field_strength(m330_50a_flux_density_t(), steel)
    log_error = np.log(h_fit / np.asarray(M330_50A_FIELD_A_M))
    assert np.sqrt(np.mean(log_error**2)) < 0.15
    assert_allclose(h_fit, M330_50A_FIELD_A_M, rtol=0.40)


def test_model_file_parameters_are_the_least_squares_fit():
    steel = reference_parameters().steel
    fit = fit_power_law(m330_50a_flux_density_t(), M330_50A_FIELD_A_M)
    assert_allclose(
        (fit.initial_relative_permeability, fit.power_term_at_1t_a_m, fit.power_exponent),
        (steel.initial_relative_permeability, steel.power_term_at_1t_a_m, steel.power_exponent),
        rtol=1e-4)


def test_curve_monotonic_smooth_with_analytic_slope():
    steel = reference_parameters().steel
    b = np.linspace(0.0, 2.2, 221)
    h = field_strength(b, steel)
    assert np.all(np.diff(h) > 0.0)
    slope = field_strength_slope(b, steel)
    assert np.all(np.diff(slope) >= 0.0)  # convex
    assert np.all(np.diff(slope[b >= 0.3]) > 0.0)
    inv_mu = 1.0 / (MU_0 * steel.initial_relative_permeability)
    args = (inv_mu, steel.power_term_at_1t_a_m, steel.power_exponent)
    for bb in (0.3, 1.0, 1.5, 1.9):
        numeric = (h_of_b(bb + 1e-6, *args) - h_of_b(bb - 1e-6, *args)) / 2e-6
        assert_allclose(dh_db(bb, *args), numeric, rtol=1e-7)
    assert_allclose(h_of_b(-1.2, *args), -h_of_b(1.2, *args), rtol=1e-15)
    assert_allclose(flux_density(field_strength(b, steel), steel), b, rtol=1e-12, atol=1e-15)
