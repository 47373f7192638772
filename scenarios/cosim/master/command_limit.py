"""The current limit of commands from an external controller, applied by the master.

The limit lives with the controller: the scenario's ``controller.current_limit_a``
(the master's :attr:`~scenarios.cosim.master.records.MasterSettings.current_limit_a`),
the clip of the project's PID (``controller.pid``). The project's own controller
clips its commands itself. An external controller (a vendor FMU, a controller over
UDP) may send any number; the master clips its current outputs on the bus to
``[-limit, limit]`` as they are read, before any unit takes them, so the AMBs, the
rotor's interface law and the record see the command as the limit allows, and counts
each clipped command per output: the run's summary names the unit and its source
(``clamped_commands``). A finite command of any size is clipped (1e300 A is 3 A, no
overflow); a NaN or infinite command is left for the supervision, which ends the run
``diverged`` naming the output and its unit (A).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["CommandLimit"]


class CommandLimit:
    """Clip and count an external controller's current commands on the master's bus.

    Parameters
    ----------
    unit : str
        The controller unit's name (``"controller"``).
    source : str
        What stands behind it, for people (``"UDP 127.0.0.1:50001"``, an FMU's path).
    names : list of str
        The clipped outputs' names (``"i_x_amb1"`` ...).
    columns : ndarray of intp
        Their bus columns.
    limit_a : float
        The limit (A), > 0.
    """

    def __init__(self, unit: str, source: str, names: list[str],
                 columns: NDArray[np.intp], limit_a: float) -> None:
        if not (math.isfinite(limit_a) and limit_a > 0.0):
            raise ValueError(f"current_limit_a must be a finite current > 0 A, got {limit_a!r}")
        self.unit, self.source, self.names = unit, source, list(names)
        self.columns = np.asarray(columns, dtype=np.intp)
        self.limit_a = float(limit_a)
        self.counts = np.zeros(self.columns.size, dtype=np.int64)
        self.largest_a = np.zeros(self.columns.size)
        self.first_time_s = math.nan

    def apply(self, bus: NDArray[np.float64], t: float) -> None:
        """Clip the commands in ``bus`` (in place) at time ``t`` (s) and count them."""
        values = bus[self.columns]
        magnitude = np.abs(values)
        beyond = (magnitude > self.limit_a) & np.isfinite(values)
        if not beyond.any():
            return
        if math.isnan(self.first_time_s):
            self.first_time_s = t
        self.counts += beyond
        np.maximum(self.largest_a, np.where(beyond, magnitude, 0.0), out=self.largest_a)
        bus[self.columns[beyond]] = np.copysign(self.limit_a, values[beyond])

    @property
    def total(self) -> int:
        """Commands clipped so far."""
        return int(self.counts.sum())

    def report(self) -> dict[str, Any]:
        """JSON-ready: the unit, its source, the limit (A), per output the commands clipped
        and the largest |command| (A), the first time (s), :meth:`line` as ``message``;
        empty if none was clipped."""
        if not self.total:
            return {}
        return {"message": self.line(), "unit": self.unit, "source": self.source,
                "limit_a": self.limit_a, "total": self.total, "first_time_s": self.first_time_s,
                "outputs": {n: {"count": int(c), "largest_a": float(m)}
                            for n, c, m in zip(self.names, self.counts, self.largest_a,
                                               strict=True) if c}}

    def line(self) -> str:
        """One line for people (empty if nothing was clipped)."""
        if not self.total:
            return ""
        k = int(np.argmax(self.largest_a))
        return (f"{self.unit} ({self.source}) sent {self.total} current command(s) beyond the "
                f"{self.limit_a:g} A limit from t = {self.first_time_s:.6g} s, clamped to it "
                f"(largest {self.largest_a[k]:.3g} A on {self.names[k]})")
