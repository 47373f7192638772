"""The supervision kernel on hand-made buses: each rule, its order, the saturation clock."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.cosim.master.supervision import (
    GO_ON,
    NON_FINITE,
    SATURATED,
    TOUCHDOWN,
    journal_beyond_clearance,
    supervise,
)

JOURNALS = np.array([[0, 1], [2, 3]], dtype=np.intp)
CURRENTS = np.array([[4, 5], [6, 7]], dtype=np.intp)
CLEARANCE, LIMIT, HOLD = 2e-4, 3.0 * (1.0 - 1e-9), 0.25  # times exact in binary


def _judge(bus, since, t):
    return supervise(bus, 8, JOURNALS, CURRENTS, CLEARANCE, LIMIT, HOLD, since, t)


def test_a_quiet_bus_goes_on_and_resets_no_clock():
    since = np.full(2, math.nan)
    assert _judge(np.zeros(10), since, 0.1) == (GO_ON, -1)
    assert np.isnan(since).all()


@pytest.mark.parametrize("value", [math.nan, math.inf, 1e200])  # 1e200 squared overflows
def test_a_non_finite_output_comes_first(value):
    bus = np.zeros(10)
    bus[2] = 1.0  # journal 2 beyond the clearance too
    bus[7] = value
    assert _judge(bus, np.full(2, math.nan), 0.1) == (NON_FINITE, -1)


def test_values_past_the_row_are_not_judged():
    bus = np.zeros(10)
    bus[9] = math.nan  # an input, not an output
    assert _judge(bus, np.full(2, math.nan), 0.1) == (GO_ON, -1)


def test_touchdown_names_the_first_journal_beyond_the_clearance():
    bus = np.zeros(10)
    bus[2], bus[3] = 1.5e-4, 1.5e-4  # r = 2.12e-4 m > 2e-4 m
    assert _judge(bus, np.full(2, math.nan), 0.1) == (TOUCHDOWN, 1)
    assert journal_beyond_clearance(bus, JOURNALS, CLEARANCE) == 1
    bus[2], bus[3] = 1.4e-4, 1.4e-4  # r = 1.98e-4 m
    assert journal_beyond_clearance(bus, JOURNALS, CLEARANCE) == -1


def test_the_saturation_clock_starts_holds_and_resets():
    bus, since = np.zeros(10), np.full(2, math.nan)
    bus[7] = -3.0  # bearing 2, i_y at its limit
    assert _judge(bus, since, 0.5) == (GO_ON, -1)
    assert_allclose(since[1], 0.5, rtol=0)
    assert np.isnan(since[0])
    assert _judge(bus, since, 0.625) == (GO_ON, -1)  # held 0.125 s < 0.25 s
    assert _judge(bus, since, 0.75) == (SATURATED, 1)  # held 0.25 s
    assert_allclose(since[1], 0.5, rtol=0)  # the clock is kept
    bus[7] = 2.9
    assert _judge(bus, since, 0.875) == (GO_ON, -1)
    assert np.isnan(since[1])
