"""Behaviour of the full NMCM of the reference bearing (leakage, fringing, saturation)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from amb_reference import reference_parameters
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from amb_nmcm import linear_coefficients, linearize, make_force_law
from amb_nmcm.bh_curve import field_strength
from amb_nmcm.magnetic_circuit import circuit_constants, iron_paths, pair_flux_state, pole_pair_flux
from amb_nmcm.permeances import leakage_permeance, pole_gap_permeance


@pytest.fixture(scope="module")
def law():
    return make_force_law(reference_parameters(), "nmcm")


def test_gap_flux_density_at_bias_in_design_range(law):
    ev = law.evaluate(0.0, 0.0, 0.0, 0.0)
    assert np.all((ev.gap_flux_density_t >= 0.5) & (ev.gap_flux_density_t <= 0.6))
    assert_allclose(ev.coil_currents_a, 2.5, rtol=0)


def test_iron_reaches_about_1p5_tesla_at_5p5_amperes():
    state = pair_flux_state(reference_parameters(), 5.5)
    assert 1.4 <= max(state.pole_flux_density_t, state.yoke_flux_density_t) <= 1.6
    assert state.rotor_flux_density_t < state.pole_flux_density_t


def test_force_sub_linear_past_the_knee(law):
    slopes = [linearize(law, i_a=i)[0] for i in (2.4, 2.6, 2.8, 3.0)]
    assert np.all(np.diff(slopes) < 0.0)
    k_i_lin, _ = linear_coefficients(reference_parameters())
    ratio = law.forces(0.0, 0.0, 3.0, 0.0)[0] / (k_i_lin * 3.0)
    assert ratio < 0.96  # measured 0.947


def test_saturation_onset_drops_incremental_current_stiffness(law):
    # documented drop: df/di at i = 3 A (+x coil at I_b + 3 A = 5.5 A, −x coil clipped
    # at 0) is ~0.53 of k_i at the centre for the full NMCM; with infinite iron
    # permeability (leakage and fringing kept) it is ~1.0 (clipping removes the
    # opposing pair's negative contribution), so the drop is saturation.
    k_centre, _ = linearize(law)
    k_knee, _ = linearize(law, i_a=3.0)
    assert k_knee / k_centre < 0.6
    unsaturated = make_force_law(replace(reference_parameters(), saturation_enabled=False))
    assert linearize(unsaturated, i_a=3.0)[0] / linearize(unsaturated)[0] > 1.0


def test_force_odd_in_control_current_at_centre(law):
    i = np.linspace(0.05, 3.0, 30)
    fx_pos, fy_pos = law.forces_many(0.0, 0.0, i, 0.0)
    fx_neg, _ = law.forces_many(0.0, 0.0, -i, 0.0)
    assert_allclose(fx_neg, -fx_pos, rtol=1e-12)
    fx_y, fy_y = law.forces_many(0.0, 0.0, 0.0, i)
    assert_allclose(fy_y, fx_pos, rtol=1e-12)


def test_displaced_rotor_pulled_toward_nearer_poles(law):
    d = 0.2 * reference_parameters().air_gap_m
    assert law.forces(d, 0.0, 0.0, 0.0)[0] > 0.0
    assert law.forces(-d, 0.0, 0.0, 0.0)[0] < 0.0
    assert law.forces(0.0, d, 0.0, 0.0)[1] > 0.0
    assert law.forces(0.0, -d, 0.0, 0.0)[1] < 0.0
    fx, fy = law.forces(d, d, 0.0, 0.0)
    assert fx > 0.0 and fy > 0.0
    assert_allclose(fx, fy, rtol=1e-12)


def test_cross_coupling_fy_symmetric_in_x(law):
    x = np.linspace(0.0, 0.5, 11) * reference_parameters().air_gap_m
    for iy in (-2.0, 1.0, 3.0):
        _, fy_pos = law.forces_many(x, 0.0, 0.0, iy)
        _, fy_neg = law.forces_many(-x, 0.0, 0.0, iy)
        assert_allclose(fy_pos, fy_neg, rtol=1e-12)


def test_full_nmcm_stiffness_near_eq4(law):
    k_i, k_s = linearize(law)
    k_i_eq4, k_s_eq4 = linear_coefficients(reference_parameters())
    # fringing adds ~+11 % force at fixed MMF, iron and leakage take ~1 %
    assert 1.0 < k_i / k_i_eq4 < 1.2
    assert 0.9 < k_s / k_s_eq4 < 1.1


def test_switches_change_the_physics():
    base = reference_parameters()
    fx = {}
    for name in ("leakage_enabled", "fringing_enabled", "saturation_enabled"):
        fx[name] = make_force_law(replace(base, **{name: False})).forces(0.0, 0.0, 3.0, 0.0)[0]
    full = make_force_law(base).forces(0.0, 0.0, 3.0, 0.0)[0]
    assert fx["leakage_enabled"] > full  # less iron flux, less saturation
    assert fx["fringing_enabled"] < full  # fringing tubes add force
    assert fx["saturation_enabled"] > full


def test_unipolar_clipping_of_coil_currents(law):
    ev = law.evaluate(0.0, 0.0, 3.0, -2.7)
    assert_allclose(ev.coil_currents_a, [5.5, 0.0, 0.0, 5.2], rtol=1e-15, atol=0)
    assert ev.gap_flux_density_t[1] == 0.0 and ev.gap_flux_density_t[2] == 0.0


@pytest.mark.parametrize("gap_m", [4e-3, 2e-3, 5e-4, 1e-5, 1e-8])
@pytest.mark.parametrize("current_a", [1e-6, 0.5, 2.5, 5.5, 30.0, 1e3])
def test_pole_pair_flux_solves_the_mmf_balance(gap_m, current_a):
    p = reference_parameters()
    c = circuit_constants(p)
    paths = iron_paths(p)
    p_k = leakage_permeance(p).total_h
    rg = 2.0 / float(pole_gap_permeance(gap_m, p))
    mmf = p.turns_per_pole_pair * current_a

    def required_mmf(phi: float) -> float:
        f_gb = phi * rg + paths.rotor_length_m * float(field_strength(phi / paths.rotor_area_m2,
                                                                      p.steel))
        phi_s = phi + p_k * f_gb
        return (paths.yoke_length_m * float(field_strength(phi_s / paths.yoke_area_m2, p.steel))
                + 2 * paths.pole_length_m * float(field_strength(phi_s / paths.pole_area_m2,
                                                                 p.steel))
                + f_gb - mmf)

    with np.errstate(over="ignore"):  # H(B) overflows to +inf far above the root: fine
        reference = brentq(required_mmf, 0.0, mmf / rg, xtol=1e-300, rtol=1e-15, maxiter=500)
    assert_allclose(pole_pair_flux(mmf, rg, c), reference, rtol=1e-12)
