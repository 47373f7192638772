r"""Discrete PID of a digital AMB controller board, one call per sample.

Each axis runs, at sample k with period h (s),

.. math::

    e_k &= A_s (x_{ref,k} - x_k) \quad (V) \\
    I_k &= I_{k-1} + K_i \tfrac{h}{2} (e_k + e_{k-1}) \\
    D_k &= \frac{2\tau - h}{2\tau + h} D_{k-1} + \frac{2 K_d}{2\tau + h} (e_k - e_{k-1}) \\
    i_k &= \mathrm{clip}\big(A_a (K_p e_k + I_k + D_k),\ -i_{max},\ i_{max}\big)

i.e. the Tustin (bilinear) images of :math:`K_i/s` and :math:`K_d s/(\tau s + 1)`, so
that the discrete controller's frequency response matches the continuous one used
by :mod:`controller.closed_loop` up to the bilinear frequency warping
(:math:`\omega h / 2` small). Anti-windup is by conditional integration: while the
current is saturated and the error drives it further into saturation, the integral
keeps its previous value.

The state is explicit (:class:`PIDState`): arrays of shape ``(..., n_axes)``, so a
batch of scenario points can be advanced at once. The rule of one axis is written once,
:func:`controller.pid_kernel.pid_axis` (and :func:`~controller.pid_kernel.pid_axis_law`
for the next-sample law); :func:`pid_update` and :func:`next_sample_law` run its Python
source axis by axis (no compiled code: the reference path), the compiled board
(:func:`controller.pid_kernel.pid_sample`) the same functions compiled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from controller.parameters import PIDParameters
from controller.pid_kernel import COEFFICIENTS, pid_axis, pid_axis_law

__all__ = ["DiscretePID", "PIDCoefficients", "PIDState", "coefficient_vector",
           "next_sample_law", "pid_update", "state_matrix"]

#: The rules' Python source (the reference path runs no compiled code).
_pid_axis = pid_axis.py_func
_pid_axis_law = pid_axis_law.py_func


@dataclass(frozen=True)
class PIDCoefficients:
    """Discrete coefficients of :func:`pid_update` for one sample time.

    Parameters
    ----------
    kp : float
        Proportional gain (V/V).
    integral_gain : float
        K_i h / 2 (V/V per sample).
    derivative_pole : float
        (2 tau - h) / (2 tau + h) (-).
    derivative_gain : float
        2 K_d / (2 tau + h) (V/V).
    sensor_gain_v_m : float
        A_s (V/m).
    amplifier_gain_a_v : float
        A_a (A/V).
    current_limit_a : float
        i_max (A).
    sample_time_s : float
        h (s).
    """

    kp: float
    integral_gain: float
    derivative_pole: float
    derivative_gain: float
    sensor_gain_v_m: float
    amplifier_gain_a_v: float
    current_limit_a: float
    sample_time_s: float

    @classmethod
    def from_parameters(cls, params: PIDParameters, sample_time_s: float) -> PIDCoefficients:
        """Tustin coefficients of ``params`` at sample time ``sample_time_s`` (s)."""
        h = float(sample_time_s)
        if not np.isfinite(h) or h <= 0.0:
            raise ValueError(f"sample_time_s must be a finite number > 0, got {sample_time_s!r}")
        tau = params.derivative_filter_time_constant_s
        return cls(
            kp=params.kp,
            integral_gain=params.ki_1_s * h / 2.0,
            derivative_pole=(2.0 * tau - h) / (2.0 * tau + h),
            derivative_gain=2.0 * params.kd_s / (2.0 * tau + h),
            sensor_gain_v_m=params.sensor_gain_v_m,
            amplifier_gain_a_v=params.amplifier_gain_a_v,
            current_limit_a=params.current_limit_a,
            sample_time_s=h,
        )


@dataclass
class PIDState:
    """Mutable controller state, arrays of shape ``(..., n_axes)``.

    Attributes
    ----------
    integral_v : ndarray
        Integral term I_k (V).
    derivative_v : ndarray
        Filtered derivative term D_k (V).
    previous_error_v : ndarray
        e_{k-1} (V).
    started : bool
        False until the first sample; the first sample sets e_{-1} = e_0 so that the
        derivative does not kick.
    """

    integral_v: np.ndarray
    derivative_v: np.ndarray
    previous_error_v: np.ndarray
    started: bool = False

    @classmethod
    def zeros(cls, shape: int | tuple[int, ...]) -> PIDState:
        """A reset state for ``shape`` axes (e.g. 6, or (n_batch, 6))."""
        return cls(np.zeros(shape), np.zeros(shape), np.zeros(shape), False)

    def copy(self) -> PIDState:
        """An independent copy (for FMU get/set state)."""
        return PIDState(
            self.integral_v.copy(),
            self.derivative_v.copy(),
            self.previous_error_v.copy(),
            self.started,
        )


def coefficient_vector(c: PIDCoefficients) -> NDArray[np.float64]:
    """The coefficients as the kernels take them (layout
    :data:`controller.pid_kernel.COEFFICIENTS`)."""
    return np.array([getattr(c, name) for name in COEFFICIENTS])


def state_matrix(state: PIDState) -> NDArray[np.float64]:
    """``[I, D, e_prev, started]`` rows (shape (4, n_axes)) for
    :func:`controller.pid_kernel.pid_sample`."""
    started = np.full(state.integral_v.shape, 1.0 if state.started else 0.0)
    return np.vstack([state.integral_v, state.derivative_v, state.previous_error_v, started])


def _values(a: np.ndarray) -> list[float]:
    """``a``'s values as Python floats, flat (the rules run fastest on those)."""
    return a.ravel().tolist()


def _store(a: np.ndarray, values: list[float]) -> None:
    """Write the flat ``values`` back into ``a`` (any shape)."""
    a[...] = np.reshape(values, a.shape)


def pid_update(
    coeffs: PIDCoefficients,
    state: PIDState,
    error_v: np.ndarray,
    out_current_a: np.ndarray,
) -> None:
    """Advance the controller one sample, in place
    (:func:`controller.pid_kernel.pid_axis` on every axis).

    Parameters
    ----------
    coeffs : PIDCoefficients
        Discrete coefficients.
    state : PIDState
        State, updated in place.
    error_v : ndarray
        Sensor-voltage error e_k = A_s (x_ref - x) (V), shape ``(..., n_axes)``.
    out_current_a : ndarray
        Receives the saturated control currents i_k (A), same shape.
    """
    c = [getattr(coeffs, name) for name in COEFFICIENTS]
    first = not state.started
    state.started = True
    integral, derivative = _values(state.integral_v), _values(state.derivative_v)
    previous, error = _values(state.previous_error_v), _values(error_v)
    out = [_pid_axis(c, integral, derivative, previous, k, e, first)
           for k, e in enumerate(error)]
    _store(state.integral_v, integral)
    _store(state.derivative_v, derivative)
    _store(state.previous_error_v, previous)
    _store(out_current_a, out)


def next_sample_law(
    coeffs: PIDCoefficients,
    state: PIDState,
    out_bias_a: np.ndarray,
    out_gain_a_m: np.ndarray,
) -> None:
    r"""The current of the next sample as an affine function of its displacement.

    With the state after the last sample, the next call of :func:`pid_update` with the
    error :math:`e = -A_s x` returns, while neither the current limit nor the
    conditional integration acts,

    .. math::

        i = b + G x, \qquad
        G = -A_s A_a (K_p + g_I + g_D), \qquad
        b = A_a \left(I + (g_I - g_D)\, e_{k-1} + a_D D\right)

    (:math:`g_I, g_D, a_D`: :class:`PIDCoefficients`; before the first sample
    :math:`e_{k-1} = e`, so :math:`G = -A_s A_a (K_p + 2 g_I)`, :math:`b = A_a I`). A
    co-simulation unit hands this law to the rotor, which can then evaluate the
    current at its own newest displacement when a master delivers the controller's
    output one step late (Jacobi). Computed by
    :func:`controller.pid_kernel.pid_axis_law` on every axis.

    Parameters
    ----------
    coeffs : PIDCoefficients
        Discrete coefficients.
    state : PIDState
        State after the last sample (not changed).
    out_bias_a : ndarray
        Receives b (A), shape ``(..., n_axes)``.
    out_gain_a_m : ndarray
        Receives G (A/m), same shape.
    """
    c = [getattr(coeffs, name) for name in COEFFICIENTS]
    integral, derivative = _values(state.integral_v), _values(state.derivative_v)
    previous = _values(state.previous_error_v)
    laws = [_pid_axis_law(c, integral, derivative, previous, k, state.started)
            for k in range(len(integral))]
    _store(out_bias_a, [bias for bias, _ in laws])
    _store(out_gain_a_m, [gain for _, gain in laws])


class DiscretePID:
    """PID controller for ``n_axes`` axes (6 for three radial AMBs).

    Parameters
    ----------
    params : PIDParameters
        Gains and limits.
    sample_time_s : float
        Sample period h (s), the co-simulation communication step.
    n_axes : int
        Number of axes controlled (default 6: x, y of AMB 1, 2, 3).

    Examples
    --------
    >>> pid = DiscretePID(PIDParameters(), 1e-4)
    >>> i = pid.step(np.zeros(6))
    """

    def __init__(self, params: PIDParameters, sample_time_s: float, n_axes: int = 6) -> None:
        self.params = params
        self.coefficients = PIDCoefficients.from_parameters(params, sample_time_s)
        self.state = PIDState.zeros(n_axes)
        self._error = np.zeros(n_axes)
        self._current = np.zeros(n_axes)

    def reset(self) -> None:
        """Return to the zero state."""
        self.state = PIDState.zeros(self._error.shape)

    def step(self, x_m: np.ndarray, x_ref_m: np.ndarray | float = 0.0) -> np.ndarray:
        """One sample: measured displacements (m) in, control currents (A) out.

        The returned array is reused by the next call; copy it to keep it.
        """
        np.subtract(x_ref_m, x_m, out=self._error)
        self._error *= self.coefficients.sensor_gain_v_m
        pid_update(self.coefficients, self.state, self._error, self._current)
        return self._current
