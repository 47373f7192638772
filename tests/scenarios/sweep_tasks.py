"""Trivial, picklable task functions for the sweep-engine tests (``task(payload) -> dict``)."""

from __future__ import annotations

import os
import time
from pathlib import Path


def square(payload: dict) -> dict:
    """``{"y": x**2}`` after sleeping ``payload["sleep"]`` (default 0.05 s)."""
    time.sleep(payload.get("sleep", 0.05))
    return {"y": payload["x"] ** 2, "nested": {"x": payload["x"], "list": [1, 2]}}


def fail_if(payload: dict) -> dict:
    """Raises (a two-line message) when ``payload["fail"]`` is true, else :func:`square`."""
    if payload.get("fail"):
        raise ValueError(f"bad point {payload['x']}\nsecond line")
    return square(payload)


def _first_time(payload: dict, tag: str) -> bool:
    """True once per point: creates the marker file ``<marker_dir>/<x>.<tag>``."""
    marker = Path(payload["marker_dir"]) / f"{payload['x']}.{tag}"
    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return False
    os.close(fd)
    return True


def fail_once(payload: dict) -> dict:
    """Raises on the first attempt of each point, then :func:`square`."""
    if _first_time(payload, "failed"):
        raise RuntimeError("first attempt fails")
    return square(payload)


def die(payload: dict) -> dict:
    """Kills its worker process (``os._exit``) on the first attempt when ``payload["die"]``."""
    if payload.get("die") and _first_time(payload, "died"):
        os._exit(1)
    return square(payload)


def threshold(payload: dict) -> dict:
    """``{"success": x <= limit}`` with the task's start and end times (``time.time()``)."""
    t0 = time.time()
    time.sleep(payload.get("sleep", 0.05))
    return {"success": payload["x"] <= payload["limit"], "t0": t0, "t1": time.time()}


def always_raise(payload: dict) -> dict:
    """Always raises: a sweep that must take everything from disk."""
    raise AssertionError(f"point {payload} should not have run")


def sleepy(payload: dict) -> dict:
    """Writes ``<pid_dir>/<x>.pid`` with its pid, then sleeps ``payload["sleep"]``."""
    (Path(payload["pid_dir"]) / f"{payload['x']}.pid").write_text(str(os.getpid()))
    time.sleep(payload["sleep"])
    return {"x": payload["x"]}


def interrupt_at(payload: dict) -> dict:
    """Raises KeyboardInterrupt (as Ctrl-C would, in process) when ``payload["interrupt"]``."""
    if payload.get("interrupt"):
        raise KeyboardInterrupt
    return square(payload)


def thread_env(payload: dict) -> dict:
    """The thread-count environment variables the worker sees."""
    names = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
    return {name: os.environ.get(name) for name in names}
