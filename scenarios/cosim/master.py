r"""Fixed-step co-simulation master: Gauss-Seidel or Jacobi over any :class:`UnitHandle`.

Time is :math:`t_k = t_0 + k h` from the integer step counter. At each
communication point the master

1. evaluates the operation signals (speeds, load) at :math:`t_k`;
2. **Gauss-Seidel** (default): for each unit in ``order``, copies into its inputs
   the newest outputs of the units feeding it, calls ``doStep(t_k, h)`` and reads
   its outputs -- with the order rotor -> controller -> AMBs the controller samples
   the displacements at :math:`t_{k+1}` and the AMB forces for the next step use
   the displacement and current at :math:`t_{k+1}`;
   **Jacobi**: copies every input from the outputs at :math:`t_k`, then steps all
   units;
3. supervises: a NaN or infinite output ends the run (verdict ``diverged``, the
   unit, variable and time named); a journal beyond the touchdown clearance ends
   it (``touchdown``); a control current held at its limit longer than the hold
   time is recorded (``current saturated``, the run goes on);
4. records every ``record_every``-th point into a preallocated
   :class:`~scenarios.cosim.recorder.Recorder` (all outputs but those the system
   description's ``[recording] exclude`` names).

Initialisation is one Gauss-Seidel pass in ``order``: each unit leaves
initialisation mode with the outputs of the units before it as inputs.
Connections are resolved once into index arrays and buffers; a macro step makes
no allocation on the master's side.
"""

from __future__ import annotations

import fnmatch
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from scenarios.cosim.recorder import Recorder, TimeSeries
from scenarios.cosim.system_description import (
    OPERATION_SIGNALS,
    SystemDescription,
    connection_pairs,
)
from scenarios.cosim.unit_handles import RealPort, UnitCallError, UnitHandle

__all__ = ["CoSimulation", "MasterResult", "MasterSettings", "SignalSource", "Verdict"]

SignalSource = Callable[[float, np.ndarray], None]
"""Fills ``out`` = [omega_inner, omega_outer, load_force] at time t (s)."""


@dataclass(frozen=True)
class MasterSettings:
    """Settings of the master algorithm.

    Parameters
    ----------
    step_s : float
        Communication step h (s).
    n_steps : int
        Steps to take.
    record_every : int
        Record every n-th communication point.
    coupling : {"gauss-seidel", "jacobi"}
        Coupling scheme.
    order : tuple of str
        Unit order.
    clearance_m : float
        Touchdown clearance of the journals (m).
    current_limit_a : float
        Control current limit (A).
    saturation_hold_s : float
        Time at the limit that counts as saturation (s).
    start_time_s : float
        t0 (s).
    """

    step_s: float
    n_steps: int
    record_every: int
    coupling: str
    order: tuple[str, ...]
    clearance_m: float
    current_limit_a: float
    saturation_hold_s: float
    start_time_s: float = 0.0


@dataclass(frozen=True)
class Verdict:
    """How a run ended.

    Attributes
    ----------
    status : str
        ``stable``, ``touchdown``, ``current saturated``, ``diverged`` or ``failed``.
    time_s : float or None
        When it was decided (s).
    where : str
        The AMB, unit or variable concerned.
    message : str
        One line for people.
    """

    status: str
    time_s: float | None = None
    where: str = ""
    message: str = ""

    def to_dict(self) -> dict[str, object]:
        """JSON-ready."""
        return {"status": self.status, "time_s": self.time_s, "where": self.where,
                "message": self.message}


@dataclass(frozen=True)
class MasterResult:
    """Recorded series, verdict and cost of a run."""

    series: TimeSeries
    verdict: Verdict
    steps: int
    wall_time_s: float

    @property
    def macro_step_us(self) -> float:
        """Wall time per communication step (µs)."""
        return 1e6 * self.wall_time_s / max(self.steps, 1)


class _Route:
    """Copies outputs of one source into a unit's input buffer."""

    def __init__(self, source: RealPort, src_idx: list[int], dst_idx: list[int]) -> None:
        self.source = source
        self.src = np.asarray(src_idx, dtype=np.intp)
        self.dst = np.asarray(dst_idx, dtype=np.intp)
        self.buffer = np.zeros(len(src_idx))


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
        self.outputs: dict[str, RealPort] = {}
        self.output_names: dict[str, list[str]] = {}
        for name, h in handles.items():
            spec = system.units[name]
            reverse = {v: k for k, v in spec.variables.items()}
            outs = [v for v in h.variables.values()
                    if v.causality == "output" and v.kind == "Real"]
            self.outputs[name] = RealPort([v.value_reference for v in outs])
            self.output_names[name] = [reverse.get(v.name, v.name) for v in outs]
        self.outputs["operation"] = RealPort(list(range(len(OPERATION_SIGNALS))))
        self.output_names["operation"] = list(OPERATION_SIGNALS)
        self.inputs: dict[str, RealPort] = {}
        self.routes: dict[str, list[_Route]] = {}
        self._resolve()
        offsets, n = {}, 0
        for unit in ("operation", *settings.order):
            offsets[unit] = n
            n += self.outputs[unit].n
        self._row = np.zeros(n)
        self._row_parts = [self.outputs[u].values for u in ("operation", *settings.order)]

        def column(endpoint: str) -> int:
            unit, index = self._locate(endpoint)
            return offsets[unit] + index

        self._journals = [(column(x), column(y)) for x, y in system.journals]
        self._currents = [(column(x), column(y)) for x, y in system.currents]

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

    def _resolve(self) -> None:
        targets: dict[str, list[tuple[int, str, int]]] = {n: [] for n in self.handles}
        pairs, self.skipped_connections = connection_pairs(self.system, self._exists)
        for (src_unit, src_var), (dst_unit, dst_var) in pairs:
            if src_unit == "operation":
                src_index = self.output_names["operation"].index(src_var)
            else:
                src_index = self._locate(f"{src_unit}.{src_var}")[1]
            vr = self._variable(dst_unit, dst_var, "input")
            targets[dst_unit].append((vr, src_unit, src_index))
        for unit, items in targets.items():
            port = RealPort([vr for vr, _, _ in items])
            self.inputs[unit] = port
            groups: dict[str, tuple[list[int], list[int]]] = {}
            for k, (_, src_unit, src_index) in enumerate(items):
                src, dst = groups.setdefault(src_unit, ([], []))
                src.append(src_index)
                dst.append(k)
            self.routes[unit] = [_Route(self.outputs[s], src, dst)
                                 for s, (src, dst) in groups.items()]

    def _gather(self, unit: str) -> None:
        values = self.inputs[unit].values
        for route in self.routes[unit]:
            route.source.values.take(route.src, out=route.buffer)
            values[route.dst] = route.buffer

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

    def run(self, progress: Callable[[int], None] | None = None) -> MasterResult:
        """Initialise and step to the end (or to a verdict); never leaves units open.

        Parameters
        ----------
        progress : callable, optional
            Called with the number of steps done, every 1000 steps.
        """
        s = self.settings
        h, t0 = s.step_s, s.start_time_s
        names, units = self.channels()
        recorded = np.array([k for k, name in enumerate(names) if not any(
            fnmatch.fnmatchcase(name, pattern) for pattern in self.system.unrecorded)],
            dtype=np.intp)
        recorder = Recorder([names[k] for k in recorded], [units[k] for k in recorded],
                            s.n_steps // s.record_every + 1)
        row, row_parts = self._row, self._row_parts
        order = [(u, self.handles[u], self.inputs[u], self.outputs[u]) for u in s.order]
        ops = self.outputs["operation"].values
        jacobi = s.coupling == "jacobi"
        verdict: Verdict | None = None
        saturated_since = [math.nan] * len(self._currents)
        saturation: Verdict | None = None
        k = 0
        wall0 = time.perf_counter()
        try:
            self.signals(t0, ops)
            for unit, handle, inputs, outputs in order:
                self._gather(unit)
                handle.set_real(inputs)
                handle.exit_initialization()
                handle.get_real(outputs)
            np.concatenate(row_parts, out=row)
            np.take(row, recorded, out=recorder.row_buffer)
            recorder.commit(t0)
            for k in range(1, s.n_steps + 1):
                t = t0 + (k - 1) * h
                self.signals(t, ops)
                if jacobi:
                    for unit, handle, inputs, _ in order:
                        self._gather(unit)
                        handle.set_real(inputs)
                    for _, handle, _, _ in order:
                        handle.do_step(t, h)
                    for _, handle, _, outputs in order:
                        handle.get_real(outputs)
                else:
                    for unit, handle, inputs, outputs in order:
                        self._gather(unit)
                        handle.set_real(inputs)
                        handle.do_step(t, h)
                        handle.get_real(outputs)
                        if not math.isfinite(outputs.values.sum()):
                            break  # a NaN goes no further than the unit that made it
                t_end = t0 + k * h
                np.concatenate(row_parts, out=row)
                verdict = self._non_finite(t_end) or self._supervise(t_end, saturated_since)
                if verdict is not None and verdict.status == "current saturated":
                    saturation = saturation or verdict
                    verdict = None
                if k % s.record_every == 0 or verdict is not None:
                    np.take(row, recorded, out=recorder.row_buffer)
                    recorder.commit(t_end)
                if verdict is not None:
                    break
                if progress is not None and k % 1000 == 0:
                    progress(k)
        except UnitCallError as exc:
            verdict = Verdict("failed", exc.time_s, exc.unit, str(exc))
        wall = time.perf_counter() - wall0
        if verdict is None:
            verdict = saturation or Verdict("stable", None, "", "no touchdown, no divergence, "
                                            "no current held at its limit")
        return MasterResult(recorder.series(), verdict, k, wall)

    def _non_finite(self, t: float) -> Verdict | None:
        """``diverged`` naming the first unit (in order) with a NaN or infinite output."""
        if math.isfinite(self._row.sum()):
            return None
        for unit in ("operation", *self.settings.order):
            port = self.outputs[unit]
            bad = np.flatnonzero(~np.isfinite(port.values))
            if bad.size:
                name = self.output_names[unit][int(bad[0])]
                return Verdict("diverged", t, f"{unit}.{name}",
                               f"unit {unit!r}: output {name} is "
                               f"{port.values[int(bad[0])]} at t = {t:.6g} s")
        return Verdict("diverged", t, "", f"outputs overflow at t = {t:.6g} s")

    def _supervise(self, t: float, saturated_since: list[float]) -> Verdict | None:
        """Verdict from the outputs at ``t`` (in :attr:`_row`), or None to go on."""
        row = self._row
        limit = self.settings.clearance_m
        for k, (ix, iy) in enumerate(self._journals, 1):
            r = math.hypot(row[ix], row[iy])
            if r > limit:
                return Verdict("touchdown", t, f"AMB {k}",
                               f"touchdown at t = {t:.4f} s on AMB {k}: journal displacement "
                               f"{r * 1e3:.3f} mm > clearance {limit * 1e3:.3f} mm")
        at_limit = self.settings.current_limit_a * (1.0 - 1e-9)
        for k, (ix, iy) in enumerate(self._currents):
            if abs(row[ix]) < at_limit and abs(row[iy]) < at_limit:
                saturated_since[k] = math.nan
                continue
            if math.isnan(saturated_since[k]):
                saturated_since[k] = t
            elif t - saturated_since[k] >= self.settings.saturation_hold_s:
                return Verdict("current saturated", t, f"AMB {k + 1}",
                               f"control current of AMB {k + 1} held at its limit "
                               f"{self.settings.current_limit_a:g} A from t = "
                               f"{saturated_since[k]:.4f} s for "
                               f"{self.settings.saturation_hold_s:g} s")
        return None
