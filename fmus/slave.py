"""The pythonfmu wrapper of a co-simulation unit: one FMI variable per port, no logic.

:class:`UnitSlave` adapts a :class:`~fmus.ports.CoSimUnit` to pythonfmu's
:class:`~pythonfmu.Fmi2Slave`. The ports are registered in table order, so value
reference ``k`` is ``unit.ports[k]``, and every getter and setter reads or writes
``unit.real[k]`` (Real) or ``unit.discrete[k]`` (Integer, Boolean, String): the FMU
runs the very code the native backend runs, on the same values.

Errors. pythonfmu (0.7) turns a Python exception raised in an FMI call into
``fmi2Fatal`` and logs ``"Fatal py exception encountered: [<call>] PyObject_CallMethod"``
and the exception's ``repr`` on a second line; the return value of
``exit_initialization_mode`` is ignored, and ``do_step`` returning ``False`` gives
``fmi2Discard`` ("step not completed, may be retried"), which a master would take for
a recoverable step failure. A unit error (a bad parameter, a changed step) is not
recoverable, so the wrapper re-raises it as :class:`UnitError`, whose ``repr`` is the
unit's message: pythonfmu returns ``fmi2Fatal``, which the FMU's binary (the shim of
:mod:`fmus.fmu_binary`) turns into ``fmi2Error`` (the error is this instance's, not
the process's), fmpy raises ``FMICallException`` naming the function, and the logger
callback receives the message, e.g.
``ControllerUnit: parameter sample_time must be finite > 0, got -1.0``.

pythonfmu 0.7 pitfalls handled here: (1) it forwards log messages, this one
included, only if the FMU was instantiated with ``loggingOn`` (fmpy:
``debug_logging=True``), so a master must instantiate so to see them; (2) a message
queued with :meth:`Fmi2Slave.log` when the exception is raised is flushed with the
exception pending, which loses the exception's text ("unknown error"), so the wrapper
never logs; (3) a master that terminates and frees the instance after ``fmi2Fatal``
would make pythonfmu release the slave's objects twice, see :func:`pin_before_raise`.
(Its exit-time use-after-free is handled by the FMU's binary, which releases
pythonfmu's interpreter state at process exit in every host, see
``tests/fmus/test_exit_heap.py``.) The FMU scripts work around two more: a
reference to the script's globals released at every instantiation, and packages
imported by another FMU from a folder deleted since.
"""

from __future__ import annotations

import ctypes
import math
import os
import sys
from collections.abc import Callable
from typing import Any, ClassVar, NoReturn
from xml.etree.ElementTree import Element

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, ScalarVariable, String

from fmus.model_description import (
    AUTHOR,
    DEFAULT_STEP_S,
    LICENSE,
    complete_model_description,
    package_version,
)
from fmus.ports import CoSimUnit, Port, UnitParameterError

__all__ = ["UnitError", "UnitSlave", "pin_before_raise"]


class UnitError(RuntimeError):
    """An error of the wrapped unit; ``repr`` is the message (pythonfmu logs the repr)."""

    def __repr__(self) -> str:
        return str(self)


_VARIABLE_TYPES: dict[str, type[ScalarVariable]] = {
    "Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}


def pin_before_raise(slave: Fmi2Slave) -> None:
    """Take one reference to ``slave``, its class and its log queue before raising.

    When an exception leaves an FMI call, pythonfmu 0.7 releases its references to
    these three objects, and releases them again in ``fmi2FreeInstance``: a master
    that terminates and frees the instance after ``fmi2Fatal`` (FMI 2.0 allows no
    further call; many masters do it anyway) would free the log queue while the
    slave still refers to it, and the garbage collector crashes later. With this
    reference taken the second release is balanced; an instance never freed leaks.
    Any pythonfmu 0.7 slave can call it just before raising out of an FMI call.
    """
    for obj in (slave, type(slave), slave.log_queue):
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))


class UnitSlave(Fmi2Slave):
    """FMI 2.0 co-simulation slave running one :class:`~fmus.ports.CoSimUnit`.

    Subclasses (one per FMU script) set :attr:`unit_class` and :attr:`model_text`;
    the class name is the FMU's model identifier.

    Parameters
    ----------
    **kwargs
        What pythonfmu passes: ``instance_name``, ``resources`` (the FMU's
        ``resources`` folder), ``visible``, ``logger``.

    Attributes
    ----------
    unit : CoSimUnit
        The wrapped unit; its ``real`` and ``discrete`` are the FMU's variables.
    start_time_s : float
        Start time given by ``fmi2SetupExperiment`` (s).
    """

    #: The unit class wrapped; set by each FMU script.
    unit_class: ClassVar[type[CoSimUnit]]
    #: Model-level description (one paragraph).
    model_text: ClassVar[str] = ""
    #: ``canHandleVariableCommunicationStepSize``.
    variable_step: ClassVar[bool] = True

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.unit = self.unit_class()
        self.start_time_s = 0.0
        self._initialised = False
        self._step_end_s: float | None = None  # end of the last step (s)
        self.author = AUTHOR
        self.license = LICENSE
        self.version = package_version()
        self.description = " ".join(self.model_text.split())
        self.default_experiment = DefaultExperiment(start_time=0.0, step_size=DEFAULT_STEP_S)
        for vr, port in enumerate(self.unit.ports):
            self.register_variable(self._variable(vr, port), nested=False)
        ports = self.unit.ports
        #: value references that fmi2GetReal / fmi2SetReal may name (Real ports; Real
        #: inputs), for the vectorised calls below
        self._real_ok = np.array([p.kind == "Real" for p in ports] + [False])
        self._input_ok = np.array([p.kind == "Real" and p.causality == "input" for p in ports]
                                  + [False])
        self._get_cache: dict[tuple[int, ...], np.ndarray | None] = {}
        self._set_cache: dict[tuple[int, ...], np.ndarray | None] = {}
        self._register_direct_values()

    # -- variables ---------------------------------------------------------------------

    def _variable(self, vr: int, port: Port) -> ScalarVariable:
        """The pythonfmu variable of one port, bound to the unit's value store."""
        unit = self.unit
        getter: Callable[[], Any]
        if port.kind == "Real":
            def getter() -> float:
                return unit.real[vr]

            def store(value: Any) -> None:
                unit.real[vr] = value
        else:
            def getter() -> Any:
                return unit.discrete[vr]

            def store(value: Any) -> None:
                unit.discrete[vr] = value

        setter = self._setter(port, store)
        return _VARIABLE_TYPES[port.kind](
            port.name, causality=Fmi2Causality[port.causality], description=port.description,
            variability=Fmi2Variability[port.fmi_variability], getter=getter, setter=setter)

    def _setter(self, port: Port, store: Callable[[Any], None]) -> Callable[[Any], None]:
        """Inputs are settable any time, parameters before initialisation, outputs never."""
        name = type(self).__name__
        if port.causality == "input":
            return store
        if port.causality == "parameter":
            def set_parameter(value: Any) -> None:
                if self._initialised:
                    self._fail(UnitError(f"{name}: parameter {port.name} is fixed; set "
                                         "it before fmi2ExitInitializationMode"))
                store(value)
            return set_parameter

        def refuse(value: Any) -> None:
            self._fail(UnitError(f"{name}: {port.causality} {port.name} cannot be set"))
        return refuse

    def _register_direct_values(self) -> None:
        """Let the FMU's binary read and write the unit's Real values itself.

        The shim (``fmus/shim``) copies fmi2GetReal / fmi2SetReal of Real variables /
        finite Real inputs straight from / into ``unit.real`` (kept, never reallocated)
        instead of calling this slave; a unit run outside that binary (pythonfmu's
        builder, another binary) is left as it is.
        """
        if self.resources is None:
            return
        binary = os.path.join(os.path.dirname(self.resources), "binaries", "linux64",
                              f"{type(self).__name__}.so")
        try:
            library = ctypes.CDLL(binary, mode=os.RTLD_NOLOAD | os.RTLD_NOW)
            register = library.msds_register_values
        except (OSError, AttributeError):
            return
        real = self.unit.real
        kinds = np.array([0 if p.kind != "Real" else 2 if p.causality == "input" else 1
                          for p in self.unit.ports], dtype=np.uint8)
        self._direct_kinds = kinds  # the binary keeps the pointer: keep the array
        register.argtypes = (ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t)
        register.restype = None
        register(real.ctypes.data, kinds.ctypes.data, real.size)

    # -- FMI calls ---------------------------------------------------------------------

    def _indices(self, vrs: list[int], allowed: np.ndarray,
                 cache: dict[tuple[int, ...], np.ndarray | None]) -> np.ndarray | None:
        """``vrs`` (FMI value references, unsigned) as an index array if every one is
        allowed, else None; checked once per distinct list (a master repeats its lists)."""
        key = tuple(vrs)
        if key in cache:
            return cache[key]
        idx: np.ndarray | None = np.asarray(vrs, dtype=np.intp)
        try:
            if not allowed[idx].all():
                idx = None
        except IndexError:
            idx = None
        if len(cache) < 64:
            cache[key] = idx
        return idx

    def get_real(self, vrs: list[int]) -> list[float]:
        """fmi2GetReal: one vectorised read of ``unit.real`` (pythonfmu's is a Python
        call per value)."""
        idx = self._indices(vrs, self._real_ok, self._get_cache)
        if idx is None:
            self._check_references(vrs, "fmi2GetReal")
            return super().get_real(vrs)  # its message for a non-Real reference
        return self.unit.real[idx].tolist()

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        """fmi2SetReal: Real inputs in one vectorised write; parameters (before
        initialisation) and refusals go through the per-variable setters."""
        idx = self._indices(vrs, self._input_ok, self._set_cache)
        if idx is None:
            self._check_references(vrs, "fmi2SetReal")
            return super().set_real(vrs, values)
        array = np.asarray(values, dtype=float)
        if not np.isfinite(array).all():
            k = int(np.flatnonzero(~np.isfinite(array))[0])
            port = self.unit.ports[int(idx[k])]
            self._fail(UnitError(f"{type(self).__name__}: input {port.name} must be finite, "
                                 f"got {float(array[k])!r}"))
        self.unit.real[idx] = array
        return None


    def _check_references(self, vrs: list[int], function: str) -> None:
        """fmi2Error naming the first value reference this FMU does not have."""
        count = len(self.unit.ports)
        for vr in vrs:
            if not 0 <= vr < count:
                self._fail(UnitParameterError(
                    f"{type(self).__name__}: {function}: unknown value reference {vr} "
                    f"(this FMU's are 0 ... {count - 1})"))

    def _fail(self, exc: BaseException) -> NoReturn:
        """Raise ``exc`` as :class:`UnitError`: pythonfmu returns fmi2Fatal, logs the text.

        The error concerns this instance only, so the FMU's binary is told to return
        fmi2Error instead (``msds_fmu_bootstrap.report_error_status``; absent when the
        slave runs outside an FMU). See :func:`pin_before_raise` for the reference taken
        first.
        """
        channel = sys.modules.get("msds_fmu_bootstrap")
        if channel is not None:
            channel.report_error_status(channel.FMI2_ERROR)
        pin_before_raise(self)
        if isinstance(exc, UnitError):
            raise exc
        text = str(exc) if isinstance(exc, UnitParameterError) else (
            f"{type(exc).__name__}: {exc}")
        raise UnitError(text) from exc

    def setup_experiment(self, start_time: float, stop_time: float | None = None,
                         tolerance: float | None = None) -> None:
        """Store the start time (s); the stop time and tolerance are not used."""
        self.start_time_s = float(start_time)

    def exit_initialization_mode(self) -> None:
        """Initialise the unit from its parameters and initial inputs."""
        try:
            self.unit.initialise(self.start_time_s, self.resources)
        except Exception as exc:  # any unit error ends the instance (see module doc)
            self._fail(exc)
        self._initialised = True

    def do_step(self, current_time: float, step_size: float) -> bool:
        """Advance the unit from ``current_time`` by ``step_size`` (s).

        Refused (fmi2Error, the reason logged): a step that is not a finite number > 0,
        and a communication point before the end of the previous step (time going
        backwards; FMI 2.0 allows it only through a saved FMU state, not offered).
        """
        name = type(self).__name__
        if not (math.isfinite(step_size) and step_size > 0.0):
            self._fail(UnitParameterError(f"{name}: doStep: communicationStepSize must be a "
                                          f"finite number > 0 s, got {step_size!r}"))
        end = self._step_end_s
        if end is not None and current_time < end - 1e-9 * max(abs(end), step_size):
            self._fail(UnitParameterError(
                f"{name}: doStep: currentCommunicationPoint {current_time!r} s is before the "
                f"end of the previous step, {end!r} s: time cannot go backwards"))
        try:
            self.unit.do_step(current_time, step_size)
        except Exception as exc:
            self._fail(exc)
        self._step_end_s = current_time + step_size
        return True

    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        """pythonfmu's model description, completed by
        :func:`fmus.model_description.complete_model_description`."""
        root = super().to_xml({} if model_options is None else model_options)
        unit = self.unit
        starts = [unit.discrete[vr] if vr in unit.discrete else float(unit.real[vr])
                  for vr in range(len(unit.ports))]
        return complete_model_description(
            root, unit.ports, starts, description=self.model_text,
            variable_step=self.variable_step)
