"""The six-axis digital PID of :mod:`controller.pid` as one compiled call per sample.

:func:`pid_sample` does what :func:`controller.pid.pid_update` and
:func:`controller.pid.next_sample_law` do, in the same floating-point operations and
order (so the currents are the same to the last bit), reading the displacements and
the injected disturbances from and writing the currents, the sampled displacements
and the next-sample law into one value array by index: the hot path of a co-simulation
unit, with no allocation and no Python per axis. :func:`coefficient_vector` packs
:class:`~controller.pid.PIDCoefficients`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from controller.pid import PIDCoefficients, PIDState
from kernels.compiled_kernel import kernel

__all__ = ["coefficient_vector", "next_sample_law_into", "pid_samples", "pid_sample",
           "state_matrix"]

#: Layout of :func:`coefficient_vector`.
_KP, _GI, _AD, _GD, _AS, _AA, _LIMIT = range(7)


def coefficient_vector(c: PIDCoefficients) -> NDArray[np.float64]:
    """``[kp, g_I, a_D, g_D, A_s, A_a, i_max]`` for :func:`pid_sample`."""
    return np.array([c.kp, c.integral_gain, c.derivative_pole, c.derivative_gain,
                     c.sensor_gain_v_m, c.amplifier_gain_a_v, c.current_limit_a])


def state_matrix(state: PIDState) -> NDArray[np.float64]:
    """``[I, D, e_prev, started]`` rows (shape (4, n_axes)) for :func:`pid_sample`."""
    started = np.full(state.integral_v.shape, 1.0 if state.started else 0.0)
    return np.vstack([state.integral_v, state.derivative_v, state.previous_error_v, started])


@kernel
def next_sample_law_into(values: NDArray[np.float64], k: int, dist: float,
                         c: NDArray[np.float64], state: NDArray[np.float64],
                         law_bias: NDArray[np.intp], law_gain: NDArray[np.intp]) -> None:
    """:func:`controller.pid.next_sample_law` of axis ``k`` (started), the law of
    ``x - d`` with the disturbance ``dist`` (m) held: ``values[law_bias[k]]`` (A) and
    ``values[law_gain[k]]`` (A/m)."""
    kp, gi, ad, gd, a_s, aa = c[_KP], c[_GI], c[_AD], c[_GD], c[_AS], c[_AA]
    bias = state[2, k] * (gi - gd)
    bias += state[0, k]
    bias += ad * state[1, k]
    bias *= aa
    gain = -a_s * aa * (kp + gi + gd)
    if dist != 0.0:  # the law of x - d, with d held
        bias -= gain * dist
    values[law_bias[k]] = bias
    values[law_gain[k]] = gain


@kernel
def pid_sample(values: NDArray[np.float64], inputs: NDArray[np.intp],
               disturbances: NDArray[np.intp], currents: NDArray[np.intp],
               sampled: NDArray[np.intp],
               law_bias: NDArray[np.intp], law_gain: NDArray[np.intp],
               c: NDArray[np.float64], state: NDArray[np.float64], law: bool) -> None:
    """One sample of every axis, in place.

    Parameters
    ----------
    values : ndarray
        The unit's values; ``values[inputs]`` are the displacements (m),
        ``values[disturbances]`` the signals injected at the summing point (m):
        the error is :math:`e = -A_s (x - d)` (with d = +0 exactly :math:`-A_s x`).
    inputs, disturbances, currents, sampled, law_bias, law_gain : ndarray of int
        Indices of the displacements and the disturbances, and where the currents (A), the sampled
        displacements (m) and the next-sample law's bias (A) and gain (A/m) go.
    c : ndarray
        :func:`coefficient_vector`.
    state : ndarray (4, n_axes)
        :func:`state_matrix`, updated in place.
    law : bool
        Write the next sample's law (else the held current and gain 0).
    """
    kp, gi, ad, gd, a_s, aa, limit = c[_KP], c[_GI], c[_AD], c[_GD], c[_AS], c[_AA], c[_LIMIT]
    for k in range(inputs.size):
        x = values[inputs[k]]
        dist = values[disturbances[k]]
        e = (x - dist) * -a_s
        if state[3, k] == 0.0:
            state[2, k] = e
            state[3, k] = 1.0
        ep = state[2, k]
        increment = gi * (e + ep)
        d = state[1, k] * ad
        d += gd * (e - ep)
        state[1, k] = d
        state[2, k] = e
        out = kp * e
        out += state[0, k]
        out += d
        tentative = aa * (out + increment)
        if abs(tentative) > limit and tentative * e > 0.0:
            increment = 0.0
        state[0, k] += increment
        out += increment
        out *= aa
        out = min(max(out, -limit), limit)
        values[currents[k]] = out
        values[sampled[k]] = x
        if law:
            next_sample_law_into(values, k, dist, c, state, law_bias, law_gain)
        else:
            values[law_bias[k]] = out
            values[law_gain[k]] = 0.0


@kernel
def pid_samples(values: NDArray[np.float64], inputs: NDArray[np.intp],
                disturbances: NDArray[np.intp], currents: NDArray[np.intp],
               sampled: NDArray[np.intp],
                law_bias: NDArray[np.intp], law_gain: NDArray[np.intp],
                c: NDArray[np.float64], state: NDArray[np.float64], counters: NDArray[np.int64],
                t0: float, sample_time: float, time_s: float, step_s: float) -> bool:
    """Every sample a digital board takes over the step ``(time_s, time_s + step_s]``.

    Sample j is at ``t0 + j T_s``; ``counters[0]`` counts the samples taken (updated);
    the law is the next sample's when ``T_s`` equals the step (within 1e-9, relative),
    else the held current. Returns whether a sample-per-step law was written
    (the caller republishes the law when that changed without a sample).
    """
    one = abs(step_s - sample_time) <= 1e-9 * max(abs(step_s), abs(sample_time))
    last = math.floor((time_s + step_s - t0) / sample_time * (1.0 + 1e-12) + 1e-9)
    while counters[0] <= last:
        pid_sample(values, inputs, disturbances, currents, sampled, law_bias, law_gain, c,
                   state, one)
        counters[0] += 1
    return one
