"""Min/max decimation of a figure's trace: bounded points, the peaks exact."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from scenarios.analysis.trace_decimation import minmax_decimate, tail


@pytest.mark.parametrize("n", [4001, 10_007, 1_350_001])
def test_the_decimated_trace_keeps_the_extremes_exactly(n):
    rng = np.random.default_rng(n)
    t = np.arange(n) * 1e-4
    y = 1e-5 * np.sin(2 * np.pi * 31.8 * t) + 1e-7 * rng.standard_normal(n)
    spikes = rng.integers(0, n, 5)
    y[spikes[:3]] = 1e-3 * np.array([1.0, -2.0, 0.5])  # isolated one-sample peaks
    td, yd = minmax_decimate(t, y, 4000)
    assert td.size <= 4000
    assert yd.max() == y.max() and yd.min() == y.min()  # exact, no tolerance
    assert td[0] == t[0] and td[-1] == t[-1]
    assert np.all(np.diff(td) > 0)  # in time order, no sample twice
    for k in spikes[:3]:  # every spike is drawn, at its time
        assert t[k] in td
    # each kept point is a sample of the trace, unchanged
    index = np.round(td / 1e-4).astype(int)
    assert_array_equal(yd, y[index])


def test_the_envelope_of_every_bucket_is_kept():
    n, points = 100_000, 1000
    y = np.random.default_rng(3).standard_normal(n)
    _, yd = minmax_decimate(np.arange(n, dtype=float), y, points)
    size = -(-n // ((points - 2) // 2))
    for start in range(0, n, size):  # every bucket's min and max are among the kept
        block = y[start:start + size]
        assert block.max() in yd and block.min() in yd


def test_a_short_trace_or_no_limit_is_drawn_whole():
    t, y = np.arange(10.0), np.arange(10.0) ** 2
    for limit in (10, None):
        td, yd = minmax_decimate(t, y, limit)
        assert_array_equal(td, t)
        assert_array_equal(yd, y)


def test_a_nan_sample_stays_visible_as_an_extreme():
    y = np.zeros(50_000)
    y[12_345] = np.nan
    _, yd = minmax_decimate(np.arange(y.size, dtype=float), y, 100)
    assert np.isnan(yd).sum() >= 1


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="max_points must be >= 4, got 3"):
        minmax_decimate(np.arange(10.0), np.arange(10.0), 3)
    with pytest.raises(ValueError, match="1-D of one length"):
        minmax_decimate(np.arange(10.0), np.arange(9.0), 4)


def test_tail_keeps_the_last_samples():
    assert tail(10, 4) == slice(6, 10)
    assert tail(3, 4) == slice(0, 3)
    assert tail(10, None) == slice(0, 10)
