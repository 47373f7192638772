"""After a run's summary: its time series, bounded, and the state of its post-processing.

A long record is written in bounded time and memory (:func:`write_timeseries`):

- ``timeseries.npz``: the whole record, binary (``numpy.load``; arrays ``t_s``,
  ``values``, ``names``, ``units``), written in chunks at disk speed;
- ``timeseries.csv``: the same channels as text, every row up to :data:`CSV_ROW_LIMIT`
  rows; a longer record is written with every k-th row (k the smallest that keeps it
  within the limit, named in the summary's ``timeseries``), streamed in chunks.

Each file is written under a ``.partial`` name and renamed when complete, so an aborted
post-processing leaves no half-written file. :class:`PostProcessingLog` keeps the
summary's ``post_processing`` entry: ``state`` (``running``, ``done`` or ``aborted``),
the steps ``done`` and ``missing``, the files ``written``, ``aborted_by`` (the signal)
and ``wall_time_s``.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from scenarios.cosim.master.recorder import TimeSeries

__all__ = ["CSV_ROW_LIMIT", "PostProcessingLog", "csv_every", "write_timeseries"]

#: Rows of ``timeseries.csv`` at most (a 10 s record at the default 10 kHz; about
#: 6 s of formatting on a 2020s laptop core); the full record is in ``timeseries.npz``.
CSV_ROW_LIMIT = 100_000


def csv_every(rows: int, limit: int = CSV_ROW_LIMIT) -> int:
    """The row stride k that keeps ``rows`` rows within ``limit`` (1 if they fit)."""
    if limit < 1:
        raise ValueError(f"limit must be >= 1 row, got {limit!r}")
    return max(1, -(-int(rows) // limit))


@contextlib.contextmanager
def _written_whole(path: Path) -> Iterator[Path]:
    """Write to ``path.partial``, renamed to ``path`` when the block ends normally; removed
    when it raises (a signal's abort included)."""
    partial = path.with_name(path.name + ".partial")
    try:
        yield partial
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    partial.replace(path)


def write_timeseries(series: TimeSeries, folder: Path, limit: int = CSV_ROW_LIMIT
                     ) -> dict[str, Any]:
    """``timeseries.npz`` (all rows) and ``timeseries.csv`` (every k-th row beyond
    ``limit``) into ``folder``.

    Returns
    -------
    dict
        The summary's ``timeseries``: ``rows`` of the record, ``npz``, ``csv``,
        ``csv_rows`` and ``csv_every`` (k).
    """
    every = csv_every(series.t_s.size, limit)
    with _written_whole(folder / "timeseries.npz") as path:
        series.write_npz(path)
    with _written_whole(folder / "timeseries.csv") as path:
        csv_rows = series.write_csv(path, every=every)
    return {"rows": int(series.t_s.size), "npz": "timeseries.npz", "csv": "timeseries.csv",
            "csv_rows": csv_rows, "csv_every": every}


class PostProcessingLog:
    """The ``post_processing`` entry of a run's summary, kept as the steps go.

    Parameters
    ----------
    summary : dict
        The run's summary (its ``post_processing`` entry is set here).
    steps : sequence of str
        The steps to come, in order (e.g. ``analysis``, ``timeseries``, ``figures``).
    """

    def __init__(self, summary: dict[str, Any], steps: Sequence[str]) -> None:
        self._summary = summary
        self._t0 = time.perf_counter()
        self.entry: dict[str, Any] = {"state": "running", "done": [], "missing": list(steps),
                                      "written": [], "aborted_by": None, "wall_time_s": 0.0}
        summary["post_processing"] = self.entry

    def finished(self, step: str) -> None:
        """``step`` is done."""
        self.entry["done"].append(step)
        if step in self.entry["missing"]:
            self.entry["missing"].remove(step)
        self._clock()

    def complete(self, folder: Path) -> None:
        """Every step is done."""
        self.entry["state"] = "done"
        self._close(folder)

    def aborted(self, signal_name: str, folder: Path) -> None:
        """A signal stopped the post-processing: what was written is listed, the rest is
        ``missing``."""
        self.entry["state"] = "aborted"
        self.entry["aborted_by"] = signal_name
        self._close(folder)
        self._summary["figures"] = [f for f in self.entry["written"] if f.endswith(".png")]

    def _close(self, folder: Path) -> None:
        self.entry["written"] = sorted(
            p.name for p in folder.iterdir()
            if p.is_file() and p.name != "summary.json" and not p.name.endswith(".partial"))
        self._clock()

    def _clock(self) -> None:
        self.entry["wall_time_s"] = time.perf_counter() - self._t0
        self._summary["postprocessing_s"] = self.entry["wall_time_s"]
