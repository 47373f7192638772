"""The recorder grows with what was recorded (issue 12): no whole-run preallocation."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.cosim.master.recorder import INITIAL_ROWS, Recorder, RecordTooLargeError


def test_the_buffers_start_small_and_double_keeping_every_row():
    rec = Recorder(["a", "b"], ["m", "N"], capacity=10 * INITIAL_ROWS)
    assert rec.buffers()[0].size == INITIAL_ROWS
    n = 3 * INITIAL_ROWS + 5
    for k in range(n):
        rec.row_buffer[:] = (k, -k)
        rec.commit(k * 1e-4)
    t, values = rec.buffers()
    assert t.size == 4 * INITIAL_ROWS  # doubled twice
    series = rec.series()
    assert_allclose(series.t_s, np.arange(n) * 1e-4, rtol=0, atol=0)
    assert_allclose(series.values[:, 0], np.arange(n), rtol=0, atol=0)
    assert_allclose(series.values[:, 1], -np.arange(n), rtol=0, atol=0)


def test_reserve_never_goes_beyond_the_capacity():
    rec = Recorder(["a"], ["m"], capacity=INITIAL_ROWS + 3)
    rec.reserve(INITIAL_ROWS + 1)
    assert rec.buffers()[0].size == INITIAL_ROWS + 3
    with pytest.raises(ValueError, match="capacity"):
        rec.reserve(INITIAL_ROWS + 4)


def test_a_record_beyond_the_limit_is_refused_with_its_size():
    with pytest.raises(RecordTooLargeError, match=r"needs 4470\.3 GiB, more than the 4 GiB"):
        Recorder(["c"] * 59, ["1"] * 59, capacity=10_000_000_001)
