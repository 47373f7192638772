"""The operation signals' record and kernel against the signals written out by hand."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.cosim.master.operation_signals import (
    INJECTION_NONE,
    OPERATION_PARAMETERS,
    OperationParameterError,
    operation_parameters,
    operation_values,
)

FIELDS = dict(omega_inner_rad_s=200.0, speed_ratio=-1.5, run_up=1.0, run_up_to_rad_s=400.0,
              run_up_start_s=0.1, run_up_time_s=0.2, load_force_n=50.0, load_start_s=0.05,
              load_ramp_time_s=0.1, injection_axis=4.0, injection_amplitude_m=2e-6,
              injection_frequency_hz=300.0, injection_start_s=0.02)


def _expected(t):
    """The signals from the scenario's definitions, written out independently."""
    if t <= 0.1:
        wi = 200.0
    elif t >= 0.3:
        wi = 400.0
    else:
        wi = 200.0 + 200.0 * (t - 0.1) / 0.2
    if t < 0.05:
        ramp = 0.0
    elif t >= 0.15:
        ramp = 1.0
    else:
        ramp = (1.0 - math.cos(math.pi * (t - 0.05) / 0.1)) / 2.0
    d = np.zeros(6)
    if t >= 0.02:
        d[4] = 2e-6 * math.sin(2.0 * math.pi * 300.0 * (t - 0.02))
    return np.array([wi, -1.5 * wi, 50.0 * ramp, *d])


@pytest.mark.parametrize("t", [0.0, 0.01, 0.03, 0.07, 0.1, 0.15, 0.2, 0.3, 0.5])
def test_the_signals_follow_their_definitions(t):
    out = np.full(9, np.nan)
    operation_values(t, operation_parameters(**FIELDS), out)
    assert_allclose(out, _expected(t), rtol=1e-13, atol=1e-18)


def test_no_run_up_and_no_injection():
    fields = dict(FIELDS, run_up=0.0, injection_axis=INJECTION_NONE)
    out = np.full(9, np.nan)
    operation_values(0.25, operation_parameters(**fields), out)
    assert_allclose(out, [200.0, -300.0, 50.0, 0, 0, 0, 0, 0, 0], rtol=1e-15, atol=0)


def test_the_record_is_built_by_name_in_its_order():
    p = operation_parameters(**{name: float(k) for k, name in enumerate(OPERATION_PARAMETERS)})
    assert_allclose(p, np.arange(len(OPERATION_PARAMETERS)), rtol=0, atol=0)
    assert len(OPERATION_PARAMETERS) == 13


def test_a_missing_or_unknown_field_is_named():
    fields = dict(FIELDS)
    del fields["load_ramp_time_s"]
    with pytest.raises(OperationParameterError, match="missing load_ramp_time_s; unknown -"):
        operation_parameters(**fields)
    with pytest.raises(OperationParameterError, match="unknown load_ramp_s"):
        operation_parameters(**FIELDS, load_ramp_s=0.1)
