"""The record written as CSV in chunks (the same values as one in-memory write, memory of
a chunk) and as a binary .npz (the whole record)."""

from __future__ import annotations

import csv
import io
import tracemalloc

import numpy as np
from numpy.testing import assert_array_equal

from scenarios.cosim.master.recorder import CSV_CHUNK_ROWS, TimeSeries


def _series(rows: int, channels: int = 59) -> TimeSeries:
    rng = np.random.default_rng(7)
    t = np.arange(rows) * 1e-4
    values = rng.standard_normal((rows, channels)) * np.logspace(-6, 3, channels)
    values[5, 0] = -0.0
    values[6, -1] = 1e-300
    return TimeSeries(t, tuple(f"u.v{k}" for k in range(channels)), values,
                      tuple("m" for _ in range(channels)))


def _in_memory_csv(series: TimeSeries) -> str:
    """The former writer: one block of every row, written at once."""
    buffer = io.StringIO(newline="")
    writer = csv.writer(buffer)
    writer.writerow(["t (s)"] + [f"{n} ({u})" for n, u in zip(series.names, series.units,
                                                              strict=True)])
    writer.writerows(np.column_stack([series.t_s, series.values]).tolist())
    return buffer.getvalue()


def test_the_streamed_csv_is_the_in_memory_one_byte_for_byte(tmp_path):
    series = _series(3 * CSV_CHUNK_ROWS + 17)  # chunks and a partial one
    path = tmp_path / "timeseries.csv"
    assert series.write_csv(path, chunk_rows=CSV_CHUNK_ROWS) == series.t_s.size
    with path.open(newline="") as fh:
        assert fh.read() == _in_memory_csv(series)
    read = np.loadtxt(path, delimiter=",", skiprows=1)
    assert_array_equal(read[:, 0], series.t_s)  # repr: every value reads back exactly
    assert_array_equal(read[:, 1:], series.values)


def test_every_kth_row_is_written_from_the_first(tmp_path):
    series = _series(1001, channels=3)
    path = tmp_path / "every.csv"
    assert series.write_csv(path, every=7, chunk_rows=10) == 143
    read = np.loadtxt(path, delimiter=",", skiprows=1)
    assert_array_equal(read[:, 0], series.t_s[::7])
    assert_array_equal(read[:, 1:], series.values[::7])


def test_the_csv_writer_needs_the_memory_of_a_chunk_not_of_the_record(tmp_path):
    series = _series(10_000, channels=59)  # 4.7 MB of values
    record_bytes = series.values.nbytes + series.t_s.nbytes
    tracemalloc.start()
    try:
        series.write_csv(tmp_path / "big.csv", chunk_rows=256)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # one chunk of 256 rows as Python floats: about 0.5 MB; the in-memory write held
    # every row as Python floats, 4 times the record
    assert peak < record_bytes / 5, (peak, record_bytes)


def test_the_npz_holds_the_whole_record(tmp_path):
    series = _series(5000, channels=4)
    series.write_npz(tmp_path / "timeseries.npz")
    with np.load(tmp_path / "timeseries.npz") as data:  # no pickle needed
        assert_array_equal(data["t_s"], series.t_s)
        assert_array_equal(data["values"], series.values)
        assert tuple(data["names"]) == series.names
        assert tuple(data["units"]) == series.units
