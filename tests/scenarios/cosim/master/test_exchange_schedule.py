"""The exchange schedule: what Gauss-Seidel and Jacobi mean, as the executors read it."""

import numpy as np
import pytest

from scenarios.cosim.master.exchange_schedule import (
    DO_STEP,
    GET_OUTPUTS,
    SET_INPUTS,
    STOP_IF_NOT_FINITE,
    exchange_schedule,
)


def test_gauss_seidel_steps_unit_by_unit_and_stops_on_a_non_finite_output():
    rows = exchange_schedule(3, "gauss-seidel").tolist()
    assert rows == [[op, u] for u in range(3)
                    for op in (SET_INPUTS, DO_STEP, GET_OUTPUTS, STOP_IF_NOT_FINITE)]


def test_jacobi_sets_every_input_before_any_step_and_reads_after_all():
    rows = exchange_schedule(3, "jacobi").tolist()
    assert rows == ([[SET_INPUTS, u] for u in range(3)] + [[DO_STEP, u] for u in range(3)]
                    + [[GET_OUTPUTS, u] for u in range(3)])


def test_the_schedule_is_the_c_exchanges_int32_rows():
    s = exchange_schedule(5, "jacobi")
    assert s.dtype == np.int32 and s.shape == (15, 2) and s.flags.c_contiguous
    assert exchange_schedule(0, "gauss-seidel").shape == (0, 2)


def test_an_unknown_coupling_is_named():
    with pytest.raises(ValueError, match="simulation.coupling: expected .* got 'seidel'"):
        exchange_schedule(2, "seidel")
