"""An FMI 2.0 co-simulation FMU as a unit of the master, through fmpy.

Every FMI call goes through :meth:`FMUHandle._call`, the one place where a failing
status becomes a :class:`~scenarios.cosim.handles.unit_handle.UnitCallError` naming the
unit, the FMI function, the status, the simulation time and the last message the FMU
logged. The hot path (:meth:`FMUHandle.set_real`, :meth:`FMUHandle.get_real`,
:meth:`FMUHandle.do_step`) calls the library's functions directly with the ports'
ctypes views, and checks the status in :meth:`FMUHandle._check`.
"""

from __future__ import annotations

import contextlib
import math
import shutil
from pathlib import Path
from typing import Any

from fmpy.fmi1 import FMICallException

from scenarios.cosim.handles.unit_handle import (
    RealPort,
    UnitCallError,
    VariableInfo,
    cause_line,
)

__all__ = ["FMUHandle"]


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
            raise UnitCallError(self.name, exc.function, status, self.time_s, detail,
                                tuple(self.messages)) from exc
        except Exception as exc:  # fmpy raises plain Exception when instantiation fails
            detail = self.messages[-1] if self.messages else cause_line(exc)
            raise UnitCallError(self.name, function, "error", self.time_s, detail,
                                tuple(self.messages)) from exc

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
