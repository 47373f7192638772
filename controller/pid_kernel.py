"""The digital PID's rule, defined once, and the six-axis board as one compiled call.

:func:`pid_axis` is the sample of one axis (the equations of :mod:`controller.pid`:
Tustin integral with conditional integration, filtered derivative, saturation) and
:func:`pid_axis_law` the next sample's affine law of that axis; nothing else computes
them. :func:`controller.pid.pid_update` and :func:`controller.pid.next_sample_law` (the
reference path, any state shape) run their Python source (``.py_func``: no compiled
code); :func:`pid_sample` calls them compiled, reading the displacements and the
injected disturbances from and writing the currents, the sampled displacements and the
next-sample law into one value array by index: the hot path of a co-simulation unit,
with no allocation and no Python per axis. The coefficient vector's layout is
:data:`COEFFICIENTS` (:func:`controller.pid.coefficient_vector` packs it).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from kernels.compiled_kernel import kernel

__all__ = ["COEFFICIENTS", "next_sample_law_into", "pid_axis", "pid_axis_law", "pid_sample",
           "pid_samples"]

#: Layout of the coefficient vector: K_p (V/V), g_I = K_i h / 2, a_D = (2 tau - h) /
#: (2 tau + h), g_D = 2 K_d / (2 tau + h), A_s (V/m), A_a (A/V), i_max (A).
COEFFICIENTS = ("kp", "integral_gain", "derivative_pole", "derivative_gain",
                "sensor_gain_v_m", "amplifier_gain_a_v", "current_limit_a")
_KP, _GI, _AD, _GD, _AS, _AA, _LIMIT = range(len(COEFFICIENTS))


@kernel
def pid_axis(c: NDArray[np.float64], integral: NDArray[np.float64],
             derivative: NDArray[np.float64], previous_error: NDArray[np.float64], k: int,
             e: float, first: bool) -> float:
    """One sample of axis ``k``: the saturated current (A) for the error ``e`` (V).

    Parameters
    ----------
    c : sequence of float
        The coefficients, layout :data:`COEFFICIENTS`.
    integral, derivative, previous_error : ndarray
        Per axis I (V), D (V), e_{k-1} (V); entry ``k`` is updated.
    k : int
        The axis.
    e : float
        Its error :math:`e = A_s (x_{ref} - x)` (V).
    first : bool
        The controller's first sample: e_{-1} = e (no derivative kick).
    """
    kp, gi, ad, gd, aa, limit = c[_KP], c[_GI], c[_AD], c[_GD], c[_AA], c[_LIMIT]
    if first:
        previous_error[k] = e
    ep = previous_error[k]
    increment = gi * (e + ep)
    d = derivative[k] * ad
    d += gd * (e - ep)
    derivative[k] = d
    previous_error[k] = e
    out = kp * e
    out += integral[k]
    out += d
    # conditional integration: no integration where the tentative current is beyond the
    # limit and the error pushes it further out
    tentative = aa * (out + increment)
    if abs(tentative) > limit and tentative * e > 0.0:
        increment = 0.0
    integral[k] += increment
    out += increment
    out *= aa
    return min(max(out, -limit), limit)


@kernel
def pid_axis_law(c: NDArray[np.float64], integral: NDArray[np.float64],
                 derivative: NDArray[np.float64], previous_error: NDArray[np.float64],
                 k: int, started: bool) -> tuple[float, float]:
    """Axis ``k``'s next-sample law ``i = b + G x``: (b in A, G in A/m), with the state
    after the last sample (``started``: a sample was taken; see
    :func:`controller.pid.next_sample_law`)."""
    kp, gi, ad, gd, a_s, aa = c[_KP], c[_GI], c[_AD], c[_GD], c[_AS], c[_AA]
    if started:
        gain = -a_s * aa * (kp + gi + gd)
        bias = previous_error[k] * (gi - gd)
        bias += integral[k]
    else:
        gain = -a_s * aa * (kp + 2.0 * gi)
        bias = integral[k]
    bias += ad * derivative[k]
    bias *= aa
    return bias, gain


@kernel
def next_sample_law_into(values: NDArray[np.float64], k: int, dist: float,
                         c: NDArray[np.float64], state: NDArray[np.float64],
                         law_bias: NDArray[np.intp], law_gain: NDArray[np.intp]) -> None:
    """Axis ``k``'s next-sample law (:func:`pid_axis_law`, started) of ``x - d`` with the
    disturbance ``dist`` (m) held: ``values[law_bias[k]]`` (A), ``values[law_gain[k]]``
    (A/m); ``state`` is the ``[I, D, e_prev, started]`` matrix."""
    bias, gain = pid_axis_law(c, state[0], state[1], state[2], k, True)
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
        The coefficients (:func:`controller.pid.coefficient_vector`).
    state : ndarray (4, n_axes)
        Rows I, D, e_prev, started (:func:`controller.pid.state_matrix`), updated.
    law : bool
        Write the next sample's law (else the held current and gain 0).
    """
    a_s = c[_AS]
    for k in range(inputs.size):
        x = values[inputs[k]]
        dist = values[disturbances[k]]
        e = (x - dist) * -a_s
        first = state[3, k] == 0.0
        state[3, k] = 1.0
        out = pid_axis(c, state[0], state[1], state[2], k, e, first)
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
