"""The digital six-axis AMB controller as a co-simulation unit (the Controller FMU).

Like a real AMB controller board: the six measured journal displacements in, the
six control currents out, one PID per axis (:mod:`controller.pid`: Tustin PID on the
sensor voltage, derivative filter, amplifier gain, current limit, conditional
integration). The board samples at ``sample_time``: sample ``j`` is taken at
``t0 + j T_s``; sample 0 at initialisation, then every sample instant in
``(t, t + h]`` during ``do_step(t, h)``, each with the inputs present at the
step (in a Gauss-Seidel master: the displacements at ``t + h``). The current of
the last sample is held between samples. With ``T_s = h`` (the default 2.5e-5 s,
40 kHz, the reference model's board) there is exactly one sample per step.

Each axis also has a disturbance input ``d_<axis>`` (m, default 0): the signal a
sensitivity measurement (ISO 14839-3) injects at the controller's input summing
point, where the error becomes :math:`e = -A_s (x - d)`. With d = 0 the currents are
the same to the last bit as without the input. The next-sample law the unit
publishes is that of :math:`x - d` with d held at its present value.
"""

from __future__ import annotations

import math

import numpy as np

from controller.parameters import PIDParameters
from controller.pid import (
    PIDCoefficients,
    PIDState,
    coefficient_vector,
    next_sample_law,
    pid_update,
    state_matrix,
)
from fmus.controller_unit_kernel import controller_unit_start, controller_unit_step
from fmus.ports import CoSimUnit, Port, UnitParameterError, input_, output, parameter

__all__ = ["AXES", "ControllerUnit"]

#: Axis names, in input/output order.
AXES = ("x_amb1", "y_amb1", "x_amb2", "y_amb2", "x_amb3", "y_amb3")

_DEFAULT = PIDParameters()
#: (port name, PIDParameters field, unit, description)
_GAINS = (
    ("kp", "kp", "1", "proportional gain Kp on the sensor voltage (V/V)"),
    ("ki", "ki_1_s", "1/s", "integral gain Ki"),
    ("kd", "kd_s", "s", "derivative gain Kd"),
    ("derivative_filter", "derivative_filter_time_constant_s", "s",
     "time constant of the derivative's first-order filter"),
    ("sensor_gain", "sensor_gain_v_m", "V/m", "displacement sensor gain A_s"),
    ("amplifier_gain", "amplifier_gain_a_v", "A/V", "power amplifier gain A_a"),
    ("current_limit", "current_limit_a", "A", "control current limit |i| <= i_max"),
    ("sample_time", "sample_time_s", "s", "controller sample period T_s"),
)


def _ports() -> tuple[Port, ...]:
    ports = [input_(a, "m", f"measured displacement {a[0]} at AMB {a[-1]}") for a in AXES]
    ports += [output(f"i_{a}", "A", f"control current of axis {a[0]} of AMB {a[-1]}")
              for a in AXES]
    ports += [output(f"x_sampled_{a}", "m", f"displacement {a[0]} at AMB {a[-1]} of the last "
                     "sample") for a in AXES]
    ports += [output(f"i_next0_{a}", "A", f"current of the next sample of axis {a[0]} of AMB "
                     f"{a[-1]} at zero displacement (affine law, unsaturated)") for a in AXES]
    ports += [output(f"di_next_dx_{a}", "A/m", f"slope of the next sample's current of axis "
                     f"{a[0]} of AMB {a[-1]} in its displacement") for a in AXES]
    ports.append(output("i_limit", "A", "control current limit (the law's clip)"))
    ports += [parameter(name, unit, text, getattr(_DEFAULT, field))
              for name, field, unit, text in _GAINS]
    ports.append(parameter("compiled", "1", "the compiled kernel (false: the Python reference "
                           "path, the same numbers)", True, "Boolean"))
    # appended last: the value references of the ports before are unchanged
    ports += [input_(f"d_{a}", "m", f"disturbance injected at the summing point of axis "
                     f"{a[0]} of AMB {a[-1]} (error -A_s (x - d); 0 = none)") for a in AXES]
    return tuple(ports)


class ControllerUnit(CoSimUnit):
    """Six-axis digital PID board; see the module docstring."""

    ports = _ports()

    def __init__(self) -> None:
        super().__init__()
        self._in = self.value_references(AXES)
        self._dist = self.value_references([f"d_{a}" for a in AXES])
        self._d = np.zeros(len(AXES))
        self._out = self.value_references([f"i_{a}" for a in AXES])
        self._out_sampled = self.value_references([f"x_sampled_{a}" for a in AXES])
        self._out_bias = self.value_references([f"i_next0_{a}" for a in AXES])
        self._out_gain = self.value_references([f"di_next_dx_{a}" for a in AXES])
        self._vr_limit = self.value_reference("i_limit")
        self._bias = np.zeros(len(AXES))
        self._gain = np.zeros(len(AXES))
        self._one_sample_per_step = True
        self._x = np.zeros(len(AXES))
        self._error = np.zeros(len(AXES))
        self._current = np.zeros(len(AXES))
        self.state = PIDState.zeros(len(AXES))
        self.coefficients: PIDCoefficients | None = None
        self._t0 = 0.0
        self._samples = 0
        self._compiled = True
        #: [samples taken, 1 if the law published is the next sample's] (compiled path)
        self._counter = np.zeros(2, dtype=np.int64)
        self._c = np.zeros(7)
        self._matrix = state_matrix(self.state)

    def pid_parameters(self) -> PIDParameters:
        """The PID parameters set on the unit."""
        values = {field: self.real_parameter(name) for name, field, _, _ in _GAINS}
        try:
            return PIDParameters(**values)
        except ValueError as exc:
            raise UnitParameterError(f"Controller: {exc}") from None

    def initialise(self, start_time_s: float, resources_dir: str | None) -> None:
        """Reset the PID, take sample 0 with the present inputs."""
        ts = self.real_parameter("sample_time", 0.0, exclusive=True)
        self.coefficients = PIDCoefficients.from_parameters(self.pid_parameters(), ts)
        self.state = PIDState.zeros(len(AXES))
        self._compiled = bool(self.get("compiled"))
        self._c = coefficient_vector(self.coefficients)
        self._matrix = state_matrix(self.state)
        self._t0 = float(start_time_s)
        self._samples = 0
        self._one_sample_per_step = True  # until the first step tells h
        if self._compiled:
            controller_unit_start(*self.start_arguments())
            self._samples = int(self._counter[0])
            return
        self.real[self._vr_limit] = self.coefficients.current_limit_a
        self._sample()

    def start_arguments(self) -> tuple:
        """The arguments of :func:`fmus.controller_unit_kernel.controller_unit_start`."""
        return (self.real, self._in, self._dist, self._out, self._out_sampled, self._out_bias,
                self._out_gain, self._c, self._matrix, self._counter, int(self._vr_limit))

    def step_arguments(self, time_s: float, step_s: float) -> tuple:
        """The arguments of :func:`fmus.controller_unit_kernel.controller_unit_step`."""
        assert self.coefficients is not None
        return (self.real, self._in, self._dist, self._out, self._out_sampled, self._out_bias,
                self._out_gain, self._c, self._matrix, self._counter, self._t0,
                self.coefficients.sample_time_s, float(time_s), float(step_s))

    def _sample(self) -> None:
        assert self.coefficients is not None  # the reference path
        np.take(self.real, self._in, out=self._x)
        np.take(self.real, self._dist, out=self._d)
        np.subtract(self._x, self._d, out=self._error)
        self._error *= -self.coefficients.sensor_gain_v_m
        pid_update(self.coefficients, self.state, self._error, self._current)
        self.real[self._out] = self._current
        self.real[self._out_sampled] = self._x
        self._samples += 1
        self._publish_law()

    def _publish_law(self) -> None:
        """The next sample's affine law, or the held current if no sample is due next step
        (the reference path; the compiled one: :mod:`fmus.controller_unit_kernel`)."""
        if self._one_sample_per_step:
            next_sample_law(self.coefficients, self.state, self._bias, self._gain)
            np.take(self.real, self._dist, out=self._d)
            # the law of x - d (d held), as the kernel: bias - gain d where d != 0
            np.subtract(self._bias, self._gain * self._d, out=self._bias, where=self._d != 0.0)
        else:
            np.take(self.real, self._out, out=self._bias)
            self._gain[:] = 0.0
        self.real[self._out_bias] = self._bias
        self.real[self._out_gain] = self._gain

    def do_step(self, time_s: float, step_s: float) -> None:
        """Take every sample that falls in ``(time_s, time_s + step_s]``."""
        if self.coefficients is None:
            raise RuntimeError("Controller: do_step before initialise")
        ts = self.coefficients.sample_time_s
        if self._compiled:
            self._counter[0] = self._samples
            self._counter[1] = 1 if self._one_sample_per_step else 0
            controller_unit_step(*self.step_arguments(time_s, step_s))
            self._samples = int(self._counter[0])
            self._one_sample_per_step = bool(self._counter[1])
            return
        one = math.isclose(step_s, ts, rel_tol=1e-9)
        if one != self._one_sample_per_step:
            self._one_sample_per_step = one
            self._publish_law()
        # index of the last sample instant <= t + h, tolerant to round-off in t
        last = math.floor((time_s + step_s - self._t0) / ts * (1.0 + 1e-12) + 1e-9)
        while self._samples <= last:
            self._sample()
