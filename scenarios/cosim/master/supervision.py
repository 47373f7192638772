"""The supervision of a macro step, defined once: non-finite outputs, touchdown, saturation.

After every macro step the master looks at the outputs on its bus (the row of every
output, operation signals first) at the step's end ``t_end`` (s):

1. **non-finite**: an output that is NaN or infinite ends the run (``diverged``); the test
   is the row's sum of squares, so an overflow counts too;
2. **touchdown**: a journal whose displacement ``hypot(x, y)`` exceeds the clearance (m)
   ends the run;
3. **saturation**: a control-current pair with either value at its limit (``at_limit``,
   A: the limit less a relative 1e-9) starts that bearing's clock (``since``, s; NaN =
   not saturated); held ``hold_s`` (s) or longer, the step reports it (the run goes on).

:func:`supervise` is that rule, compiled with numba: the generic master calls it once per
step (:meth:`~scenarios.cosim.master.co_simulation.CoSimulation.run`), and the compiled
native loop (:func:`~scenarios.cosim.master.native_loop.run_block`) calls it inside its
loop, so both loops judge alike by construction. :func:`touchdown_verdict` and
:func:`saturation_verdict` word the events as verdicts (a non-finite output's verdict
names the unit and variable: the master's, which knows the ports).

One verdict is judged after the run, from the record: currents that swing from limit
to limit never hold one value, so no saturation is reported, yet the machine is not
stable: a run with a coil axis's current within 1 % of its limit in more than half
of the analysis window's samples is a ``limit cycle at the current limit``
(:func:`limit_cycle_verdict`; measured by
:func:`scenarios.analysis.run_analysis.analyse_run`), not ``stable``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from scenarios.cosim.master.records import Verdict

__all__ = ["GO_ON", "LIMIT_CYCLE", "NON_FINITE", "SATURATED", "TOUCHDOWN",
           "journal_beyond_clearance", "limit_cycle_verdict", "saturation_verdict", "supervise",
           "touchdown_verdict"]

#: The verdict of currents at their limits most of the analysis window.
LIMIT_CYCLE = "limit cycle at the current limit"

#: What :func:`supervise` found (``where``: the journal or bearing, 0-based).
GO_ON, NON_FINITE, TOUCHDOWN, SATURATED = range(4)


@njit(cache=True)
def journal_beyond_clearance(bus: NDArray[np.float64], journals: NDArray[np.intp],
                             clearance_m: float) -> int:
    """The first journal (row of ``journals``: bus columns of x and y, m) whose
    displacement exceeds ``clearance_m`` (m), or -1."""
    for a in range(journals.shape[0]):
        if math.hypot(bus[journals[a, 0]], bus[journals[a, 1]]) > clearance_m:
            return a
    return -1


@njit(cache=True)
def supervise(bus: NDArray[np.float64], n_row: int, journals: NDArray[np.intp],
              currents: NDArray[np.intp], clearance_m: float, at_limit_a: float,
              hold_s: float, since: NDArray[np.float64], t_end: float) -> tuple[int, int]:
    """Judge the outputs ``bus[:n_row]`` at ``t_end`` (s); see the module docstring.

    Parameters
    ----------
    bus : ndarray
        The master's bus; its first ``n_row`` values are every output.
    n_row : int
        Number of outputs.
    journals, currents : ndarray of intp, shape (n, 2)
        Bus columns of each journal's (x, y) displacement (m) and each bearing's
        (i_x, i_y) control current (A).
    clearance_m, at_limit_a, hold_s : float
        Touchdown clearance (m), the current counted as at its limit (A), the hold time
        of a saturation (s).
    since : ndarray
        Per bearing, when its current reached the limit (s; NaN: it has not), updated.
    t_end : float
        The step's end (s).

    Returns
    -------
    (event, where) : tuple of int
        :data:`GO_ON` (where -1), :data:`NON_FINITE` (-1), :data:`TOUCHDOWN` (the
        journal) or :data:`SATURATED` (the bearing: the first one held long enough; the
        later bearings' clocks are not updated in that step).
    """
    square = 0.0
    for m in range(n_row):
        square += bus[m] * bus[m]
    if not math.isfinite(square):
        return NON_FINITE, -1
    a = journal_beyond_clearance(bus, journals, clearance_m)
    if a >= 0:
        return TOUCHDOWN, a
    for a in range(currents.shape[0]):
        if abs(bus[currents[a, 0]]) < at_limit_a and abs(bus[currents[a, 1]]) < at_limit_a:
            since[a] = math.nan
            continue
        if math.isnan(since[a]):
            since[a] = t_end
        elif t_end - since[a] >= hold_s:
            return SATURATED, a
    return GO_ON, -1


def touchdown_verdict(journal: int, t: float, displacement_m: float,
                      clearance_m: float) -> Verdict:
    """``touchdown`` of ``journal`` (0-based) at ``t`` (s), its displacement (m) named."""
    return Verdict("touchdown", t, f"AMB {journal + 1}",
                   f"touchdown at t = {t:.4f} s on AMB {journal + 1}: journal displacement "
                   f"{displacement_m * 1e3:.3f} mm > clearance {clearance_m * 1e3:.3f} mm")


def saturation_verdict(bearing: int, t: float, since_s: float, limit_a: float,
                       hold_s: float) -> Verdict:
    """``current saturated`` of ``bearing`` (0-based) at ``t`` (s), at its limit (A) since
    ``since_s`` (s) for the hold time ``hold_s`` (s)."""
    return Verdict("current saturated", t, f"AMB {bearing + 1}",
                   f"control current of AMB {bearing + 1} held at its limit {limit_a:g} A "
                   f"from t = {since_s:.4f} s for {hold_s:g} s")


def limit_cycle_verdict(axis: str, fraction: float, limit_a: float, window_start_s: float,
                        window_stop_s: float) -> Verdict:
    """``limit cycle at the current limit``: a control current within 1 % of its limit
    ``limit_a`` (A) in ``fraction`` (-) of the samples from ``window_start_s`` to
    ``window_stop_s`` (s), most often that of ``axis`` (e.g. ``"amb1_x"``)."""
    amb, _, ax = axis.partition("_")
    where = f"AMB {amb.removeprefix('amb')} {ax}".strip()
    return Verdict(LIMIT_CYCLE, window_stop_s, where,
                   f"a control current within 1 % of its limit {limit_a:g} A in "
                   f"{100.0 * fraction:.0f} % of the samples from t = {window_start_s:.4f} s "
                   f"to {window_stop_s:.4f} s (most often {where}): the loop cycles between "
                   "the limits, it is not stable")
