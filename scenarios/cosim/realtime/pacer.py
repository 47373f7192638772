r"""Real-time pacing of the macro steps: a :class:`~scenarios.cosim.master.records.StepObserver`.

The first ``setup_steps`` steps (default 1) run unpaced: a unit may learn h only at its
first ``doStep`` (FMI allows it), so that is where the rotor builds and factorises its
Newmark operator and the compiled loop is loaded, tens of milliseconds once. Their
computation is kept and reported apart (``setup_us``); they are not deadline misses.
Then paced step k (the j-th after set-up, from :math:`t_{k-1}` to :math:`t_k`) is
released at the wall time :math:`T_0 + (j-1) h` and due at its deadline :math:`T_0 + j
h`, where :math:`T_0` is the wall time the set-up ended (the first paced step's start
if there is no set-up; ``time.perf_counter_ns``, monotonic, integer nanoseconds; the
deadlines are absolute, so waiting never accumulates error). Before a step the pacer
sleeps (``time.sleep``) until ``spin_s`` before the release and spins on the clock for
the rest: a sleep alone overshoots by the kernel's timer slack (50 µs or more), the
spin is exact to about a µs. A step released late starts at once: no step is dropped
or repeated, being late is counted. The sleep is sliced (at most :data:`SLEEP_SLICE_S`
at a time) and ends at once after :meth:`RealTimePacer.request_stop` (a signal's stop
request), so a run with a long step stops within a slice, not after h.

Per step it records, into arrays allocated once for the whole run,

* the **computation**: wall time from the release (or the late start) to the end
  of the step, the units and the master's exchange and supervision;
* the **lateness**: end of the step minus its deadline (negative = slack left).

:meth:`RealTimePacer.report` gives the counts and percentiles
(:class:`RealTimeReport`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from scenarios.cosim.realtime.latency import percentiles_us

__all__ = ["QUANTILES", "SLEEP_SLICE_S", "RealTimePacer", "RealTimeReport", "RealTimeSettings",
           "paused_gc"]

#: Longest single sleep of a pacer's wait (s): the bound on how late a stop request is seen.
SLEEP_SLICE_S = 0.05

#: The percentiles reported: median, 99th, 99.9th, max.
QUANTILES = {"median": 0.5, "p99": 0.99, "p999": 0.999, "max": 1.0}


@dataclass(frozen=True)
class RealTimeSettings:
    """How the steps are paced.

    Parameters
    ----------
    step_s : float
        The macro step h (s): paced step j is due at T0 + j h.
    spin_s : float
        Spin on the clock, instead of sleeping, for this long before a release (s).
    setup_steps : int
        Steps run first without pacing (the units' start-up, see the module doc).
    """

    step_s: float
    spin_s: float = 300e-6
    setup_steps: int = 1

    def __post_init__(self) -> None:
        if not math.isfinite(self.step_s) or self.step_s <= 0:
            raise ValueError(f"step_s must be a finite number > 0, got {self.step_s!r}")
        if not math.isfinite(self.spin_s) or self.spin_s < 0:
            raise ValueError(f"spin_s must be a finite number >= 0, got {self.spin_s!r}")
        if isinstance(self.setup_steps, bool) or not isinstance(self.setup_steps, int) \
                or self.setup_steps < 0:
            raise ValueError(f"setup_steps must be an integer >= 0, got {self.setup_steps!r}")


@dataclass(frozen=True)
class RealTimeReport:
    """How a paced run kept to the wall clock.

    Attributes
    ----------
    steps : int
        Steps paced (and computed), after the set-up steps.
    step_s : float
        h (s).
    misses : int
        Steps that ended after their deadline.
    miss_percent : float
        ``misses`` in % of ``steps``.
    computation_us, lateness_us : dict
        Median, 99th and 99.9th percentile and maximum (µs) of the step computation
        and of the lateness against the deadline (negative = early).
    wall_time_s : float
        From the start of step 1 to the end of the last step (s).
    real_time_factor : float
        Simulated time / wall time (-): 1 in real time, below 1 when slower.
    too_slow : bool
        True when more than half of the steps ended after their deadline: the machine
        does not keep the pace (occasional late steps it catches up do not count).
    setup_us : list of float
        Computation of each set-up step (µs), run before the pacing starts.
    """

    steps: int
    step_s: float
    misses: int
    miss_percent: float
    computation_us: dict[str, float | None]
    lateness_us: dict[str, float | None]
    wall_time_s: float
    real_time_factor: float
    too_slow: bool
    setup_us: list[float] = dataclasses.field(default_factory=list)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready."""
        return {"steps": self.steps, "step_s": self.step_s, "misses": self.misses,
                "miss_percent": self.miss_percent, "computation_us": self.computation_us,
                "lateness_us": self.lateness_us, "wall_time_s": self.wall_time_s,
                "real_time_factor": self.real_time_factor, "too_slow": self.too_slow,
                "setup_us": self.setup_us}

    def summary_line(self) -> str:
        """Steps, misses and the percentiles in one line."""
        c, late = self.computation_us, self.lateness_us

        def four(d: dict[str, float | None]) -> str:
            return " / ".join("-" if d[q] is None else f"{d[q]:.0f}" for q in QUANTILES)

        setup = "".join(f", set-up step {v / 1e3:.1f} ms before the pacing" for v in self.setup_us)
        return (f"real time: {self.steps} steps of {self.step_s * 1e6:g} us, {self.misses} "
                f"late ({self.miss_percent:.2f} %); step computation median/p99/p99.9/max "
                f"{four(c)} us, lateness {four(late)} us{setup}")

    def slow_line(self) -> str | None:
        """One line saying that real time was not kept, or None if it was."""
        if not self.too_slow:
            return None
        return (f"real time NOT kept: this machine is too slow for h = "
                f"{self.step_s * 1e6:g} us, achieved {self.real_time_factor:.3f} x real time "
                f"({self.steps * self.step_s:.4g} s simulated in {self.wall_time_s:.4g} s); "
                "every step was computed, late ones counted")


class RealTimePacer:
    """Paces a run of ``n_steps`` steps to the wall clock; see the module docstring.

    Parameters
    ----------
    settings : RealTimeSettings
        h and the spin time.
    n_steps : int
        Steps of the run (the size of the record arrays).
    """

    def __init__(self, settings: RealTimeSettings, n_steps: int) -> None:
        self.settings = settings
        self._h_ns = settings.step_s * 1e9
        self._spin_ns = int(settings.spin_s * 1e9)
        self.computation_ns = np.zeros(max(int(n_steps), 0), dtype=np.int64)
        self.lateness_ns = np.zeros(max(int(n_steps), 0), dtype=np.int64)
        self._t0_ns: int | None = None
        self._started_ns = 0
        self._end_ns = 0
        self._stop = False
        self.steps = 0

    def request_stop(self) -> None:
        """End the present wait at once and wait no more (the run is stopping); safe to
        call from a signal handler."""
        self._stop = True

    def before_step(self, k: int) -> None:
        """Wait for the release of step k, T0 + (k - 1 - setup) h; a set-up step starts at
        once, the first paced step sets T0 if no set-up step did."""
        clock = time.perf_counter_ns
        j = k - self.settings.setup_steps  # the paced step's number
        if j <= 0:
            self._started_ns = clock()
            return
        if self._t0_ns is None:
            self._t0_ns = clock()
        release = self._t0_ns + round((j - 1) * self._h_ns)
        wake = release - self._spin_ns
        ahead = wake - clock()
        while ahead > 0 and not self._stop:
            time.sleep(min(ahead * 1e-9, SLEEP_SLICE_S))
            ahead = wake - clock()
        now = clock()
        while now < release and not self._stop:
            now = clock()
        self._started_ns = now

    def after_step(self, k: int) -> None:
        """Record step k's computation and its lateness against T0 + (k - setup) h."""
        end = time.perf_counter_ns()
        i, j = k - 1, k - self.settings.setup_steps
        if 0 <= i < self.computation_ns.size:
            self.computation_ns[i] = end - self._started_ns
            self.steps = k
        if j <= 0:
            self._t0_ns = end if j == 0 else None  # the set-up's end is T0
            return
        assert self._t0_ns is not None, "after_step before before_step"
        if i < self.lateness_ns.size:
            self.lateness_ns[i] = end - (self._t0_ns + round(j * self._h_ns))
        self._end_ns = end

    def report(self) -> RealTimeReport:
        """Counts and percentiles of the paced steps recorded so far (the set-up steps
        apart)."""
        setup = min(self.settings.setup_steps, self.steps)
        n, h = self.steps - setup, self.settings.step_s
        computation = self.computation_ns[setup:self.steps]
        lateness = self.lateness_ns[setup:self.steps]
        misses = int(np.count_nonzero(lateness > 0))
        wall = (self._end_ns - self._t0_ns) * 1e-9 if self._t0_ns is not None and n else 0.0
        return RealTimeReport(
            steps=n, step_s=h, misses=misses, miss_percent=100.0 * misses / n if n else 0.0,
            computation_us=percentiles_us(computation, QUANTILES),
            lateness_us=percentiles_us(lateness, QUANTILES),
            wall_time_s=wall, real_time_factor=n * h / wall if wall > 0 else math.nan,
            too_slow=2 * misses > n,
            setup_us=[float(v) / 1e3 for v in self.computation_ns[:setup]])


@contextlib.contextmanager
def paused_gc() -> Iterator[None]:
    """The cyclic garbage collector off for the block (a collection pauses for up to
    milliseconds); reference counting still frees everything acyclic."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()
