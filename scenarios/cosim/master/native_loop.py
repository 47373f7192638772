"""The built-in units run natively, many macro steps per compiled call.

With the native backend each macro step of
:class:`~scenarios.cosim.master.co_simulation.CoSimulation` costs a few dozen Python
calls (gathers, unit calls, supervision), far more than the arithmetic. When every unit
is a built-in one run in process (one DualRotor, the AMBs, one Controller) and nothing
must run between steps (no real-time pacer), the master hands the steps to
:func:`run_block` instead: the same algorithm, from the same definitions — the operation
signals (:func:`~scenarios.cosim.master.operation_signals.operation_values`), the
master's exchange schedule (:mod:`~scenarios.cosim.master.exchange_schedule`:
Gauss-Seidel or Jacobi) over the system's bus indices, the units' own compiled kernels,
the supervision (:func:`~scenarios.cosim.master.supervision.supervise`), the recording —
in one compiled loop (a speed change refactorises the rotor's Newmark operator inside
it, :mod:`rotor_fe.newmark_lu`). It stops early (and the master takes over) at a verdict
or at the block's end (every 1000 steps, for the progress bar and an interrupt). The
results are the generic loop's, bit for bit (tests).
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from amb_nmcm.circuit_tangent import TANGENT_CACHE_SIZE, bearing_outputs
from amb_nmcm.linear_law import LinearForceLaw, linear_outputs
from amb_nmcm.nmcm_law import NMCMForceLaw
from fmus.amb_unit import AMBUnit
from fmus.controller_unit import ControllerUnit
from fmus.controller_unit_kernel import controller_unit_step
from fmus.dual_rotor_unit import DualRotorUnit
from fmus.rotor_unit_kernel import rotor_unit_step
from scenarios.cosim.master.exchange_schedule import DO_STEP, GET_OUTPUTS, SET_INPUTS
from scenarios.cosim.master.operation_signals import operation_values
from scenarios.cosim.master.supervision import GO_ON, NON_FINITE, SATURATED, TOUCHDOWN, supervise
from scenarios.cosim.system.description import OPERATION_SIGNALS

__all__ = ["DONE", "EVENT_NAMES", "NON_FINITE", "SATURATED", "TOUCHDOWN", "UNIT_ERROR",
           "NativeLoop", "run_block"]

ROTOR, AMB, CONTROLLER = 0, 1, 2
#: Number of operation signals (the first values of the bus).
N_OPERATION = len(OPERATION_SIGNALS)
#: Why :func:`run_block` returned: the supervision's events
#: (:mod:`~scenarios.cosim.master.supervision`; DONE is its GO_ON) or a unit's failure.
DONE, UNIT_ERROR = GO_ON, 4
EVENT_NAMES = ("done", "non-finite", "touchdown", "saturated", "unit error")


@njit(cache=True)
def _step_unit(u: int, kind: NDArray[np.int64], slot: NDArray[np.int64], reals: Any,
               rotor: Any, amb_in: NDArray[np.intp], amb_out: NDArray[np.intp],
               amb_linear: NDArray[np.bool_], amb_consts: NDArray[np.float64],
               amb_cache: NDArray[np.float64], amb_tol: NDArray[np.float64], ctrl: Any,
               t: float, h: float) -> int:
    """One unit's step; 0 or the kernel's failure status."""
    if kind[u] == ROTOR:
        return rotor_unit_step(*rotor)
    if kind[u] == AMB:
        a = slot[u]
        if amb_linear[a]:
            c = amb_consts[a]
            return linear_outputs(reals[u], amb_in, amb_out, c[0], c[1], c[2], c[3], c[4])
        return bearing_outputs(reals[u], amb_in, amb_out, amb_consts[a], amb_cache[a],
                               amb_tol[a, 0], amb_tol[a, 1])
    controller_unit_step(*ctrl, t, h)
    return 0


@njit(cache=True)
def run_block(k0: int, k1: int, h: float, t0: float, schedule: NDArray[np.int32],
              bus: NDArray[np.float64], op_params: NDArray[np.float64],
              kind: NDArray[np.int64], slot: NDArray[np.int64], reals: Any,
              n_in: NDArray[np.int64], gather: NDArray[np.intp], in_vr: NDArray[np.intp],
              n_out: NDArray[np.int64], out_at: NDArray[np.intp], out_vr: NDArray[np.intp],
              rotor: Any, amb_in: NDArray[np.intp],
              amb_out: NDArray[np.intp], amb_linear: NDArray[np.bool_],
              amb_consts: NDArray[np.float64], amb_cache: NDArray[np.float64],
              amb_tol: NDArray[np.float64], ctrl: Any, journals: NDArray[np.intp],
              currents: NDArray[np.intp], clearance: float, at_limit: float, hold_s: float,
              since: NDArray[np.float64], saturation_seen: bool, n_row: int,
              recorded: NDArray[np.intp], record_every: int, rec_t: NDArray[np.float64],
              rec_values: NDArray[np.float64], rec_rows: NDArray[np.int64]
              ) -> tuple[int, int, int]:
    """Macro steps k0 ... k1 - 1 (each from t0 + (k - 1) h); see the module doc.

    Each step walks ``schedule`` (the master's
    :func:`~scenarios.cosim.master.exchange_schedule.exchange_schedule`), mapping its
    operations to the units' arrays and kernels. Returns ``(next k, event, where)``:
    event :data:`DONE` (k = k1) or why it stopped after step k (``where`` the unit or the
    AMB concerned; :data:`SATURATED` only the first time).
    """
    for k in range(k0, k1):
        t = t0 + (k - 1) * h
        operation_values(t, op_params, bus[0:N_OPERATION])
        failed = -1
        for s in range(schedule.shape[0]):
            op, u = schedule[s, 0], schedule[s, 1]
            values = reals[u]
            if op == SET_INPUTS:
                for m in range(n_in[u]):
                    values[in_vr[u, m]] = bus[gather[u, m]]
            elif op == DO_STEP:
                if _step_unit(u, kind, slot, reals, rotor, amb_in, amb_out, amb_linear,
                              amb_consts, amb_cache, amb_tol, ctrl, t, h) != 0:
                    failed = u
                    break
            elif op == GET_OUTPUTS:
                for m in range(n_out[u]):
                    bus[out_at[u] + m] = values[out_vr[u, m]]
            else:  # STOP_IF_NOT_FINITE: the generic loop's test, the outputs' dot product
                square = 0.0
                for m in range(n_out[u]):
                    v = bus[out_at[u] + m]
                    square += v * v
                if not math.isfinite(square):
                    break
        if failed >= 0:
            return k, UNIT_ERROR, failed
        t_end = t0 + k * h
        event, where = supervise(bus, n_row, journals, currents, clearance, at_limit, hold_s,
                                 since, t_end)
        if event == SATURATED and saturation_seen:
            event, where = DONE, -1
        if k % record_every == 0 or (event != DONE and event != SATURATED):
            r = rec_rows[0]
            rec_t[r] = t_end
            for m in range(recorded.size):
                rec_values[r, m] = bus[recorded[m]]
            rec_rows[0] = r + 1
        if event != DONE:
            return k + 1, event, where
    return k1, DONE, -1


def _padded(rows: list[list[int]]) -> NDArray[np.intp]:
    width = max([len(r) for r in rows] + [1])
    out = np.zeros((len(rows), width), dtype=np.intp)
    for k, r in enumerate(rows):
        out[k, :len(r)] = r
    return out


#: The parameter names of :func:`run_block`, in order.
_RUN_BLOCK_ARGS = tuple(inspect.signature(run_block.py_func).parameters)


class NativeLoop:
    """The arguments of :func:`run_block` for a master whose units are all built-in and
    native, prepared once the units have taken their first step (the rotor builds its
    stepper then); :meth:`build` returns None when the loop does not apply."""

    def __init__(self, master: Any, units: list[Any], kinds: list[int]) -> None:
        s = master.settings
        order_names = list(s.order)
        rotor_unit = kinds.index(ROTOR)
        self.rotor = units[rotor_unit]
        ambs = [k for k, kind in enumerate(kinds) if kind == AMB]
        slot = [ambs.index(k) if kind == AMB else -1 for k, kind in enumerate(kinds)]
        in_vr, gather, out_vr, out_at = [], [], [], []
        for name in order_names:
            in_vr.append([int(v) for v in master.inputs[name].index])
            gather.append([int(v) for v in master._gather_index[name]])
            out_vr.append([int(v) for v in master.outputs[name].index])
            out_at.append(master._offsets[name])
        amb_units = [units[k] for k in ambs]
        linear = [isinstance(u.law, LinearForceLaw) for u in amb_units]
        width = max(len(u.law._constants) if not lin else 5
                    for u, lin in zip(amb_units, linear, strict=True))
        consts = np.zeros((len(ambs), width))
        tol = np.zeros((len(ambs), 2))
        for a, (u, lin) in enumerate(zip(amb_units, linear, strict=True)):
            c = np.array(u.law.kernel_constants()) if lin else u.law._constants
            consts[a, :len(c)] = c
            tol[a] = (u._tolerance_m, u._tolerance_a)
        self.amb_units = amb_units
        # one array of the AMBs' tangent caches, each unit keeping a view of its row
        self.amb_cache = np.zeros((max(len(amb_units), 1), TANGENT_CACHE_SIZE))
        for a, u in enumerate(amb_units):
            self.amb_cache[a] = u._tangent
            u._tangent = self.amb_cache[a]
        ctrl = units[kinds.index(CONTROLLER)]
        self.controller = ctrl
        assert ctrl.coefficients is not None
        ctrl_args = (ctrl.real, ctrl._in, ctrl._dist, ctrl._out, ctrl._out_sampled, ctrl._out_bias,
                     ctrl._out_gain, ctrl._c, ctrl._matrix, ctrl._counter, ctrl._t0,
                     ctrl.coefficients.sample_time_s)
        self.since = np.full(len(master._currents), math.nan)
        #: the master's positional arguments of run_block, built at its first block
        self.block_call: list[Any] | None = None
        self.args = dict(
            h=s.step_s, t0=s.start_time_s, schedule=master._schedule, bus=master._bus,
            kind=np.array(kinds, dtype=np.int64), slot=np.array(slot, dtype=np.int64),
            reals=tuple(u.real for u in units),
            n_in=np.array([len(r) for r in in_vr], dtype=np.int64), gather=_padded(gather),
            in_vr=_padded(in_vr), n_out=np.array([len(r) for r in out_vr], dtype=np.int64),
            out_at=np.array(out_at, dtype=np.intp), out_vr=_padded(out_vr),
            rotor=self.rotor._kernel_args,
            amb_in=amb_units[0]._in_idx if amb_units else np.zeros(4, np.intp),
            amb_out=amb_units[0]._out_idx if amb_units else np.zeros(16, np.intp),
            amb_linear=np.array(linear, dtype=np.bool_), amb_consts=consts,
            amb_cache=self.amb_cache, amb_tol=tol, ctrl=ctrl_args,
            journals=np.array(master._journals, dtype=np.intp).reshape(-1, 2),
            currents=np.array(master._currents, dtype=np.intp).reshape(-1, 2),
            clearance=s.clearance_m, at_limit=s.current_limit_a * (1.0 - 1e-9),
            hold_s=s.saturation_hold_s, since=self.since, n_row=len(master._row))

    @classmethod
    def build(cls, master: Any) -> NativeLoop | None:
        """From a :class:`~scenarios.cosim.master.co_simulation.CoSimulation` after its
        first step."""
        from scenarios.cosim.handles.unit_handle import NativeHandle

        handles = [master.handles[u] for u in master.settings.order]
        if not all(isinstance(h, NativeHandle) for h in handles):
            return None
        units = [h.unit for h in handles]
        kinds = [ROTOR if type(u) is DualRotorUnit else AMB if type(u) is AMBUnit
                 else CONTROLLER if type(u) is ControllerUnit else -1 for u in units]
        if (-1 in kinds or kinds.count(ROTOR) != 1 or kinds.count(CONTROLLER) != 1
                or master._operation_params is None):
            return None
        ambs = [u for u, kind in zip(units, kinds, strict=True) if kind == AMB]
        rotor = units[kinds.index(ROTOR)]
        if (not rotor._compiled or rotor.stepper is None or not units[kinds.index(
                CONTROLLER)]._compiled or not all(u._compiled for u in ambs)
                or len({tuple(u._in_idx) + tuple(u._out_idx) for u in ambs}) > 1
                or not all(isinstance(u.law, NMCMForceLaw | LinearForceLaw) for u in ambs)):
            return None  # e.g. the fem-map law: no compiled kernel, the generic loop runs
        return cls(master, units, kinds)

    #: Positions of ``saturation_seen`` and the record's arrays in :meth:`positional`'s list.
    saturation_slot = _RUN_BLOCK_ARGS.index("saturation_seen")
    rows_slot = _RUN_BLOCK_ARGS.index("rec_rows")
    rec_t_slot = _RUN_BLOCK_ARGS.index("rec_t")
    rec_values_slot = _RUN_BLOCK_ARGS.index("rec_values")

    def positional(self, **call: Any) -> list[Any]:
        """:func:`run_block`'s arguments in order: ``call`` and :attr:`args` (a call
        with keywords costs numba about 20 us more than a positional one)."""
        call.update(self.args)
        return [call[name] for name in _RUN_BLOCK_ARGS]

    def sync_in(self, since: list[float]) -> None:
        """Take the state the generic loop left (controller samples, saturation)."""
        self.controller._counter[0] = self.controller._samples
        self.controller._counter[1] = 1 if self.controller._one_sample_per_step else 0
        self.since[:] = since

    def sync_out(self, since: list[float]) -> None:
        """Hand the state back (the controller's sample count, the rotor's step count,
        the saturation clocks)."""
        self.controller._samples = int(self.controller._counter[0])
        self.controller._one_sample_per_step = bool(self.controller._counter[1])
        self.rotor.stepper.integrator.step_count = int(self.rotor._counters[0])
        since[:] = self.since.tolist()
