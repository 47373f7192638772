"""Discrete PID against scipy's bilinear discretisation and closed forms."""

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

from controller.parameters import PIDParameters
from controller.pid import DiscretePID, PIDCoefficients, PIDState, pid_update

H = 1.0e-4
# a limit no test signal reaches, for the linear tests
LINEAR = PIDParameters(current_limit_a=1.0e9)


def _continuous_pid_tf(p: PIDParameters) -> tuple[np.ndarray, np.ndarray]:
    """(Kp + Ki/s + Kd s/(tau s + 1)) as num/den of s, times A_a (A per V)."""
    tau = p.derivative_filter_time_constant_s
    # common denominator s (tau s + 1)
    num = np.polyadd(np.polyadd(p.kp * np.array([tau, 1.0, 0.0]), p.ki_1_s * np.array([tau, 1.0])),
                     p.kd_s * np.array([1.0, 0.0, 0.0]))
    den = np.array([tau, 1.0, 0.0])
    return p.amplifier_gain_a_v * num, den


def _run(pid: DiscretePID, x: np.ndarray) -> np.ndarray:
    return np.array([pid.step(np.full(1, xk))[0] for xk in x])


def test_pid_equals_scipy_bilinear_discretisation():
    """Response to an arbitrary input equals scipy's Tustin image of the continuous PID.

    scipy builds its discrete system independently (state space, bilinear); agreement
    to 1e-9 relative shows the recursion is the Tustin PID it claims to be.
    """
    rng = np.random.default_rng(1)
    x = 1e-5 * rng.standard_normal(400)
    x[0] = 0.0  # zero history, as scipy's zero initial state
    pid = DiscretePID(LINEAR, H, n_axes=1)
    current = _run(pid, x)
    num, den = _continuous_pid_tf(LINEAR)
    numd, dend, _ = signal.cont2discrete((num, den), H, method="bilinear")
    error = -LINEAR.sensor_gain_v_m * x
    _, expected = signal.dlsim((numd.ravel(), dend, H), error)
    expected = expected.ravel()
    assert_allclose(current, expected, rtol=1e-9, atol=1e-12 * np.max(np.abs(expected)))


@pytest.mark.parametrize("freq_hz", [5.0, 38.2, 300.0, 2000.0])
def test_frequency_response_is_continuous_pid_at_warped_frequency(freq_hz):
    """Steady sine response equals C(j w') with w' = (2/h) tan(w h / 2) (bilinear map).

    The closed form is independent of the recursion; it also bounds how far the
    discrete controller is from the continuous one at w: (w h)^2 / 12 in frequency.
    """
    w = 2 * np.pi * freq_hz
    n = int(round(0.2 / H))
    t = np.arange(n) * H
    x = 1e-6 * np.sin(w * t)
    p = dataclasses.replace(LINEAR, ki_1_s=0.0)
    current = _run(DiscretePID(p, H, n_axes=1), x)
    settled = t > 0.1
    basis = np.column_stack([np.sin(w * t[settled]), np.cos(w * t[settled])])
    coef, *_ = np.linalg.lstsq(basis, current[settled], rcond=None)
    # x = Im(X e^{jwt}) -> i = Im(E e^{jwt}) = Re(E) sin + Im(E) cos
    measured = complex(coef[0], coef[1])
    w_warped = 2.0 / H * np.tan(w * H / 2.0)
    tau = p.derivative_filter_time_constant_s
    jw = 1j * w_warped
    c = p.amplifier_gain_a_v * (p.kp + p.kd_s * jw / (tau * jw + 1.0))
    expected = -p.sensor_gain_v_m * 1e-6 * c
    assert_allclose(measured, expected, rtol=1e-6)


def test_step_response_terms():
    """Constant error: P immediate, integral exact ramp, derivative zero (no kick)."""
    p = LINEAR
    pid = DiscretePID(p, H, n_axes=1)
    x = -1e-6
    e = p.sensor_gain_v_m * 1e-6
    out = _run(pid, np.full(50, x))
    k = np.arange(50)
    # I_k = Ki h/2 (e + e) (k + 1) with e_{-1} = e_0
    expected = p.amplifier_gain_a_v * (p.kp * e + p.ki_1_s * H * e * (k + 1))
    assert_allclose(out, expected, rtol=1e-12)


def test_derivative_filter_decay_matches_time_constant():
    """Error step after start: the derivative term decays as the bilinear image of e^{-t/tau}."""
    p = dataclasses.replace(LINEAR, kp=0.0, ki_1_s=0.0, derivative_filter_time_constant_s=1e-3)
    pid = DiscretePID(p, H, n_axes=1)
    out = _run(pid, np.concatenate([[0.0], np.full(200, -1e-6)]))[1:]
    e = p.sensor_gain_v_m * 1e-6
    t = np.arange(200) * H
    continuous = p.amplifier_gain_a_v * p.kd_s / p.derivative_filter_time_constant_s * e
    # Tustin output k is the continuous response half a sample later; the pole's error
    # (h/tau)^3/12 per sample accumulates to < 0.5 % over 50 samples at h/tau = 0.1
    assert_allclose(out[:50], continuous * np.exp(-(t[:50] + H / 2) / 1e-3), rtol=5e-3)


def test_saturation_and_anti_windup():
    """A large error holds the current at the limit without winding the integral up."""
    p = PIDParameters()
    pid = DiscretePID(p, H, n_axes=1)
    out = _run(pid, np.full(2000, -1e-3))  # e = 0.8 V -> far past 3 A
    assert_allclose(out, p.current_limit_a, rtol=0, atol=0)
    assert_allclose(pid.state.integral_v, 0.0, atol=0)
    # error reverses: the current leaves saturation at once
    out = _run(pid, np.full(3, 1e-4))
    assert np.all(out < 0.0)
    without = PIDCoefficients.from_parameters(dataclasses.replace(p, current_limit_a=1e9), H)
    state = PIDState.zeros(1)
    buf = np.zeros(1)
    for _ in range(2000):
        pid_update(without, state, np.full(1, 0.8), buf)
    # what the clamp prevented: Ki t e = 100 * 0.2 * 0.8 V
    assert_allclose(state.integral_v[0], 16.0, rtol=1e-9)


def test_batch_equals_single_axes():
    rng = np.random.default_rng(2)
    x = 1e-4 * rng.standard_normal((100, 3, 6))
    batch_coeffs = PIDCoefficients.from_parameters(PIDParameters(), H)
    state = PIDState.zeros((3, 6))
    out = np.zeros((3, 6))
    batch = []
    for xk in x:
        pid_update(batch_coeffs, state, -800.0 * xk, out)
        batch.append(out.copy())
    for b in range(3):
        pid = DiscretePID(PIDParameters(), H)
        single = np.array([pid.step(xk[b]).copy() for xk in x])
        assert_allclose(np.array(batch)[:, b], single, rtol=1e-14, atol=0)


@pytest.mark.parametrize(
    ("field", "value"),
    [("kp", -1.0), ("kd_s", float("nan")), ("derivative_filter_time_constant_s", 0.0),
     ("current_limit_a", -3.0), ("sensor_gain_v_m", float("inf"))],
)
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        PIDParameters(**{field: value})


def test_bad_sample_time():
    with pytest.raises(ValueError, match="sample_time_s"):
        DiscretePID(PIDParameters(), 0.0)
