"""The time series of a long record in bounded size, no half-written file, the
post-processing's log, and the stop request's abort of a post-processing."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from scenarios.cosim.master.recorder import TimeSeries
from scenarios.runs.interruption import PostProcessingAborted, StopRequest
from scenarios.runs.post_processing import PostProcessingLog, csv_every, write_timeseries


def _series(rows: int) -> TimeSeries:
    t = np.arange(rows) * 1e-4
    values = np.column_stack([np.sin(t), np.cos(t)])
    return TimeSeries(t, ("rotor.x_disk1", "rotor.y_disk1"), values, ("m", "m"))


def test_the_csv_stride_keeps_the_rows_within_the_limit():
    assert csv_every(100, 100) == 1
    assert csv_every(101, 100) == 2
    assert csv_every(1_350_001, 100_000) == 14
    for rows in (1, 99, 100_001, 1_350_001):
        assert len(range(0, rows, csv_every(rows, 100))) <= 100
    with pytest.raises(ValueError, match="limit must be >= 1 row, got 0"):
        csv_every(10, 0)


def test_a_long_record_is_whole_in_the_npz_and_strided_in_the_csv(tmp_path):
    series = _series(1001)
    entry = write_timeseries(series, tmp_path, limit=100)
    assert entry == {"rows": 1001, "npz": "timeseries.npz", "csv": "timeseries.csv",
                     "csv_rows": 91, "csv_every": 11}
    read = np.loadtxt(tmp_path / "timeseries.csv", delimiter=",", skiprows=1)
    assert_array_equal(read[:, 0], series.t_s[::11])
    with np.load(tmp_path / "timeseries.npz") as data:
        assert_array_equal(data["values"], series.values)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["timeseries.csv", "timeseries.npz"]


def test_an_abort_while_writing_leaves_no_partial_file(tmp_path, monkeypatch):
    def aborted(self, path, every=1, chunk_rows=1):
        path.write_text("t (s),x\n0.0,")  # half a file
        raise PostProcessingAborted(signal.SIGINT)

    monkeypatch.setattr(TimeSeries, "write_csv", aborted)
    with pytest.raises(PostProcessingAborted):
        write_timeseries(_series(10), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["timeseries.npz"]


def test_the_log_says_what_was_done_and_what_is_missing(tmp_path):
    summary: dict = {"figures": []}
    log = PostProcessingLog(summary, ["analysis", "timeseries", "figures"])
    assert summary["post_processing"]["state"] == "running"
    log.finished("analysis")
    (tmp_path / "orbits.png").write_bytes(b"png")
    (tmp_path / "timeseries.csv.partial").write_text("half")
    (tmp_path / "summary.json").write_text("{}")
    log.aborted("SIGTERM", tmp_path)
    post = summary["post_processing"]
    assert post["state"] == "aborted" and post["aborted_by"] == "SIGTERM"
    assert post["done"] == ["analysis"]
    assert post["missing"] == ["timeseries", "figures"]
    assert post["written"] == ["orbits.png"]
    assert summary["figures"] == ["orbits.png"]
    assert summary["postprocessing_s"] == post["wall_time_s"] >= 0.0


def test_a_signal_during_post_processing_raises_the_abort_at_once():
    stop = StopRequest()
    reached = []
    with stop.handling_signals():
        with pytest.raises(PostProcessingAborted) as caught:
            with stop.aborting_post_processing(since=0):
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(1000):  # the handler runs between two operations
                    reached.append(1)
        assert caught.value.signal_name == "SIGTERM"
        os.kill(os.getpid(), signal.SIGINT)  # after the block: a request, no raise
    assert len(reached) < 1000
    assert stop.signum == signal.SIGTERM and stop.received == [signal.SIGTERM, signal.SIGINT]
    assert stop.exit_status == 143


def test_a_signal_between_the_run_and_the_post_processing_aborts_it_on_entry():
    stop = StopRequest()
    with stop.handling_signals():
        os.kill(os.getpid(), signal.SIGINT)  # stops the run
        since = len(stop.received)
        os.kill(os.getpid(), signal.SIGINT)  # the second, before the post-processing
        with pytest.raises(PostProcessingAborted), stop.aborting_post_processing(since):
            pytest.fail("the block must not run")
    with stop.aborting_post_processing(len(stop.received)):
        pass  # no new signal: runs
