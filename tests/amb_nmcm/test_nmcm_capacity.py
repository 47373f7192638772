"""Bearing-capacity curves (paper Fig. 5) and their figure."""

from __future__ import annotations

import numpy as np
from amb_reference import reference_parameters
from matplotlib.figure import Figure
from numpy.testing import assert_allclose

from amb_nmcm import bearing_capacity_curves, linear_coefficients, make_force_law
from amb_nmcm.capacity_plot import plot_bearing_capacity


def test_capacity_curves_data():
    p = reference_parameters()
    curves = bearing_capacity_curves(p)
    assert curves.nmcm_force_n.shape == curves.linear_force_n.shape == (2, 61)
    assert_allclose(curves.eccentricity_ratio, [0.0, 0.2])
    k_i, k_s = linear_coefficients(p)
    expected_linear = (k_s * curves.eccentricity_ratio[:, None] * p.air_gap_m
                       + k_i * curves.control_current_a[None, :])
    assert_allclose(curves.linear_force_n, expected_linear, rtol=1e-12, atol=1e-9)
    law = make_force_law(p, "nmcm")
    assert_allclose(curves.nmcm_force_n[1, -1], law.forces(0.2 * p.air_gap_m, 0, 3.0, 0)[0],
                    rtol=1e-12)
    # Fig. 5: the nonlinear model falls below the linear one at large current
    assert curves.nmcm_force_n[0, -1] < curves.linear_force_n[0, -1]
    assert abs(curves.nmcm_force_n[1, 0]) < abs(curves.linear_force_n[1, 0])
    assert np.all(np.diff(curves.nmcm_force_n, axis=1) > 0.0)


def test_capacity_figure_has_two_panels_with_both_models(tmp_path):
    curves = bearing_capacity_curves(reference_parameters(), np.linspace(0.0, 3.0, 13))
    fig = plot_bearing_capacity(curves)
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 2
    assert all(len(ax.get_lines()) == 2 for ax in fig.axes)
    fig.savefig(tmp_path / "capacity.png")
    assert (tmp_path / "capacity.png").stat().st_size > 0
