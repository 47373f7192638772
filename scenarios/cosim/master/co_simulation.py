r"""Fixed-step co-simulation master: Gauss-Seidel or Jacobi over any :class:`UnitHandle`.

Time is :math:`t_k = t_0 + k h` from the integer step counter. At each
communication point the master

1. evaluates the operation signals (speeds, load) at :math:`t_k`;
2. exchanges values with the units and steps them, in the order of the step's schedule
   (:func:`~scenarios.cosim.master.exchange_schedule.exchange_schedule`, the one
   definition of both couplings); **Gauss-Seidel** (default): for each unit in
   ``order``, copies into its inputs the newest outputs of the units feeding it, calls
   ``doStep(t_k, h)`` and reads its outputs (a non-finite output ends the exchange of
   the step there) -- with the order rotor -> controller -> AMBs the controller samples
   the displacements at :math:`t_{k+1}` and the AMB forces for the next step use
   the displacement and current at :math:`t_{k+1}`;
   **Jacobi**: copies every input from the outputs at :math:`t_k`, then steps all
   units;
3. supervises (:func:`~scenarios.cosim.master.supervision.supervise`, the rule both
   loops call): a NaN or infinite output ends the run (verdict ``diverged``, the
   unit, variable and time named); a journal beyond the touchdown clearance ends
   it (``touchdown``); a control current held at its limit longer than the hold
   time is recorded (``current saturated``, the run goes on);
4. records every ``record_every``-th point into a preallocated
   :class:`~scenarios.cosim.master.recorder.Recorder` (all outputs but those the system
   description's ``[recording] exclude`` names).

Initialisation is one Gauss-Seidel pass in ``order``: each unit leaves
initialisation mode with the outputs of the units before it as inputs.
Connections are resolved once into one value bus (every output, then every input; each
unit's ports are views of it) and one index array per unit, so a gather is one
``np.take``; a macro step makes no allocation on the master's side.

Two compiled paths run the same algorithm: built-in units run natively step in
:func:`~scenarios.cosim.master.native_loop.run_block` (blocks of 1000 steps, or one step at a
time around an observer such as the real-time pacer), and when every unit is an FMU the
exchange of a step is one C call (:mod:`scenarios.cosim.fmi.exchange`). Both give the
Python loop's numbers (tests).
"""

from __future__ import annotations

import fnmatch
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from scenarios.cosim.fmi.exchange import FMIExchange, exchange_library
from scenarios.cosim.fmi.fmu_handle import FMUHandle
from scenarios.cosim.handles.unit_handle import RealPort, UnitCallError, UnitHandle
from scenarios.cosim.master.command_limit import CommandLimit
from scenarios.cosim.master.exchange_schedule import (
    DO_STEP,
    GET_OUTPUTS,
    SET_INPUTS,
    exchange_schedule,
)
from scenarios.cosim.master.native_loop import DONE, UNIT_ERROR, NativeLoop, run_block
from scenarios.cosim.master.recorder import Recorder
from scenarios.cosim.master.records import (
    MasterResult,
    MasterSettings,
    SignalSource,
    StepObserver,
    Verdict,
)
from scenarios.cosim.master.supervision import (
    NON_FINITE,
    SATURATED,
    TOUCHDOWN,
    journal_beyond_clearance,
    saturation_verdict,
    supervise,
    touchdown_verdict,
)
from scenarios.cosim.system.connection_checks import check_connections
from scenarios.cosim.system.description import (
    OPERATION_SIGNALS,
    SystemDescription,
    connection_pairs,
)

__all__ = ["CoSimulation", "MasterResult", "MasterSettings", "SignalSource", "StepObserver",
           "Verdict"]

#: Where a run that ends on a unit's error logs that error's traceback (DEBUG;
#: ``msds --debug`` shows it).
_LOG = logging.getLogger(__name__)


@dataclass
class _RunState:
    """What a run has found so far."""

    #: per bearing, when its current reached the limit (s; NaN: it has not)
    saturated_since: np.ndarray
    verdict: Verdict | None = None
    saturation: Verdict | None = None
    last_step: int = 0

class CoSimulation:
    """A co-simulation of units connected by a :class:`SystemDescription`.

    Parameters
    ----------
    system : SystemDescription
        Units, connections, supervision.
    handles : dict
        One started :class:`UnitHandle` per unit of ``system`` (parameters set,
        initialisation mode entered).
    signals : SignalSource
        The operation signals.
    settings : MasterSettings
        Step, coupling, limits.
    """

    def __init__(self, system: SystemDescription, handles: dict[str, UnitHandle],
                 signals: SignalSource, settings: MasterSettings) -> None:
        missing = [n for n in settings.order if n not in handles]
        unordered = [n for n in handles if n not in settings.order]
        if missing or unordered:
            raise ValueError(f"simulation.order must name every unit once: missing "
                             f"{unordered or '-'}, unknown {missing or '-'}")
        self.system, self.handles, self.signals, self.settings = system, handles, signals, settings
        #: the signals' parameters for the compiled native loop (None: a plain callable)
        self._operation_params = getattr(signals, "params", None)
        outputs: dict[str, list[int]] = {}
        self.output_names: dict[str, list[str]] = {}
        for name, h in handles.items():
            spec = system.units[name]
            reverse = {v: k for k, v in spec.variables.items()}
            outs = [v for v in h.variables.values()
                    if v.causality == "output" and v.kind == "Real"]
            outputs[name] = [v.value_reference for v in outs]
            self.output_names[name] = [reverse.get(v.name, v.name) for v in outs]
        outputs["operation"] = list(range(len(OPERATION_SIGNALS)))
        self.output_names["operation"] = list(OPERATION_SIGNALS)
        # one bus of values: every output, in (operation, order) order, then every input;
        # each unit's ports are views of it, a gather is one np.take
        self._offsets: dict[str, int] = {}
        n_out = 0
        for unit in ("operation", *settings.order):
            self._offsets[unit] = n_out
            n_out += len(outputs[unit])
        pairs, self.skipped_connections = connection_pairs(system, self._exists)
        sources: dict[str, list[tuple[int, str, int]]] = {n: [] for n in handles}
        for (src_unit, src_var), (dst_unit, dst_var) in pairs:  # raises for a missing end
            if src_unit == "operation":
                src_index = self.output_names["operation"].index(src_var)
            else:
                src_index = self._locate(f"{src_unit}.{src_var}")[1]
            vr = self._variable(dst_unit, dst_var, "input")
            sources[dst_unit].append((vr, src_unit, src_index))
        check_connections(system, handles, pairs, self.skipped_connections, settings.order)
        n_in = sum(len(items) for items in sources.values())
        self._bus = np.zeros(n_out + n_in)
        self.outputs: dict[str, RealPort] = {}
        for unit in ("operation", *settings.order):
            a = self._offsets[unit]
            self.outputs[unit] = RealPort(outputs[unit], self._bus[a:a + len(outputs[unit])])
        self.inputs: dict[str, RealPort] = {}
        #: per unit and input: (source unit, index in the source's outputs)
        self.sources: dict[str, list[tuple[str, int]]] = {}
        self._gather_index: dict[str, np.ndarray] = {}
        a = n_out
        for unit in settings.order:
            items = sources[unit]
            self.inputs[unit] = RealPort([vr for vr, _, _ in items], self._bus[a:a + len(items)])
            self.sources[unit] = [(src_unit, k) for _, src_unit, k in items]
            self._gather_index[unit] = np.array(
                [self._offsets[src_unit] + k for _, src_unit, k in items], dtype=np.intp)
            a += len(items)
        self._row = self._bus[:n_out]

        def column(endpoint: str) -> int:
            unit, index = self._locate(endpoint)
            return self._offsets[unit] + index

        #: bus columns of each journal's (x, y) and each bearing's (i_x, i_y)
        self._journals = np.array([(column(x), column(y)) for x, y in system.journals],
                                  dtype=np.intp).reshape(-1, 2)
        self._currents = np.array([(column(x), column(y)) for x, y in system.currents],
                                  dtype=np.intp).reshape(-1, 2)
        self._stop_requested = False
        #: the exchange of a macro step, rows (operation, position in order)
        self._schedule = exchange_schedule(len(settings.order), settings.coupling)
        #: the schedule for the Python loop: (operation, handle, inputs, outputs, gather)
        self._operations = [
            (op, handles[u], self.inputs[u], self.outputs[u], self._gather_index[u])
            for op, u in ((op, settings.order[j]) for op, j in self._schedule.tolist())]
        #: an external controller's commands clipped to the limit (None: all built-in)
        self.command_limit = self._command_limit()
        #: every unit an FMU: the exchange of a step in one C call (None: Python's loop),
        #: an external controller's commands clipped there too
        self._exchange: FMIExchange | None = None
        lib = exchange_library() if all(
            isinstance(handles[u], FMUHandle) for u in settings.order) else None
        if lib is not None:
            order = settings.order
            limit = self.command_limit
            clip = None if limit is None else (
                list(order).index(limit.unit), limit, self._offsets[limit.unit])
            self._exchange = FMIExchange(
                lib, [handles[u] for u in order], [self.inputs[u] for u in order],
                [self.outputs[u] for u in order], [self._gather_index[u] for u in order],
                self._bus, self._schedule, clip)

    def _command_limit(self) -> CommandLimit | None:
        """The clip of the current outputs of the supervised controller when it is not
        built-in (a vendor FMU, a controller over UDP); see :mod:`.command_limit`."""
        endpoints = [e for pair in self.system.currents for e in pair]
        units = {e.split(".", 1)[0] for e in endpoints}
        if len(units) != 1:
            return None
        unit = units.pop()
        spec = self.system.units.get(unit)
        if spec is None or spec.builtin:
            return None
        source = (f"UDP {spec.udp.host}:{spec.udp.port}" if spec.udp is not None
                  else f"FMU {spec.fmu}")
        columns = np.array([self._offsets[unit] + self._locate(e)[1] for e in endpoints],
                           dtype=np.intp)
        return CommandLimit(unit, source, [e.split(".", 1)[1] for e in endpoints], columns,
                            self.settings.current_limit_a)

    def _variable(self, unit: str, variable: str, causality: str) -> int:
        spec = self.system.units[unit]
        handle = self.handles[unit]
        fmu_name = spec.fmu_name(variable)
        info = handle.variables.get(fmu_name)
        if info is None or info.causality != causality or info.kind != "Real":
            have = sorted(v.name for v in handle.variables.values()
                          if v.causality == causality and v.kind == "Real")
            raise ValueError(
                f"{self.system.source}: connection {unit}.{variable}: the FMU of unit {unit!r} "
                f"has no Real {causality} {fmu_name!r}; its {causality}s are: {', '.join(have)}")
        return info.value_reference

    def _locate(self, endpoint: str) -> tuple[str, int]:
        unit, variable = endpoint.split(".", 1)
        names = self.output_names[unit]
        if variable not in names:
            self._variable(unit, variable, "output")  # raises with the list
        return unit, names.index(variable)

    def _exists(self, unit: str, variable: str, causality: str) -> bool:
        if unit == "operation":
            return variable in self.output_names["operation"]
        info = self.handles[unit].variables.get(self.system.units[unit].fmu_name(variable))
        return info is not None and info.causality == causality and info.kind == "Real"

    def _gather(self, unit: str) -> None:
        self._bus.take(self._gather_index[unit], out=self.inputs[unit].values)

    def channels(self) -> tuple[list[str], list[str]]:
        """Recorded channel names ``unit.variable`` and their units."""
        names, units = [], []
        for unit in ("operation", *self.settings.order):
            for var in self.output_names[unit]:
                names.append(f"{unit}.{var}")
                if unit == "operation":
                    units.append(OPERATION_SIGNALS[var])
                else:
                    info = self.handles[unit].variables[self.system.units[unit].fmu_name(var)]
                    units.append(info.unit or "1")
        return names, units

    def request_stop(self) -> None:
        """Ask a running :meth:`run` to stop after the present step (verdict
        ``interrupted``); safe to call from a signal handler. A unit that waits (the UDP
        link) and offers ``interrupt()`` is told to stop waiting."""
        self._stop_requested = True
        for handle in self.handles.values():
            interrupt = getattr(handle, "interrupt", None)
            if interrupt is not None:
                interrupt()

    def run(self, progress: Callable[[int], None] | None = None,
            observer: StepObserver | None = None) -> MasterResult:
        """Initialise and step to the end (or to a verdict); never leaves units open.

        Parameters
        ----------
        progress : callable, optional
            Called with the number of steps done, every 1000 steps.
        observer : StepObserver, optional
            Called before and after every macro step (a real-time pacer).
        """
        s = self.settings
        h, t0 = s.step_s, s.start_time_s
        names, units = self.channels()
        recorded = np.array([k for k, name in enumerate(names) if not any(
            fnmatch.fnmatchcase(name, pattern) for pattern in self.system.unrecorded)],
            dtype=np.intp)
        recorder = Recorder([names[k] for k in recorded], [units[k] for k in recorded],
                            s.n_steps // s.record_every + 1)
        row = self._row
        ops = self.outputs["operation"].values
        state = _RunState(saturated_since=np.full(len(self._currents), math.nan))
        # supervise's arguments but the step's end, positional (cheaper to call)
        self._supervision = (self._bus, len(self._row), self._journals, self._currents,
                             s.clearance_m, s.current_limit_a * (1.0 - 1e-9),
                             s.saturation_hold_s, state.saturated_since)
        native: NativeLoop | None = None
        k = 0
        wall0 = time.perf_counter()
        try:
            self.signals(t0, ops)
            for unit in s.order:
                handle = self.handles[unit]
                self._gather(unit)
                handle.set_real(self.inputs[unit])
                handle.exit_initialization()
                handle.get_real(self.outputs[unit])
                if self.command_limit is not None and unit == self.command_limit.unit:
                    self.command_limit.apply(self._bus, t0)
            row.take(recorded, out=recorder.row_buffer)
            recorder.commit(t0)
            k = 1
            while k <= s.n_steps and state.verdict is None:
                if self._stop_requested:
                    done = state.last_step
                    state.verdict = Verdict("interrupted", t0 + done * h, "", f"interrupted at "
                                            f"t = {t0 + done * h:.6g} s after {done} steps")
                    break
                if native is None and k == 2:
                    native = NativeLoop.build(self)  # the units have taken their first step
                    if native is not None and observer is not None:
                        # load the compiled loop now (a block of no step), not in a paced step
                        self._native_block(native, k, state, recorder, recorded, None, k - 1)
                if native is not None and observer is None:
                    k = self._native_block(native, k, state, recorder, recorded, progress)
                    continue
                if observer is not None:
                    observer.before_step(k)
                if native is not None:  # one step of the compiled loop
                    self._native_block(native, k, state, recorder, recorded, progress, k)
                else:
                    state.last_step = k  # also the step in progress if a unit fails in it
                    self._generic_step(k, state)
                    if k % s.record_every == 0 or state.verdict is not None:
                        row.take(recorded, out=recorder.row_buffer)
                        recorder.commit(t0 + k * h)
                    if progress is not None and k % 1000 == 0:
                        progress(k)
                if observer is not None:
                    observer.after_step(k)
                k += 1
            if self._exchange is not None:
                self._exchange.sync_times(t0 + state.last_step * h)
        except UnitCallError as exc:
            _LOG.debug("the run ends on a unit's error", exc_info=exc)
            # a unit that fails on a journal beyond the clearance (an AMB at or past its
            # gap) reports the touchdown that made it fail
            t_end = t0 + max(state.last_step, 1) * h
            touchdown = self._touchdown(t_end) if exc.verdict_status == "failed" else None
            state.verdict = (Verdict(touchdown.status, touchdown.time_s, touchdown.where,
                                     f"{touchdown.message}; then {exc}")
                             if touchdown is not None else
                             Verdict(exc.verdict_status, exc.time_s, exc.unit, str(exc)))
        wall = time.perf_counter() - wall0
        verdict = state.verdict or state.saturation or Verdict(
            "stable", None, "", "no touchdown, no divergence, no current held at its limit")
        return MasterResult(recorder.series(), verdict, state.last_step, wall,
                            {} if self.command_limit is None else self.command_limit.report())

    def _generic_step(self, k: int, state: _RunState) -> None:
        """Macro step k (from t_(k-1)) unit by unit through the handles; supervise."""
        s = self.settings
        t = s.start_time_s + (k - 1) * s.step_s
        self.signals(t, self.outputs["operation"].values)
        if self._exchange is not None:
            self._exchange.step(t, s.step_s)
        else:
            limit = self.command_limit
            for op, handle, inputs, outputs, gather in self._operations:
                if op == SET_INPUTS:
                    self._bus.take(gather, out=inputs.values)
                    handle.set_real(inputs)
                elif op == DO_STEP:
                    handle.do_step(t, s.step_s)
                elif op == GET_OUTPUTS:
                    handle.get_real(outputs)
                    if limit is not None and handle is self.handles[limit.unit]:
                        limit.apply(self._bus, t + s.step_s)
                elif not math.isfinite(outputs.values.dot(outputs.values)):
                    break  # STOP_IF_NOT_FINITE
        self._judge(s.start_time_s + k * s.step_s, state)

    def _judge(self, t_end: float, state: _RunState) -> None:
        """The verdict of the outputs at ``t_end`` (s); a saturation is kept, the run goes on."""
        self._verdict(*supervise(*self._supervision, t_end), t_end, state)

    def _verdict(self, event: int, where: int, t_end: float, state: _RunState) -> None:
        """The verdict of the supervision's ``event`` at ``where`` (journal or bearing)."""
        verdict = None
        if event == NON_FINITE:
            verdict = self._non_finite(t_end)
        elif event == TOUCHDOWN:
            verdict = self._touchdown_verdict(where, t_end)
        elif event == SATURATED:
            state.saturation = state.saturation or saturation_verdict(
                where, t_end, float(state.saturated_since[where]), self.settings.current_limit_a,
                self.settings.saturation_hold_s)
        state.verdict = verdict

    def _native_block(self, native: NativeLoop, k: int, state: _RunState, recorder: Recorder,
                      recorded: np.ndarray, progress: Callable[[int], None] | None,
                      last: int | None = None) -> int:
        """Steps from k up to ``last`` (default: the next multiple of 1000) in
        :func:`run_block`; returns the next step (the state says why it stopped)."""
        s = self.settings
        end = min(s.n_steps, (k // 1000 + 1) * 1000) if last is None else last
        native.sync_in(state.saturated_since)
        state.last_step = k - 1
        rows_needed = recorder.rows + (end - k + 1) // s.record_every + 2  # + an event's row
        recorder.reserve(min(recorder.capacity, rows_needed))
        rec_t, rec_values = recorder.buffers()
        call = native.block_call
        if call is None:  # the arguments of every block of this run, positional, built once
            call = native.block_call = native.positional(
                k0=0, k1=0, op_params=self._operation_params, saturation_seen=False,
                recorded=recorded, record_every=s.record_every, rec_t=rec_t,
                rec_values=rec_values, rec_rows=np.zeros(1, dtype=np.int64))
        call[0], call[1] = k, end + 1
        call[native.rec_t_slot], call[native.rec_values_slot] = rec_t, rec_values  # may grow
        call[native.saturation_slot] = state.saturation is not None
        rows = call[native.rows_slot]
        rows[0] = recorder.rows
        nxt, event, where = run_block(*call)
        recorder.rows = int(rows[0])
        native.sync_out(state.saturated_since)
        t0, h = s.start_time_s, s.step_s
        if event == DONE:
            state.last_step = end
            if progress is not None and end % 1000 == 0:
                progress(end)
            return nxt
        done = nxt - 1
        state.last_step = done
        if event == UNIT_ERROR:  # the unit's own call raises its error (UnitCallError)
            unit = s.order[where]
            self.handles[unit].do_step(t0 + (done - 1) * h, h)
            raise UnitCallError(unit, "doStep", "error", t0 + (done - 1) * h,
                                "the compiled step failed")
        self._verdict(event, where, t0 + done * h, state)
        return nxt

    def _non_finite(self, t: float) -> Verdict:
        """``diverged`` naming the first unit (in order) with a NaN or infinite output."""
        for unit in ("operation", *self.settings.order):
            port = self.outputs[unit]
            bad = np.flatnonzero(~np.isfinite(port.values))
            if bad.size:
                name = self.output_names[unit][int(bad[0])]
                physical = "" if unit == "operation" else (
                    self.handles[unit].variables[self.system.units[unit].fmu_name(name)].unit
                    or "")
                return Verdict("diverged", t, f"{unit}.{name}",
                               f"unit {unit!r}: output {name}"
                               f"{f' ({physical})' if physical else ''} is "
                               f"{port.values[int(bad[0])]} at t = {t:.6g} s")
        return Verdict("diverged", t, "", f"outputs overflow at t = {t:.6g} s")

    def _touchdown(self, t: float) -> Verdict | None:
        """``touchdown`` if a journal on the bus is beyond the clearance at ``t`` (s)."""
        a = journal_beyond_clearance(self._bus, self._journals, self.settings.clearance_m)
        return self._touchdown_verdict(a, t) if a >= 0 else None

    def _touchdown_verdict(self, a: int, t: float) -> Verdict:
        ix, iy = self._journals[a]
        return touchdown_verdict(a, t, math.hypot(self._bus[ix], self._bus[iy]),
                                 self.settings.clearance_m)
