"""The operation signals as one compiled function of time, and the record of its parameters.

The master's pseudo unit ``operation`` outputs the signals of
:data:`~scenarios.cosim.system.description.OPERATION_SIGNALS`: the inner speed with an
optional linear run-up, the outer speed at a fixed ratio, the disk load switched on by
the half-cosine ramp of :func:`rotor_fe.loads.half_cosine_ramp` (that function, compiled:
the ramp is defined once), and the sine of a sensitivity test on one controller axis.
:func:`operation_values` evaluates them; both master loops call it (the generic one
through the signal source, the native loop inside its compiled loop).

Its parameters are one float vector, the record :data:`OPERATION_PARAMETERS` (field names
in order; :func:`operation_parameters` builds it by name, the kernel reads it through the
index constants below), so the builder and the reader share one layout.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from rotor_fe.loads import half_cosine_ramp

__all__ = ["INJECTION_NONE", "OPERATION_PARAMETERS", "OperationParameterError",
           "operation_parameters", "operation_values"]

#: The fields of the parameter vector, in order (units: rad/s, -, flag, s, N, Hz, m).
OPERATION_PARAMETERS = (
    "omega_inner_rad_s",        # inner speed (rad/s): constant, or before the run-up
    "speed_ratio",              # omega_outer / omega_inner (-)
    "run_up",                   # 1.0: a linear run-up, 0.0: constant speed
    "run_up_to_rad_s",          # the run-up's end speed (rad/s)
    "run_up_start_s",           # its start (s)
    "run_up_time_s",            # its duration (s)
    "load_force_n",             # the disk load once ramped up (N)
    "load_start_s",             # the ramp's start (s)
    "load_ramp_time_s",         # its duration (s; 0 = a step)
    "injection_axis",           # the injected axis, 0-5 (d_x_amb1 ... d_y_amb3), or -1
    "injection_amplitude_m",    # the sine's amplitude (m)
    "injection_frequency_hz",   # its frequency (Hz)
    "injection_start_s",        # its start (s)
)
(OMEGA_INNER, SPEED_RATIO, RUN_UP, RUN_UP_TO, RUN_UP_START, RUN_UP_TIME, LOAD_FORCE,
 LOAD_START, LOAD_RAMP_TIME, INJECTION_AXIS, INJECTION_AMPLITUDE, INJECTION_FREQUENCY,
 INJECTION_START) = range(len(OPERATION_PARAMETERS))
#: ``injection_axis`` of no injection.
INJECTION_NONE = -1.0

_ramp = njit(cache=True)(half_cosine_ramp)


class OperationParameterError(ValueError):
    """The operation parameters miss a field or name one that is not a field."""


def operation_parameters(**fields: float) -> NDArray[np.float64]:
    """The parameter vector of :func:`operation_values` from every field by name.

    Raises
    ------
    OperationParameterError
        A field of :data:`OPERATION_PARAMETERS` is missing, or an unknown one given.
    """
    missing = [name for name in OPERATION_PARAMETERS if name not in fields]
    unknown = sorted(set(fields) - set(OPERATION_PARAMETERS))
    if missing or unknown:
        raise OperationParameterError(
            f"operation parameters: missing {', '.join(missing) or '-'}; unknown "
            f"{', '.join(unknown) or '-'}; expected the fields {', '.join(OPERATION_PARAMETERS)}")
    return np.array([float(fields[name]) for name in OPERATION_PARAMETERS])


@njit(cache=True)
def operation_values(t: float, p: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """omega_inner, omega_outer (rad/s), load_force (N), d_x_amb1 ... d_y_amb3 (m) at t (s)
    into ``out`` (the order of ``OPERATION_SIGNALS``); ``p``: the record
    :data:`OPERATION_PARAMETERS` (:func:`operation_parameters`).
    """
    w0, ta, tr = p[OMEGA_INNER], p[RUN_UP_START], p[RUN_UP_TIME]
    if p[RUN_UP] == 0.0 or t <= ta:
        wi = w0
    elif t >= ta + tr:
        wi = p[RUN_UP_TO]
    else:
        wi = w0 + (p[RUN_UP_TO] - w0) * (t - ta) / tr
    out[0] = wi
    out[1] = p[SPEED_RATIO] * wi
    out[2] = p[LOAD_FORCE] * _ramp(t, p[LOAD_START], p[LOAD_RAMP_TIME])
    for m in range(3, out.size):
        out[m] = 0.0
    axis, t_inj = int(p[INJECTION_AXIS]), p[INJECTION_START]
    if axis >= 0 and t >= t_inj:
        out[3 + axis] = p[INJECTION_AMPLITUDE] * math.sin(
            2.0 * math.pi * p[INJECTION_FREQUENCY] * (t - t_inj))
