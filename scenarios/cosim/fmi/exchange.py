"""The master's exchange over FMUs in one C call per macro step.

Through fmpy, one macro step over the five FMUs of the system is fifteen ctypes calls
(``fmi2SetReal``, ``fmi2DoStep``, ``fmi2GetReal`` per unit) and the Python loop around
them: about 100 µs, more than the units' own arithmetic. :class:`FMIExchange` does the
same exchange — it walks the master's schedule
(:func:`scenarios.cosim.master.exchange_schedule.exchange_schedule`: gather the inputs
from the bus and set them, step, get the outputs into the bus, stop on a non-finite one,
in the order Gauss-Seidel or Jacobi prescribes) — in C (``exchange.c``), calling the
functions fmpy loaded, with the master's own arrays: one ctypes call per step. The
numbers are the Python loop's (the same FMI calls in the same order on the same values);
tests compare the two.

The C source is compiled once with gcc (:func:`exchange_library`) into
``$XDG_CACHE_HOME/msds-cosim/master`` (default ``~/.cache/...``) or a folder in the
temporary directory, under its SHA-256, so every later process loads it at once.
Without gcc the master keeps its Python loop (:func:`exchange_library` returns None).
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import math
import os
import uuid
from pathlib import Path
from typing import Any

import numpy as np

from fmus.fmu_bootstrap import cache_homes
from fmus.gcc import CompileError, compile_shared_library

__all__ = ["CALLS", "FMIExchange", "exchange_library"]

SOURCE = Path(__file__).with_name("exchange.c")
#: The FMI function named by the C code's ``failed_call`` (the schedule's operation code).
CALLS = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")


class _Unit(ctypes.Structure):
    """``msds_unit`` of ``exchange.c``."""

    _fields_ = [("component", ctypes.c_void_p), ("set_real", ctypes.c_void_p),
                ("get_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("n_in", ctypes.c_size_t), ("in_vr", ctypes.c_void_p),
                ("gather", ctypes.c_void_p), ("in_values", ctypes.c_void_p),
                ("n_out", ctypes.c_size_t), ("out_vr", ctypes.c_void_p),
                ("out_values", ctypes.c_void_p), ("n_clip", ctypes.c_size_t),
                ("clip_at", ctypes.c_void_p), ("clip_limit", ctypes.c_double),
                ("clip_counts", ctypes.c_void_p), ("clip_largest", ctypes.c_void_p),
                ("clip_first_t", ctypes.c_void_p)]


def _cache_folders() -> list[Path]:
    return [Path(home) / "master" for home in cache_homes()]


@functools.cache
def exchange_library() -> ctypes.CDLL | None:
    """The compiled exchange (``msds_exchange``), or None if it cannot be built here."""
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]
    for folder in _cache_folders():
        path = folder / f"fmi_exchange_{digest}.so"
        try:
            if not path.is_file():
                folder.mkdir(parents=True, exist_ok=True)
                partial = folder / f".{path.name}.{os.getpid()}.{uuid.uuid4().hex}"
                compile_shared_library(SOURCE, partial, ("-O2", "-std=gnu11", "-Wall",
                                                         "-ffp-contract=off"),
                                       libraries=("-lm",))
                os.replace(partial, path)
            lib = ctypes.CDLL(str(path))
        except (OSError, CompileError):
            continue
        lib.msds_exchange.restype = ctypes.c_int
        lib.msds_exchange.argtypes = [ctypes.POINTER(_Unit), ctypes.c_void_p, ctypes.c_int,
                                      ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                      ctypes.POINTER(ctypes.c_int),
                                      ctypes.POINTER(ctypes.c_int)]
        return lib
    return None


def _address(function: Any) -> int:
    return ctypes.cast(function, ctypes.c_void_p).value or 0


class FMIExchange:
    """The exchange of one master over its FMU handles, prepared once.

    Parameters
    ----------
    lib : ctypes.CDLL
        :func:`exchange_library`.
    handles : list of FMUHandle
        In the master's order; each with its fmpy instance.
    inputs, outputs : list of RealPort
        Each unit's input and output ports (views of ``bus``).
    gathers : list of ndarray of intp
        Each unit's bus index per input.
    bus : ndarray
        The master's bus (outputs, then inputs).
    schedule : ndarray of int32, shape (n_ops, 2)
        The step's operations ``(operation, unit)``
        (:func:`~scenarios.cosim.master.exchange_schedule.exchange_schedule`; units are
        positions in ``handles``).
    clip : tuple (position, CommandLimit, offset), optional
        The external controller's position in ``handles``, its
        :class:`~scenarios.cosim.master.command_limit.CommandLimit` (its counts are
        updated in place) and the bus column of its first output: its commands are
        clipped in C as the master's Python loop clips them.
    """

    def __init__(self, lib: ctypes.CDLL, handles: list[Any], inputs: list[Any],
                 outputs: list[Any], gathers: list[np.ndarray], bus: np.ndarray,
                 schedule: np.ndarray, clip: tuple[int, Any, int] | None = None) -> None:
        self._call = lib.msds_exchange
        self.handles = handles
        schedule = np.ascontiguousarray(schedule, dtype=np.int32)
        if schedule.ndim != 2 or schedule.shape[1] != 2 or (
                schedule.size and not 0 <= schedule[:, 1].min() <= schedule[:, 1].max()
                < len(handles)):
            raise ValueError(f"schedule: expected rows (operation, unit) with units in "
                             f"0 ... {len(handles) - 1}, got shape {schedule.shape}")
        self._schedule, self._n_ops = schedule.ctypes.data, len(schedule)
        self._keep = [bus, schedule]  # the arrays the C code points into stay alive
        self._units = (_Unit * len(handles))()
        for unit, handle, port_in, port_out, gather in zip(
                self._units, handles, inputs, outputs, gathers, strict=True):
            gather = np.ascontiguousarray(gather, dtype=np.intp)
            self._keep += [gather, port_in.vr, port_out.vr, port_in.values, port_out.values]
            unit.component = handle._component
            unit.set_real = _address(handle._set_real)
            unit.get_real = _address(handle._get_real)
            unit.do_step = _address(handle._do_step)
            unit.n_in, unit.n_out = port_in.n, port_out.n
            unit.in_vr, unit.gather = port_in.vr.ctypes.data, gather.ctypes.data
            unit.in_values = port_in.values.ctypes.data
            unit.out_vr, unit.out_values = port_out.vr.ctypes.data, port_out.values.ctypes.data
        self._clip_limit = None
        if clip is not None:
            position, limit, offset = clip
            at = np.ascontiguousarray(limit.columns - offset, dtype=np.intp)
            self._first_t = np.full(1, np.nan)
            self._clip_limit = limit
            self._keep += [at, limit.counts, limit.largest_a, self._first_t]
            unit = self._units[position]
            unit.n_clip, unit.clip_at, unit.clip_limit = at.size, at.ctypes.data, limit.limit_a
            unit.clip_counts = limit.counts.ctypes.data
            unit.clip_largest = limit.largest_a.ctypes.data
            unit.clip_first_t = self._first_t.ctypes.data
        self._bus = bus.ctypes.data
        self._failed_unit, self._failed_call = ctypes.c_int(-1), ctypes.c_int(-1)
        self._refs = (ctypes.byref(self._failed_unit), ctypes.byref(self._failed_call))

    def step(self, t: float, h: float) -> None:
        """One macro step from ``t`` (s) over ``h`` (s); a failing FMI call raises the
        handle's :class:`~scenarios.cosim.handles.unit_handle.UnitCallError`."""
        status = self._call(self._units, self._schedule, self._n_ops, self._bus, t, h,
                            *self._refs)
        if self._clip_limit is not None and math.isnan(self._clip_limit.first_time_s):
            self._clip_limit.first_time_s = float(self._first_t[0])  # the C code's
        if status > 1:
            handle = self.handles[self._failed_unit.value]
            handle.time_s = t
            handle._check(CALLS[self._failed_call.value], status)

    def sync_times(self, t: float) -> None:
        """Set every handle's clock to ``t`` (s), as its own ``do_step`` would have."""
        for handle in self.handles:
            handle.time_s = t
