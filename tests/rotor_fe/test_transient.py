"""DualRotorStepper: steady unbalance response, rotor angles, refactorisation, AMB input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rotor_fe.loads import DiskLoad
from rotor_fe.modal import support_matrices
from rotor_fe.transient import DualRotorStepper, RotorAngle

H = 1e-4


def _supported(system, k=2e5, c=300.0, alpha=0.0):
    """The system with ground springs at the AMB nodes folded into K and C."""
    Ks, Cs = support_matrices(system, system.model.amb_nodes, k, c)
    return dataclasses.replace(system, K=system.K + Ks, C=system.C + Cs + alpha * system.M)


@pytest.mark.parametrize(
    ("speed_ratio", "gamma", "rel_tol"),
    [(1.2, 0.5, 1e-3), (-1.2, 0.5, 1e-3), (1.2, 0.6, 1e-2), (-1.2, 0.6, 1e-2)],
)
def test_steady_unbalance_response_matches_frequency_domain(
    reference_system, speed_ratio, gamma, rel_tol
):
    """Start on the exact periodic solution q(t) = Re(sum_r X_r e^{j w_r t}) with
    X_r = (K - w_r^2 M + j w_r D)^-1 F_r w_r^2; Newmark must stay on it.
    gamma = 1/2 is second order: at w h = 0.024 its error is ~(w h)^2 times the
    dynamic amplification, < 1e-3 of the orbit amplitude. gamma = 0.6 is first order
    (its numerical damping acts like an extra (gamma - 1/2) h K q'), measured ~0.7 %:
    1 % is required."""
    s = _supported(reference_system)
    wi = 200.0
    wo = speed_ratio * wi
    D = s.velocity_matrix(wi, wo)
    Fi, Fo = s.unbalance_phasors()
    X = [np.linalg.solve(s.K - w**2 * s.M + 1j * w * D, F * w**2) for F, w in ((Fi, wi), (Fo, wo))]

    def exact(t, order):
        return sum(np.real((1j * w) ** order * x * np.exp(1j * w * t))
                   for x, w in zip(X, (wi, wo), strict=True))

    st = DualRotorStepper(s, H, output_nodes=(1, 4, 8), omega_inner0_rad_s=wi,
                          omega_outer0_rad_s=wo, gamma=gamma, beta=(gamma + 0.5) ** 2 / 4)
    st.integrator.set_state(exact(0.0, 0), exact(0.0, 1), exact(0.0, 2))
    amb = np.zeros(6)
    out_dofs = [d for n in (1, 4, 8) for d in s.translation_dofs(n)]
    err, amp = 0.0, 0.0
    for k in range(1, 2001):
        y = st.advance(amb, wi, wo)
        ref = exact(k * H, 0)[out_dofs]
        err = max(err, np.max(np.abs(y - ref)))
        amp = max(amp, np.max(np.abs(ref)))
    print(f"r_s={speed_ratio}, gamma={gamma}: max error {err:.3e} m of amplitude {amp:.3e} m")
    assert err < rel_tol * amp
    assert st.factorisation_count == 1


def test_rotor_angle_exact_for_constant_and_ramped_speed():
    a = RotorAngle(H, angle0_rad=0.3, omega0_rad_s=100.0)
    for k in range(1, 300_001):
        phi = a.advance(k, 100.0)
    assert_allclose(math.remainder(phi - (0.3 + 100.0 * 300_000 * H), 2 * math.pi), 0.0,
                    atol=1e-9)
    b = RotorAngle(H, omega0_rad_s=10.0)
    alpha = 50.0
    for k in range(1, 1001):
        phi = b.advance(k, 10.0 + alpha * k * H)
    t = 1000 * H
    assert_allclose(math.remainder(phi - (10.0 * t + 0.5 * alpha * t * t), 2 * math.pi), 0.0,
                    atol=1e-12)
    assert b.alpha_rad_s2 == pytest.approx(alpha)


def test_factorisation_reused_at_constant_speed(reference_system):
    st = DualRotorStepper(reference_system, H, omega_inner0_rad_s=100.0, omega_outer0_rad_s=120.0)
    amb = np.zeros(6)
    for _ in range(100):
        st.advance(amb, 100.0, 120.0)
    assert st.factorisation_count == 1
    st.advance(amb, 101.0, 120.0)          # speed change: rebuilt once
    assert st.factorisation_count == 2
    for _ in range(50):
        st.advance(amb, 101.0, 120.0)
    assert st.factorisation_count == 2
    for k in range(10):                    # run-up: every step changes the speed
        st.advance(amb, 101.0 + k + 1, 120.0)
    assert st.factorisation_count == 12
    assert st.step_count == 161


def test_speed_tolerance_limits_refactorisation(reference_system):
    st = DualRotorStepper(reference_system, H, speed_tolerance_rad_s=1.0)
    amb = np.zeros(6)
    for k in range(100):                   # ramp 0 -> 10 rad/s in 0.1 rad/s steps
        st.advance(amb, 0.1 * (k + 1), 0.0)
    assert st.factorisation_count == 1 + 9


def test_amb_forces_reach_static_deflection(reference_system):
    """Constant AMB forces on the supported, heavily damped rotor settle to K^-1 B u."""
    s = _supported(reference_system, alpha=300.0)
    st = DualRotorStepper(s, 1e-3)
    u = np.array([10.0, -5.0, 3.0, 2.0, -4.0, 8.0])
    for _ in range(3000):
        y = st.advance(u, 0.0, 0.0)
    B = s.force_input_matrix(s.model.amb_nodes)
    assert_allclose(y, B.T @ np.linalg.solve(s.K, B @ u), rtol=1e-6)


def test_external_disk_load(reference_system):
    s = _supported(reference_system, alpha=300.0)
    st = DualRotorStepper(s, 1e-3, output_nodes=(2,))
    load = DiskLoad(node=2, force_n=50.0, direction_rad=-math.pi / 2, ramp_time_s=0.2)
    f = np.zeros(s.n_dof)
    for k in range(1, 3001):
        y = st.advance(np.zeros(6), 0.0, 0.0, load.force_vector(s, k * 1e-3, out=f))
    static = np.linalg.solve(s.K, load.force_vector(s, 10.0))
    assert_allclose(y, static[list(s.translation_dofs(2))], rtol=1e-6, atol=1e-15)
    assert y[1] < 0


def test_bad_speed_rejected(reference_system):
    st = DualRotorStepper(reference_system, H)
    with pytest.raises(ValueError, match="omega_inner=nan"):
        st.advance(np.zeros(6), float("nan"), 0.0)
    with pytest.raises(ValueError, match="speed_tolerance_rad_s"):
        DualRotorStepper(reference_system, H, speed_tolerance_rad_s=-1.0)
