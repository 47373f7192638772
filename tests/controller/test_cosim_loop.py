"""The co-simulated loop under a master: why Jacobi destabilises it and what fixes it.

Checked against the independent sampled-loop map of :mod:`controller.sampled_loop`
(Gauss-Seidel = its ``explicit`` coupling, the AMB Jacobian under Gauss-Seidel = its
``tight`` coupling), and against the runs in ``tests/scenarios/cosim/test_master.py``.
"""

import pytest
from numpy.testing import assert_allclose

from controller.cosim_loop import cosimulation_stability
from controller.sampled_loop import sampled_loop_stability

H = 1e-4


@pytest.mark.parametrize(("interface", "coupling"), [("force", "explicit"),
                                                     ("amb-jacobian", "tight")])
def test_gauss_seidel_is_the_sampled_loop(reference_loop, interface, coupling):
    ours = cosimulation_stability(reference_loop, 200.0, H, "gauss-seidel", interface)
    ref = sampled_loop_stability(reference_loop, 200.0, H, coupling=coupling)
    assert_allclose(ours.spectral_radius, ref.spectral_radius, rtol=1e-9)


def test_jacobi_with_the_force_is_unstable_at_a_kilohertz(reference_loop):
    """Two steps of delay on the current path, one on k_s x: a ~1 kHz mode grows."""
    r = cosimulation_stability(reference_loop, 200.0, H, "jacobi", "force")
    assert r.spectral_radius > 1.05
    assert 900.0 < r.critical_frequency_hz < 1200.0


def test_the_amb_jacobian_alone_is_not_enough(reference_loop):
    """k_s implicit removes the AMB's delay; the controller's one step remains."""
    r = cosimulation_stability(reference_loop, 200.0, H, "jacobi", "amb-jacobian")
    assert r.spectral_radius > 1.02
    assert 900.0 < r.critical_frequency_hz < 1300.0


@pytest.mark.parametrize("omega", [100.0, 200.0, 400.0])
def test_with_the_controller_law_jacobi_is_gauss_seidel(reference_loop, omega):
    jac = cosimulation_stability(reference_loop, omega, H, "jacobi", "amb+controller")
    gs = cosimulation_stability(reference_loop, omega, H, "gauss-seidel", "amb+controller")
    assert jac.spectral_radius < 1.0
    assert_allclose(jac.spectral_radius, gs.spectral_radius, rtol=1e-9)


def test_bad_names_are_refused(reference_loop):
    with pytest.raises(ValueError, match="master must be"):
        cosimulation_stability(reference_loop, 200.0, H, "newton")
    with pytest.raises(ValueError, match="interface must be"):
        cosimulation_stability(reference_loop, 200.0, H, interface="magic")
