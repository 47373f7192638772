"""The master's recorder: preallocated time series of named channels.

A run records every ``record_every``-th communication step into one preallocated
array, so recording allocates nothing per step. Channels are named
``"<unit>.<variable>"`` (e.g. ``"rotor.x_disk1"``, ``"amb1.fx"``,
``"controller.i_y_amb1"``); times are ``t0 + k h`` from the integer step counter.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["CSV_CHUNK_ROWS", "INITIAL_ROWS", "RECORD_LIMIT_BYTES", "RecordTooLargeError",
           "Recorder", "TimeSeries"]

#: Rows :meth:`TimeSeries.write_csv` formats at once.
CSV_CHUNK_ROWS = 4096


@dataclass(frozen=True)
class TimeSeries:
    """Recorded history of a run.

    Attributes
    ----------
    t_s : ndarray (n,)
        Sample times (s).
    names : tuple of str
        Channel names ``"<unit>.<variable>"``.
    values : ndarray (n, n_channels)
        Samples, SI units (the unit of each channel is in :attr:`units`).
    units : tuple of str
        SI unit of each channel (``"m"``, ``"N"``, ``"A"``, ``"T"``, ``"rad"`` ...).
    """

    t_s: np.ndarray
    names: tuple[str, ...]
    values: np.ndarray
    units: tuple[str, ...]

    def __post_init__(self) -> None:
        if self.values.shape != (self.t_s.size, len(self.names)):
            raise ValueError(
                f"values must have shape ({self.t_s.size}, {len(self.names)}), "
                f"got {self.values.shape}"
            )
        if len(self.units) != len(self.names):
            raise ValueError("units must name one unit per channel")

    def channel(self, name: str) -> np.ndarray:
        """Samples of one channel (a view)."""
        try:
            k = self.names.index(name)
        except ValueError:
            raise KeyError(f"no channel {name!r}; recorded: {', '.join(self.names)}") from None
        return self.values[:, k]

    def has(self, name: str) -> bool:
        """True when the channel was recorded."""
        return name in self.names

    def write_csv(self, path: str | Path, every: int = 1,
                  chunk_rows: int = CSV_CHUNK_ROWS) -> int:
        """Write ``t_s`` and every channel, header ``name (unit)``, full precision
        (``repr``: each value reads back exactly), streamed in chunks of rows.

        Parameters
        ----------
        path : str or Path
            The CSV file.
        every : int
            Write every ``every``-th row (the first, then each ``every``-th), >= 1.
        chunk_rows : int
            Rows formatted at once: the writer's memory is that of one chunk (a few
            MB), not of the record, and a signal handler runs between two chunks.

        Returns
        -------
        int
            The rows written (the header apart).
        """
        if every < 1 or chunk_rows < 1:
            raise ValueError(f"every and chunk_rows must be >= 1, got {every!r}, {chunk_rows!r}")
        n = self.t_s.size
        with Path(path).open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["t (s)"] + [f"{c} ({u})" for c, u in zip(self.names, self.units,
                                                                      strict=True)])
            step = chunk_rows * every
            for start in range(0, n, step):
                rows = slice(start, min(start + step, n), every)
                block = np.column_stack([self.t_s[rows], self.values[rows]])
                writer.writerows(block.tolist())
        return len(range(0, n, every))

    def write_npz(self, path: str | Path) -> None:
        """Write the whole record, binary and uncompressed (``numpy.load``: arrays
        ``t_s`` (n,), ``values`` (n, channels), ``names``, ``units``); numpy writes the
        arrays in chunks of 16 MiB."""
        with Path(path).open("wb") as fh:
            np.savez(fh, t_s=self.t_s, values=self.values, names=np.array(self.names),
                     units=np.array(self.units))
#: Rows the buffers start with (they double when full).
INITIAL_ROWS = 8192
#: Largest record a run may keep in memory (bytes): 4 GiB.
RECORD_LIMIT_BYTES = 4 * 2**30


class RecordTooLargeError(ValueError):
    """A run whose record would not fit the memory limit (refused before it starts)."""


class Recorder:
    """Fills a :class:`TimeSeries` row by row.

    Memory grows with what was recorded: the buffers start at :data:`INITIAL_ROWS` rows
    and double when full (:meth:`reserve`), never beyond ``capacity``; a capacity whose
    record would exceed :data:`RECORD_LIMIT_BYTES` is refused at once.

    Parameters
    ----------
    names, units : sequence of str
        Channel names and SI units.
    capacity : int
        Maximum number of rows.
    """

    def __init__(self, names: Sequence[str], units: Sequence[str], capacity: int) -> None:
        self.names = tuple(names)
        self.units = tuple(units)
        need = 8 * capacity * (len(self.names) + 1)
        if need > RECORD_LIMIT_BYTES:
            raise RecordTooLargeError(
                f"the record of {capacity} points x {len(self.names)} channels needs "
                f"{need / 2**30:.1f} GiB, more than the {RECORD_LIMIT_BYTES / 2**30:.0f} GiB "
                "limit; raise simulation.output_interval_s, shorten stop_time_s, or exclude "
                "channels ([recording] exclude in the system description)")
        self.capacity = int(capacity)
        first = min(self.capacity, INITIAL_ROWS)
        self._t = np.empty(first)
        self._values = np.empty((first, len(self.names)))
        self.rows = 0

    def reserve(self, rows: int) -> None:
        """Room for ``rows`` rows in all (doubling; at most :attr:`capacity`). The
        arrays of :meth:`buffers` are new ones after a growth."""
        if rows <= self._t.size:
            return
        if rows > self.capacity:
            raise ValueError(f"Recorder: {rows} rows asked for, capacity {self.capacity}")
        size = min(self.capacity, max(rows, 2 * self._t.size))
        t, values = np.empty(size), np.empty((size, len(self.names)))
        t[:self.rows] = self._t[:self.rows]
        values[:self.rows] = self._values[:self.rows]
        self._t, self._values = t, values

    @property
    def row_buffer(self) -> np.ndarray:
        """The next row to fill (a view); call :meth:`commit` after filling it."""
        self.reserve(self.rows + 1)
        return self._values[self.rows]

    def commit(self, t_s: float) -> None:
        """Keep the row filled through :attr:`row_buffer` at time ``t_s``."""
        self._t[self.rows] = t_s
        self.rows += 1

    def buffers(self) -> tuple[np.ndarray, np.ndarray]:
        """The time (s) and value arrays rows are written into (a compiled loop fills
        them directly, then sets :attr:`rows`; :meth:`reserve` first)."""
        return self._t, self._values

    @property
    def full(self) -> bool:
        """True when no row is left."""
        return self.rows >= self.capacity

    def series(self) -> TimeSeries:
        """The rows recorded so far (copies)."""
        n = self.rows
        return TimeSeries(self._t[:n].copy(), self.names, self._values[:n].copy(), self.units)
