"""The Controller unit's initialisation and communication step as compiled calls.

:func:`controller_unit_start` and :func:`controller_unit_step` do what
:meth:`fmus.controller_unit.ControllerUnit.initialise` and ``do_step`` do on the
compiled path — sample 0, every sample of a step (:func:`controller.pid_kernel.pid_samples`),
the next-sample law or the held current — reading and writing the unit's value array
by index. ``counters`` holds ``[samples taken, 1 if the law published is the next
sample's else 0]``. The DualRotor, AMB and Controller units and the standalone FMUs
run these same kernels.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from controller.pid_kernel import next_sample_law_into, pid_sample, pid_samples
from kernels.compiled_kernel import kernel

__all__ = ["controller_unit_start", "controller_unit_step"]

_LIMIT = 6  # controller.pid_kernel.coefficient_vector: the current limit (A)


@kernel
def controller_unit_start(values: NDArray[np.float64], inputs: NDArray[np.intp],
                          disturbances: NDArray[np.intp], currents: NDArray[np.intp],
                          sampled: NDArray[np.intp], law_bias: NDArray[np.intp],
                          law_gain: NDArray[np.intp], c: NDArray[np.float64],
                          state: NDArray[np.float64], counters: NDArray[np.int64],
                          limit_vr: int) -> None:
    """Reset the PID state and take sample 0 with the present inputs; the current limit
    (A) into ``values[limit_vr]``; the next sample's law published."""
    state[:, :] = 0.0
    values[limit_vr] = c[_LIMIT]
    pid_sample(values, inputs, disturbances, currents, sampled, law_bias, law_gain, c, state,
               True)
    counters[0] = 1
    counters[1] = 1


@kernel
def controller_unit_step(values: NDArray[np.float64], inputs: NDArray[np.intp],
                         disturbances: NDArray[np.intp], currents: NDArray[np.intp],
                         sampled: NDArray[np.intp], law_bias: NDArray[np.intp],
                         law_gain: NDArray[np.intp], c: NDArray[np.float64],
                         state: NDArray[np.float64], counters: NDArray[np.int64], t0: float,
                         sample_time: float, time_s: float, step_s: float) -> None:
    """Every sample over ``(time_s, time_s + step_s]`` (s) for a board whose sample j is
    at ``t0 + j sample_time``; when whether one sample falls in each step changed
    without a sample being taken, the law is published again (the next sample's, or
    the held current with slope 0)."""
    before = counters[0]
    one = pid_samples(values, inputs, disturbances, currents, sampled, law_bias, law_gain, c,
                      state, counters, t0, sample_time, time_s, step_s)
    flag = 1 if one else 0
    if flag != counters[1]:
        counters[1] = flag
        if counters[0] == before:
            for k in range(inputs.size):
                if one:
                    next_sample_law_into(values, k, values[disturbances[k]], c, state,
                                         law_bias, law_gain)
                else:
                    values[law_bias[k]] = values[currents[k]]
                    values[law_gain[k]] = 0.0
