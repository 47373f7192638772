"""The model data of a standalone FMU: what its C layer needs, computed by the units at build.

A standalone FMU's binary holds the compiled entry kernels (:mod:`.kernel_objects`) and a
generic FMI layer (``c/fmi2_standalone.c``); everything that depends on the model (the
variables, the finite-element matrices, the NMCM constants, the PID coefficients) is in
``resources/model_data.bin``, written here from :class:`Configuration` records that
:mod:`.unit_plans` takes from the Python units after their own initialisation.

The format (little-endian; ``str`` = u32 length + UTF-8 bytes; ``value`` = f64 for a Real,
i64 for an Integer or Boolean, str for a String variable)::

    "MSDSFMU1" u32 version (1) str guid, str model_identifier
    u32 n_vars, per variable (value reference order):
        u8 type (Real 0, Integer 1, Boolean 2, String 3), u8 causality (parameter 0,
        calculatedParameter 1, input 2, output 3, local 4), u8 variability, u8 0,
        str name, value start
    u32 n_configurations, per configuration:
        str label; u32 n_keys, per key: u32 vr, value;  u32 fixed_step (0/1)
        u32 n_calculated, per value: u32 vr, f64 value
        u32 n_buffers, per buffer: u8 dtype (f64 0, i64 1, bool 2), u8 role, u8 ndim, u8 0,
            u32 source_vr, i64 shape[ndim], then for role DATA the bytes (C order)
        3 entries (init, start, step): i32 kernel (-1: none), u32 n_args,
            u32 args[n_args] (buffer index, | 0x80000000 for a scalar argument),
            u32 n_status, per status: i64 code, str text

Roles: DATA (copied into each instance), VALUES (the instance's Real values), TIME and
STEP (of ``fmi2DoStep``), START_TIME (``fmi2SetupExperiment``), VARIABLE (the value of
variable ``source_vr`` when initialisation ends: a parameter the kernels honour).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["ROLES", "Buffer", "Configuration", "Entry", "Variable", "buffer_dtype",
           "write_model_data"]

MAGIC = b"MSDSFMU1"
VERSION = 1
ROLES = {"data": 0, "values": 1, "time": 2, "step": 3, "start_time": 4, "variable": 5}
_TYPES = {"Real": 0, "Integer": 1, "Boolean": 2, "String": 3}
_CAUSALITIES = {"parameter": 0, "calculatedParameter": 1, "input": 2, "output": 3, "local": 4}
_VARIABILITIES = {"constant": 0, "fixed": 1, "tunable": 2, "discrete": 3, "continuous": 4}
_DTYPES = {"float64": 0, "int64": 1, "bool": 2}
SCALAR = 0x80000000


@dataclass(frozen=True)
class Variable:
    """One FMI variable: name, type (Real, Integer, Boolean, String), causality,
    variability and start value."""

    name: str
    type: str
    causality: str
    variability: str
    start: float | int | bool | str


@dataclass(frozen=True)
class Buffer:
    """An argument buffer of the entry kernels: ``role`` (:data:`ROLES`), the array of a
    DATA buffer (or a zero array giving dtype and shape), the variable of a VARIABLE one."""

    role: str
    array: np.ndarray
    source_vr: int = 0


@dataclass(frozen=True)
class Entry:
    """An entry kernel's call: its index in the kernel table, its arguments (buffer
    index, scalar?) and the texts of its failure statuses."""

    kernel: int
    args: tuple[tuple[int, bool], ...]
    status_text: dict[int, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Configuration:
    """The unit in one configuration: the parameter values that select it (``keys``:
    value reference -> value), whether the communication step must stay fixed, the
    calculated parameters' values, the buffers and the init, start and step entries."""

    label: str
    keys: dict[int, float | int | bool | str]
    fixed_step: bool
    calculated: dict[int, float]
    buffers: tuple[Buffer, ...]
    entries: tuple[Entry | None, Entry | None, Entry | None]


def _text(value: str) -> bytes:
    data = value.encode("utf-8")
    return struct.pack("<I", len(data)) + data


def _value(kind: str, value: float | int | bool | str) -> bytes:
    if kind == "Real":
        return struct.pack("<d", float(value))
    if kind == "String":
        return _text(str(value))
    return struct.pack("<q", int(value))


def buffer_dtype(array: np.ndarray | np.generic) -> str:
    """The model data's dtype of an array: float64, int64 (also intp) or bool."""
    if array.dtype == np.float64:
        return "float64"
    if array.dtype == np.bool_:
        return "bool"
    if array.dtype in (np.int64, np.intp):
        return "int64"
    raise TypeError(f"model data: a buffer of dtype {array.dtype} is not supported "
                    "(float64, int64, bool)")


def _buffer(buffer: Buffer) -> bytes:
    array = buffer.array
    if array.ndim < 1 or array.ndim > 4:
        raise ValueError(f"model data: a buffer must have 1-4 dimensions, got {array.ndim}")
    dtype = buffer_dtype(array)
    out = struct.pack("<BBBBI", _DTYPES[dtype], ROLES[buffer.role], array.ndim, 0,
                      buffer.source_vr)
    out += struct.pack(f"<{array.ndim}q", *array.shape)
    if buffer.role == "data":
        out += np.ascontiguousarray(array).astype(
            {"float64": "<f8", "int64": "<i8", "bool": "u1"}[dtype]).tobytes()
    return out


def _entry(entry: Entry | None) -> bytes:
    if entry is None:
        return struct.pack("<iII", -1, 0, 0)
    out = struct.pack("<iI", entry.kernel, len(entry.args))
    out += b"".join(struct.pack("<I", index | (SCALAR if scalar else 0))
                    for index, scalar in entry.args)
    out += struct.pack("<I", len(entry.status_text))
    for code, text in sorted(entry.status_text.items()):
        out += struct.pack("<q", code) + _text(text)
    return out


def write_model_data(path: Path, guid: str, model_identifier: str,
                     variables: list[Variable], configurations: list[Configuration]) -> bytes:
    """Write the model data file; returns its bytes."""
    types = [v.type for v in variables]
    out = bytearray(MAGIC + struct.pack("<I", VERSION) + _text(guid) + _text(model_identifier))
    out += struct.pack("<I", len(variables))
    for v in variables:
        out += struct.pack("<BBBB", _TYPES[v.type], _CAUSALITIES[v.causality],
                           _VARIABILITIES[v.variability], 0)
        out += _text(v.name) + _value(v.type, v.start)
    out += struct.pack("<I", len(configurations))
    for c in configurations:
        out += _text(c.label) + struct.pack("<I", len(c.keys))
        for vr, value in c.keys.items():
            out += struct.pack("<I", vr) + _value(types[vr], value)
        out += struct.pack("<II", int(c.fixed_step), len(c.calculated))
        for vr, value in c.calculated.items():
            out += struct.pack("<Id", vr, value)
        out += struct.pack("<I", len(c.buffers))
        for b in c.buffers:
            out += _buffer(b)
        for e in c.entries:
            out += _entry(e)
    data = bytes(out)
    Path(path).write_bytes(data)
    return data
