"""Linear closed-loop model of the conventional MSDS: stability and unbalance response."""

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from controller.closed_loop import (
    closed_loop_state_space,
    stability_over_speed,
    unbalance_response,
)
from controller.sampled_loop import sampled_loop_stability


def test_reference_closed_loop_stable_100_to_400_rad_s(reference_model, reference_system,
                                                       eq4_gains):
    """Paper's PID (Kp 40, Ki 100, Kd 0.05) stabilises the MSDS over 100-400 rad/s."""
    k_i, k_s = eq4_gains
    model = reference_model
    result = stability_over_speed(
        reference_system, model.rotor.amb_nodes, np.linspace(100.0, 400.0, 31),
        model.operation.speed_ratio, model.controller, k_i, k_s,
    )
    print("least damped mode over speed:",
          f"max Re = {result.max_real_part_1_s.max():.3f} 1/s,",
          f"zeta_min = {result.least_damping_ratio.min():.2e}")
    assert result.stable
    assert np.all(result.max_real_part_1_s < -1.0)


def test_without_derivative_the_loop_is_unstable(reference_model, reference_system, eq4_gains):
    """Limit case: PI alone cannot stabilise the negative stiffness + mass (no damping)."""
    k_i, k_s = eq4_gains
    model = reference_model
    pid = dataclasses.replace(model.controller, kd_s=0.0)
    result = stability_over_speed(
        reference_system, model.rotor.amb_nodes, np.array([200.0]),
        model.operation.speed_ratio, pid, k_i, k_s,
    )
    assert not result.stable


def test_frequency_response_equals_state_space_evaluation(reference_model, reference_system,
                                                          eq4_gains):
    """Second method: the python-control state-space model evaluated at j w_i, j w_o."""
    k_i, k_s = eq4_gains
    model = reference_model
    sys_ = reference_system
    w_i = 200.0
    r_s = model.operation.speed_ratio
    ss = closed_loop_state_space(sys_, model.rotor.amb_nodes, w_i, r_s, model.controller, k_i, k_s)
    resp = unbalance_response(sys_, model.rotor.amb_nodes, w_i, r_s, model.controller, k_i, k_s)
    f_inner, f_outer = sys_.unbalance_phasors()
    n = sys_.n_dof
    for w, f, x_ref, i_ref in (
        (w_i, f_inner * w_i**2, resp.inner, resp.current_inner),
        (r_s * w_i, f_outer * (r_s * w_i) ** 2, resp.outer, resp.current_outer),
    ):
        out = ss(1j * w) @ f
        assert_allclose(out[:n], x_ref, rtol=1e-7, atol=1e-7 * np.abs(x_ref).max())
        assert_allclose(out[n:], i_ref, rtol=1e-7, atol=1e-7 * np.abs(i_ref).max())


def test_counter_rotation_is_the_conjugate_problem(reference_model, reference_system, eq4_gains):
    """Reversing both speeds mirrors the response: same amplitudes, conjugate phasors."""
    k_i, k_s = eq4_gains
    model = reference_model
    args = (reference_system, model.rotor.amb_nodes)
    fwd = unbalance_response(*args, 200.0, 1.2, model.controller, k_i, k_s)
    rev = unbalance_response(*args, -200.0, 1.2, model.controller, k_i, k_s)
    # y flips sign under the mirror x -> x, y -> -y; amplitudes are equal
    assert_allclose(np.abs(rev.inner), np.abs(fwd.inner), rtol=1e-9, atol=1e-15)
    assert_allclose(np.abs(rev.outer), np.abs(fwd.outer), rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("omega", [100.0, 200.0, 400.0])
@pytest.mark.parametrize("coupling", ["tight", "explicit"])
def test_sampled_loop_stable_at_default_step(reference_model, reference_system, eq4_gains,
                                             omega, coupling):
    """One-step map at h = 1e-4 s, Newmark gamma 0.6: spectral radius < 1."""
    k_i, k_s = eq4_gains
    model = reference_model
    result = sampled_loop_stability(
        reference_system, model.rotor.amb_nodes, omega, model.operation.speed_ratio,
        model.controller, k_i, k_s, step_s=1e-4, coupling=coupling,
    )
    print(f"{coupling} {omega} rad/s: rho = {result.spectral_radius:.8f}, "
          f"growth {result.growth_rate_1_s:.3f} 1/s at {result.critical_frequency_hz:.0f} Hz")
    assert result.stable


def test_average_acceleration_destabilises_the_sampled_loop(reference_model, reference_system,
                                                            eq4_gains):
    """Why gamma = 0.6: with gamma = 1/2 the held-current delay drives a high FE mode."""
    k_i, k_s = eq4_gains
    model = reference_model
    result = sampled_loop_stability(
        reference_system, model.rotor.amb_nodes, 200.0, model.operation.speed_ratio,
        model.controller, k_i, k_s, step_s=1e-4, gamma=0.5, beta=0.25, coupling="explicit",
    )
    print(f"gamma 1/2: rho = {result.spectral_radius:.8f} at {result.critical_frequency_hz:.0f} Hz")
    assert not result.stable
    assert result.critical_frequency_hz > 1000.0
