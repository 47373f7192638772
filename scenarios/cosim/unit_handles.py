"""The two ways the master runs a unit: an FMU through fmpy, or the unit class in process.

Both offer the same small interface (:class:`UnitHandle`), addressed by value
reference, so the master algorithm is written once. Every FMI call goes through
:meth:`FMUHandle._call`, the one place where a failing status becomes a
:class:`UnitCallError` naming the unit, the FMI function, the status, the
simulation time and the last message the FMU logged.

Hot path: :meth:`UnitHandle.set_real` / :meth:`UnitHandle.get_real` take an index
array prepared once (:meth:`UnitHandle.real_port`) and a float64 buffer; the FMU
handle passes ctypes views of those buffers, so a macro step allocates nothing
on the master's side.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from fmpy.fmi1 import FMICallException

from fmus.ports import CoSimUnit

__all__ = [
    "FMUHandle",
    "NativeHandle",
    "RealPort",
    "UnitCallError",
    "UnitHandle",
    "VariableInfo",
]


class UnitCallError(RuntimeError):
    """A unit failed: names the unit, the call, the status and the time.

    ``verdict_status`` is the run's verdict when it ends on this error (``failed``;
    a subclass may carry its own, e.g. ``controller lost``).
    """

    verdict_status = "failed"

    def __init__(self, unit: str, function: str, status: str, time_s: float, detail: str = ""):
        where = f"at t = {time_s:.6g} s" if math.isfinite(time_s) else "before the first step"
        text = f"unit {unit!r}: {function} returned {status} {where}"
        detail = " | ".join(line.strip() for line in detail.splitlines() if line.strip())
        super().__init__(f"{text}: {detail}" if detail else text)
        self.unit, self.function, self.status, self.time_s = unit, function, status, time_s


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
        return UnitCallError(self.name, function, "error", self.time_s, str(exc))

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


_STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")


def _raise_status(function: str, status: int) -> None:
    """Raise fmpy's exception for a failing status (handled by ``FMUHandle._call``)."""
    raise FMICallException(function=function, status=status)


class FMUHandle:
    """An FMI 2.0 co-simulation FMU instance through fmpy's :class:`FMU2Slave`.

    Parameters
    ----------
    name : str
        Instance name (the unit's name in the system description).
    path : Path
        The ``.fmu`` file.
    model_description : fmpy.model_description.ModelDescription
        Its model description (read once by the caller, who checked it is FMI 2.0
        co-simulation).
    """

    def __init__(self, name: str, path: Path, model_description: Any) -> None:
        from fmpy import extract
        from fmpy.fmi2 import (
            FMU2Slave,
            defaultCallbacks,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        self.name = name
        #: the FMU file (.fmu)
        self.path = Path(path)
        self.time_s = math.nan
        self.messages: list[str] = []
        md = model_description
        self.variables = {
            v.name: VariableInfo(v.name, v.valueReference, v.type, v.causality, v.unit or "")
            for v in md.modelVariables
        }
        self._unzip = Path(extract(str(path)))
        self._callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.logger = self._logger
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=str(self._unzip),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self._instantiated = False
        self._failed_status = 0
        self._call("fmi2Instantiate", self.fmu.instantiate, False, self._callbacks, True)
        self._instantiated = True
        # the hot path calls the library's functions directly (fmpy set their argtypes)
        # and checks the status in _check, without fmpy's per-call Python wrapper
        self._component = self.fmu.component
        self._set_real = self.fmu.dll.fmi2SetReal
        self._get_real = self.fmu.dll.fmi2GetReal
        self._do_step = self.fmu.dll.fmi2DoStep

    def _log(self, env: Any, instance: bytes, status: int, category: bytes, message: bytes) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        self.messages.append(text)
        del self.messages[:-20]

    def _check(self, function: str, status: int) -> None:
        """A status above fmi2Warning from a direct call raises :class:`UnitCallError`."""
        if status > 1:
            self._call(function, _raise_status, function, status)

    def _call(self, function: str, call: Any, *args: Any) -> Any:
        """Run ``call(*args)``, one FMI call; a failing status raises :class:`UnitCallError`."""
        try:
            return call(*args)
        except FMICallException as exc:
            status = _STATUS[exc.status] if 0 <= exc.status < len(_STATUS) else str(exc.status)
            self._failed_status = max(self._failed_status, exc.status)
            detail = self.messages[-1] if self.messages else ""
            raise UnitCallError(self.name, exc.function, status, self.time_s, detail) from None
        except Exception as exc:  # fmpy raises plain Exception when instantiation fails
            detail = self.messages[-1] if self.messages else str(exc)
            raise UnitCallError(self.name, function, "error", self.time_s, detail) from None

    def set_parameters(self, values: dict[str, Any]) -> None:
        """Set parameters by name (typed by the model description)."""
        fmu = self.fmu
        setters = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Enumeration": fmu.setInteger,
                   "Boolean": fmu.setBoolean, "String": fmu.setString}
        for key, value in values.items():
            info = self.variables[key]
            setter = setters[info.kind]
            self._call("fmi2Set" + info.kind, setter, [info.value_reference], [value])

    def start(self, start_time_s: float) -> None:
        """setupExperiment and enterInitializationMode."""
        self._start = float(start_time_s)
        self._call("fmi2SetupExperiment", self.fmu.setupExperiment, None, self._start)
        self._call("fmi2EnterInitializationMode", self.fmu.enterInitializationMode)

    def exit_initialization(self) -> None:
        """exitInitializationMode."""
        self._call("fmi2ExitInitializationMode", self.fmu.exitInitializationMode)
        self.time_s = self._start

    def set_real(self, port: RealPort) -> None:
        """fmi2SetReal of ``port.values`` (no allocation)."""
        if port.n:
            self._check("fmi2SetReal",
                        self._set_real(self._component, port.c_vr, port.n, port.c_values))

    def get_real(self, port: RealPort) -> None:
        """fmi2GetReal into ``port.values`` (no allocation)."""
        if port.n:
            self._check("fmi2GetReal",
                        self._get_real(self._component, port.c_vr, port.n, port.c_values))

    def get_value(self, name: str) -> Any:
        """Any variable by name (e.g. a calculated parameter)."""
        info = self.variables[name]
        getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                  "Boolean": self.fmu.getBoolean, "String": self.fmu.getString}[info.kind]
        return self._call("fmi2Get" + info.kind, getter, [info.value_reference])[0]

    def do_step(self, time_s: float, step_s: float) -> None:
        """fmi2DoStep."""
        self._check("fmi2DoStep", self._do_step(self._component, time_s, step_s, 1))
        self.time_s = time_s + step_s

    def close(self) -> None:
        """Terminate, free the instance and remove the extracted folder (never raises).

        FMI 2.0 allows no call on an instance after ``fmi2Fatal`` and only freeing it
        after ``fmi2Error``; such an instance is dropped (its library stays loaded), which
        also spares pythonfmu 0.7 a double release of its objects.
        """
        if self._instantiated:
            if self._failed_status < 3:
                with contextlib.suppress(Exception):  # a failed unit may refuse to terminate
                    self.fmu.terminate()
            if self._failed_status < 4:
                with contextlib.suppress(Exception):
                    self.fmu.freeInstance()
            self._instantiated = False
        shutil.rmtree(self._unzip, ignore_errors=True)
