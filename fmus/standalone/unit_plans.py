"""What each unit's standalone FMU computes: its configurations, from the Python units.

For every configuration of a unit (the AMB's three force laws, the rotor's two
couplings) the Python unit is set up and initialised exactly as the pythonfmu FMU does it
(and the rotor started at a nominal step), and the arguments of the entry kernels it
calls — :func:`fmus.rotor_unit_kernel.rotor_unit_start` / ``rotor_unit_step``,
:func:`amb_nmcm.circuit_tangent.bearing_outputs`, :func:`amb_nmcm.linear_law.linear_outputs`,
:func:`amb_nmcm.fem_map_kernel.fem_map_outputs`,
:func:`fmus.controller_unit_kernel.controller_unit_start` / ``controller_unit_step`` —
become the configuration's buffers (:mod:`.model_data`). Scalars the FMU must take from the
host are marked: the clock (:class:`Clock`), a parameter the kernels honour at run time
(:class:`FromVariable`), a one-element array passed as a scalar (:class:`AsScalar`).
Nothing here is physics: the numbers are the units' own.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from fmus.amb_unit import AMBUnit
from fmus.controller_unit import ControllerUnit
from fmus.dual_rotor_unit import DualRotorUnit
from fmus.model_description import DEFAULT_STEP_S
from fmus.ports import CoSimUnit
from fmus.standalone.model_data import Buffer, Configuration, Entry, Variable, buffer_dtype

__all__ = ["CONFIGURATION_KEYS", "HONOURED", "UNITS", "AsScalar", "Clock", "FromVariable",
           "KernelTable", "Scalar", "configurations", "variables"]


@dataclass(frozen=True)
class Scalar:
    """A constant scalar argument (its dtype: float64, int64, bool)."""

    value: float | int | bool
    dtype: str


@dataclass(frozen=True)
class AsScalar:
    """A one-element array (shared with another entry) passed as a scalar."""

    array: np.ndarray


@dataclass(frozen=True)
class FromVariable:
    """A scalar argument taken from a parameter when initialisation ends."""

    name: str
    dtype: str


@dataclass(frozen=True)
class Clock:
    """A scalar argument the FMI layer sets: ``time``, ``step`` or ``start_time`` (s)."""

    role: str


class KernelTable:
    """The entry kernels of one FMU, each with one argument signature, in index order."""

    def __init__(self) -> None:
        self.entries: list[dict[str, object]] = []

    def index(self, kernel: Callable[..., Any], signature: list[dict[str, object]]) -> int:
        py = getattr(kernel, "py_func", kernel)
        name = f"{py.__module__}:{py.__name__}"
        for k, e in enumerate(self.entries):
            if e["kernel"] == name and e["args"] == signature:
                return k
        self.entries.append({"symbol": f"msds_entry_{len(self.entries)}", "kernel": name,
                             "args": signature})
        return len(self.entries) - 1


#: A scalar argument's dtype name -> its numpy dtype.
_NUMPY_DTYPES = {"float64": np.float64, "int64": np.int64, "bool": np.bool_}


class _Buffers:
    """The buffers of one configuration, each array once (by identity)."""

    def __init__(self, unit: CoSimUnit) -> None:
        self.unit = unit
        self.buffers: list[Buffer] = []
        self._by_id: dict[int, int] = {}
        self._keep: list[object] = []

    def _add(self, buffer: Buffer, key: object | None = None) -> int:
        if key is not None:
            if id(key) in self._by_id:
                return self._by_id[id(key)]
            self._by_id[id(key)] = len(self.buffers)
            self._keep.append(key)
        self.buffers.append(buffer)
        return len(self.buffers) - 1

    def argument(self, value: object) -> tuple[int, bool, dict[str, object]]:
        """(buffer index, scalar?, wrapper type) of one kernel argument."""
        unit = self.unit
        if isinstance(value, np.ndarray):
            if value is unit.real:
                return (self._add(Buffer("values", np.zeros(len(unit.ports))), value), False,
                        {"dtype": "float64", "ndim": 1})
            if not value.flags.c_contiguous:
                raise ValueError("a kernel argument array is not C-contiguous")
            for other in self._keep:
                if (isinstance(other, np.ndarray) and other is not value
                        and np.shares_memory(other, value)):
                    raise ValueError("two kernel argument arrays share memory")
            return (self._add(Buffer("data", value.copy()), value), False,
                    {"dtype": buffer_dtype(value), "ndim": value.ndim})
        if isinstance(value, AsScalar):
            index = self._add(Buffer("data", value.array.copy()), value.array)
            return index, True, {"dtype": buffer_dtype(value.array), "ndim": 0}
        if isinstance(value, FromVariable):
            vr = unit.value_reference(value.name)
            array = np.zeros(1, dtype=_NUMPY_DTYPES[value.dtype])
            return (self._add(Buffer("variable", array, vr)), True,
                    {"dtype": value.dtype, "ndim": 0})
        if isinstance(value, Clock):
            return (self._add(Buffer(value.role, np.zeros(1))), True,
                    {"dtype": "float64", "ndim": 0})
        if isinstance(value, Scalar):
            array = np.array([value.value], dtype=_NUMPY_DTYPES[value.dtype])
            return self._add(Buffer("data", array)), True, {"dtype": value.dtype, "ndim": 0}
        if isinstance(value, bool | np.bool_):
            return self.argument(Scalar(bool(value), "bool"))
        if isinstance(value, int | np.integer):
            return self.argument(Scalar(int(value), "int64"))
        if isinstance(value, float | np.floating):
            return self.argument(Scalar(float(value), "float64"))
        raise TypeError(f"unsupported kernel argument {value!r}")


def _entry(table: KernelTable, buffers: _Buffers, kernel: Callable[..., Any] | None,
           args: tuple, status_text: dict[int, str] | None = None) -> Entry | None:
    if kernel is None:
        return None
    parts = [buffers.argument(a) for a in args]
    index = table.index(kernel, [p[2] for p in parts])
    return Entry(index, tuple((p[0], p[1]) for p in parts), dict(status_text or {}))


#: Parameters each configuration sets itself (they select the configuration).
CONFIGURATION_KEYS = {"DualRotor": ("amb_coupling",), "AMB": ("model",), "Controller": ()}
#: Parameters the kernels read when initialisation ends (:class:`FromVariable`): honoured
#: at run time, so not part of what a build is computed for.
HONOURED = {"DualRotor": ("newmark_gamma", "newmark_beta", "substeps", "speed_tolerance"),
            "AMB": ("tangent_tolerance_m", "tangent_tolerance_a"), "Controller": ()}

Parameters = dict[str, float | int | bool | str]


def variables(unit_class: type[CoSimUnit], parameters: Parameters | None = None
              ) -> list[Variable]:
    """The FMI variables of a unit, in value-reference order (as its pythonfmu FMU), the
    start values of ``parameters`` (name -> value) replaced."""
    parameters = parameters or {}
    return [Variable(p.name, p.kind, p.causality, p.fmi_variability,
                     parameters.get(p.name, p.start)) for p in unit_class.ports]


def _new(unit_class: type[CoSimUnit], parameters: Parameters) -> CoSimUnit:
    unit = unit_class()
    for name, value in parameters.items():
        unit.set(name, value)
    return unit


def _replace(args: tuple, at: int, value: object) -> tuple:
    return args[:at] + (value,) + args[at + 1:]


# ---- the units ----------------------------------------------------------------------

_OPERATING_POINT = {1: "a journal position or control current is not finite",
                    2: "the journal touches the bearing: its eccentricity reaches the air gap"}


def _amb(table: KernelTable, model: str, parameters: Parameters) -> Configuration:
    from amb_nmcm.circuit_tangent import bearing_outputs
    from amb_nmcm.fem_map_kernel import fem_map_outputs
    from amb_nmcm.linear_law import linear_outputs

    unit = _new(AMBUnit, parameters)
    unit.set("model", model)
    unit.initialise(0.0, None)
    buffers = _Buffers(unit)
    tolerances = (FromVariable("tangent_tolerance_m", "float64"),
                  FromVariable("tangent_tolerance_a", "float64"))
    law = unit.law
    if model == "nmcm":
        kernel, args = bearing_outputs, (unit.real, unit._in_idx, unit._out_idx,
                                         law._constants, np.zeros_like(unit._tangent),
                                         *tolerances)
    elif model == "linear":
        kernel, args = linear_outputs, (unit.real, unit._in_idx, unit._out_idx,
                                        *law.kernel_constants())
    else:
        kernel, args = fem_map_outputs, (unit.real, unit._in_idx, unit._out_idx,
                                         *law.kernel_arrays())
    texts = dict(_OPERATING_POINT)
    if model == "fem-map":
        texts[3] = "the operating point is outside the FEM force table (|x| <= 0.6 g0, |i| <= 3 A)"
    entry = _entry(table, buffers, kernel, args, texts)
    calculated = {unit.value_reference(n): float(unit.get(n)) for n in ("k_i", "k_s")}
    return Configuration(f"model = {model}", {unit.value_reference("model"): model}, False,
                         calculated, tuple(buffers.buffers), (entry, None, entry))


def _controller(table: KernelTable, parameters: Parameters) -> Configuration:
    from fmus.controller_unit_kernel import controller_unit_start, controller_unit_step

    unit = _new(ControllerUnit, parameters)
    unit.initialise(0.0, None)
    buffers = _Buffers(unit)
    unit._counter[:] = 0
    init = _entry(table, buffers, controller_unit_start, unit.start_arguments())
    step_args = unit.step_arguments(0.0, DEFAULT_STEP_S)
    step_args = step_args[:10] + (Clock("start_time"), step_args[11], Clock("time"),
                                  Clock("step"))
    step = _entry(table, buffers, controller_unit_step, step_args)
    return Configuration("pid", {}, False, {}, tuple(buffers.buffers), (init, None, step))


def _rotor(table: KernelTable, coupling: str, parameters: Parameters) -> Configuration:
    from fmus.rotor_unit_kernel import STATUS_TEXT, rotor_unit_start, rotor_unit_step

    unit = _new(DualRotorUnit, parameters)
    unit.set("amb_coupling", coupling)
    unit.initialise(0.0, None)
    unit.do_step(0.0, DEFAULT_STEP_S)  # builds the stepper and the kernels' arrays
    start_args, step_args = unit._start_args, unit._kernel_args
    step_out = start_args[-1]
    buffers = _Buffers(unit)
    names = list(inspect.signature(rotor_unit_start.py_func).parameters)
    assert names[22:] == ["macro_step_s", "substeps", "gamma", "beta", "speed_tolerance",
                          "step_out"], names
    start_args = (*start_args[:22], Clock("step"), FromVariable("substeps", "int64"),
                  FromVariable("newmark_gamma", "float64"),
                  FromVariable("newmark_beta", "float64"),
                  FromVariable("speed_tolerance", "float64"), step_out)
    start = _entry(table, buffers, rotor_unit_start, start_args, STATUS_TEXT)
    h_at = list(inspect.signature(rotor_unit_step.py_func).parameters).index("h")
    step_args = _replace(step_args, h_at, AsScalar(step_out))
    step_args = _replace(step_args, h_at + 1, FromVariable("substeps", "int64"))
    step = _entry(table, buffers, rotor_unit_step, step_args, STATUS_TEXT)
    return Configuration(f"amb_coupling = {coupling}",
                         {unit.value_reference("amb_coupling"): coupling}, True, {},
                         tuple(buffers.buffers), (None, start, step))


#: Model identifier -> (unit class, configurations builder).
UNITS: dict[str, tuple[type[CoSimUnit],
                       Callable[[KernelTable, Parameters], list[Configuration]]]] = {
    "DualRotor": (DualRotorUnit,
                  lambda t, p: [_rotor(t, c, p) for c in ("jacobian", "force")]),
    "AMB": (AMBUnit, lambda t, p: [_amb(t, m, p) for m in ("nmcm", "linear", "fem-map")]),
    "Controller": (ControllerUnit, lambda t, p: [_controller(t, p)]),
}


def configurations(model_identifier: str, parameters: Parameters | None = None
                   ) -> tuple[list[Configuration], KernelTable]:
    """The configurations of one FMU and its kernel table; ``parameters`` (name ->
    value) are set on the unit first: the values the model data are computed for."""
    table = KernelTable()
    unit_class, build = UNITS[model_identifier]
    keys = CONFIGURATION_KEYS[model_identifier]
    fixed = {k: v for k, v in (parameters or {}).items() if k not in keys}
    configs = build(table, fixed)
    names = [p.name for p in unit_class.ports]
    read = {names[b.source_vr] for c in configs for b in c.buffers if b.role == "variable"}
    if read != set(HONOURED[model_identifier]):  # the table above must say what is read
        raise RuntimeError(f"{model_identifier}: the kernels read {sorted(read)}, HONOURED "
                           f"says {sorted(HONOURED[model_identifier])}")
    return configs, table
