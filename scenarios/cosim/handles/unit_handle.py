"""What the master drives: the unit interface, and a unit class run in process.

Every way of running a unit (an FMU through fmpy,
:class:`~scenarios.cosim.fmi.fmu_handle.FMUHandle`; the unit class in process,
:class:`NativeHandle`; an external controller over UDP,
:class:`~scenarios.cosim.udp.controller_handle.UDPControllerHandle`) offers the same
small interface (:class:`UnitHandle`), addressed by value reference, so the master
algorithm is written once; a failing call raises :class:`UnitCallError` naming the
unit, the call, the status and the simulation time.

Errors keep their cause: the :class:`UnitCallError` is raised ``from`` the exception the
unit raised (in process) or that fmpy raised (an FMU), so its traceback chain, printed by
``msds --debug``, reaches the unit's own code; an FMU's log messages ride along as the
error's notes. Its message, one line for people, is derived from that cause
(:func:`cause_line`).

Hot path: :meth:`UnitHandle.set_real` / :meth:`UnitHandle.get_real` take an index
array prepared once (:meth:`UnitHandle.real_port`) and a float64 buffer; the FMU
handle passes ctypes views of those buffers, so a macro step allocates nothing
on the master's side.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from fmus.ports import CoSimUnit

__all__ = [
    "NativeHandle",
    "cause_line",
    "RealPort",
    "UnitCallError",
    "UnitHandle",
    "VariableInfo",
]


def cause_line(exc: BaseException) -> str:
    """One line for people from an exception: its message, led by its type's name when
    that is a built-in one (``ZeroDivisionError: float division by zero``; the project's
    own errors name the field or the unit in their message), or the type's name alone.

    Parameters
    ----------
    exc : BaseException
        The cause (e.g. what a unit's ``do_step`` raised).
    """
    text = " | ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    kind = type(exc)
    if not text:
        return kind.__name__
    return f"{kind.__name__}: {text}" if kind.__module__ == "builtins" else text


class UnitCallError(RuntimeError):
    """A unit failed: names the unit, the call, the status and the time.

    ``verdict_status`` is the run's verdict when it ends on this error (``failed``;
    a subclass may carry its own, e.g. ``controller lost``). ``log``: the unit's log
    messages up to the failure (an FMU's), kept as the error's notes (shown with its
    traceback, not in its one-line message).
    """

    verdict_status = "failed"

    def __init__(self, unit: str, function: str, status: str, time_s: float, detail: str = "",
                 log: tuple[str, ...] = ()):
        where = f"at t = {time_s:.6g} s" if math.isfinite(time_s) else "before the first step"
        text = f"unit {unit!r}: {function} returned {status} {where}"
        detail = " | ".join(line.strip() for line in detail.splitlines() if line.strip())
        super().__init__(f"{text}: {detail}" if detail else text)
        self.unit, self.function, self.status, self.time_s = unit, function, status, time_s
        self.log = tuple(log)
        for message in self.log:
            self.add_note(f"{unit} log: {message}")


@dataclass(frozen=True)
class VariableInfo:
    """What the master needs to know of one variable."""

    name: str
    value_reference: int
    kind: str
    causality: str
    unit: str


class RealPort:
    """Prepared index array + value buffer for repeated get/set of Real variables.

    ``values`` may be given: a contiguous float64 view (the master's bus), which the
    port then reads and writes in place.
    """

    def __init__(self, value_references: list[int], values: np.ndarray | None = None) -> None:
        self.vr = np.asarray(value_references, dtype=np.uintc)
        self.index = self.vr.astype(np.intp)
        if values is None:
            values = np.zeros(len(value_references))
        elif values.shape != (len(value_references),) or not values.flags.c_contiguous:
            raise ValueError("RealPort values must be a contiguous array of one value per "
                             "value reference")
        self.values = values
        self.n = len(value_references)
        self.c_vr = (ctypes.c_uint * self.n).from_buffer(self.vr) if self.n else None
        self.c_values = (ctypes.c_double * self.n).from_buffer(self.values) if self.n else None


class UnitHandle(Protocol):
    """A unit the master can drive."""

    name: str
    variables: dict[str, VariableInfo]
    time_s: float

    def set_parameters(self, values: dict[str, Any]) -> None: ...
    def start(self, start_time_s: float) -> None: ...
    def exit_initialization(self) -> None: ...
    def set_real(self, port: RealPort) -> None: ...
    def get_real(self, port: RealPort) -> None: ...
    def do_step(self, time_s: float, step_s: float) -> None: ...
    def close(self) -> None: ...


class NativeHandle:
    """A :class:`~fmus.ports.CoSimUnit` run in process, same calls as an FMU."""

    def __init__(self, name: str, unit: CoSimUnit) -> None:
        self.name = name
        self.unit = unit
        self.time_s = math.nan
        self._start = 0.0
        self.variables = {
            p.name: VariableInfo(p.name, vr, p.kind, p.causality, p.unit)
            for vr, p in enumerate(unit.ports)
        }

    def _fail(self, function: str, exc: Exception) -> UnitCallError:
        """The error to raise ``from exc`` (which keeps the unit's traceback)."""
        return UnitCallError(self.name, function, "error", self.time_s, cause_line(exc))

    def set_parameters(self, values: dict[str, Any]) -> None:
        """Set parameters by name before initialisation."""
        for key, value in values.items():
            self.unit.set(key, value)

    def start(self, start_time_s: float) -> None:
        """Setup experiment and enter initialisation (nothing to do in process)."""
        self._start = float(start_time_s)

    def exit_initialization(self) -> None:
        """Build the unit's model: :meth:`CoSimUnit.initialise`."""
        try:
            self.unit.initialise(self._start, None)
        except Exception as exc:  # a unit's failure is reported with its name and call
            raise self._fail("exitInitializationMode", exc) from exc
        self.time_s = self._start

    def set_real(self, port: RealPort) -> None:
        """Write ``port.values`` to the unit's variables ``port.index``."""
        self.unit.real[port.index] = port.values

    def get_real(self, port: RealPort) -> None:
        """Read the unit's variables ``port.index`` into ``port.values``."""
        self.unit.real.take(port.index, out=port.values)

    def get_value(self, name: str) -> Any:
        """Any variable by name (e.g. a calculated parameter)."""
        return self.unit.get(name)

    def do_step(self, time_s: float, step_s: float) -> None:
        """One communication step."""
        try:
            self.unit.do_step(time_s, step_s)
        except Exception as exc:
            raise self._fail("doStep", exc) from exc
        self.time_s = time_s + step_s

    def close(self) -> None:
        """Nothing to free in process."""
