"""Flux-tube permeances: limits and derivatives."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from amb_reference import reference_parameters
from numpy.testing import assert_allclose

from amb_nmcm.parameters import MU_0
from amb_nmcm.permeances import (
    fringe_edge_length_m,
    gap_permeance,
    gap_permeance_slope,
    leakage_permeance,
    pole_gap_permeance,
    slot_wedge,
)


def test_gap_permeance_main_tube_and_fringing():
    p = reference_parameters()
    g0 = p.air_gap_m
    edge, ext = fringe_edge_length_m(p), p.geometry.fringe_extent_m
    main = MU_0 * p.pole_area_m2 / g0
    assert_allclose(gap_permeance(g0, p.pole_area_m2, edge, ext, False), main, rtol=1e-15)
    fringe = 2 * MU_0 * edge / math.pi * math.log(1 + ext / g0)
    assert_allclose(gap_permeance(g0, p.pole_area_m2, edge, ext, True), main + fringe, rtol=1e-14)
    assert_allclose(pole_gap_permeance(g0, p), main + fringe, rtol=1e-14)
    assert 1.05 < (main + fringe) / main < 1.25


def test_gap_permeance_slope_is_the_derivative():
    p = reference_parameters()
    edge, ext = fringe_edge_length_m(p), p.geometry.fringe_extent_m
    for g in (5e-4, 2e-3, 3.5e-3):
        for fringing in (False, True):
            h = 1e-9
            numeric = (gap_permeance(g + h, p.pole_area_m2, edge, ext, fringing)
                       - gap_permeance(g - h, p.pole_area_m2, edge, ext, fringing)) / (2 * h)
            assert_allclose(gap_permeance_slope(g, p.pole_area_m2, edge, ext, fringing), numeric,
                            rtol=1e-6)


def test_slot_wedge_geometry():
    p = reference_parameters()
    w = slot_wedge(p)
    assert_allclose(w.wedge_angle_rad, 2 * p.pole_half_angle_rad, rtol=1e-15)
    # the pole-tip corners of a pair are 2 ρ_t sin α apart at the bore (slot opening)
    opening = 2 * w.tip_distance_m * math.sin(p.pole_half_angle_rad)
    assert 0.010 < opening < 0.020
    assert w.tip_distance_m < w.coil_distance_m < w.yoke_distance_m


def test_slot_leakage_tends_to_one_third_of_parallel_slot():
    # A far-away wedge apex (tiny angle) is a parallel slot of width β·ρ: the
    # linearly distributed MMF gives μ0 l_a L / (3 w_s).
    p = reference_parameters()
    beta, rho_c, span, l_a = 1e-4, 200.0, 0.03, p.axial_length_m
    rho_y = rho_c + span
    exact = MU_0 * l_a / (beta * span**2) * (
        rho_y**2 * math.log(rho_y / rho_c) - 2 * rho_y * span + 0.5 * (rho_y**2 - rho_c**2))
    w_s = beta * (rho_c + 0.5 * span)
    assert_allclose(exact, MU_0 * l_a * span / (3 * w_s), rtol=1e-3)


def test_leakage_regions_positive_and_plausible():
    p = reference_parameters()
    leak = leakage_permeance(p)
    assert leak.slot_h > 0 and leak.tip_h > 0 and leak.end_h > 0
    # pole-flux / gap-flux ratio 1 + P_k (R_g1 + R_g2) of a centred pair: 1.1-1.3
    gap_branch = 2.0 / float(pole_gap_permeance(p.air_gap_m, p))
    assert 1.1 < 1 + leak.total_h * gap_branch < 1.3
    longer = leakage_permeance(replace(p, geometry=replace(p.geometry, pole_height_m=0.04)))
    assert longer.slot_h > leak.slot_h and np.isclose(longer.tip_h, leak.tip_h)
