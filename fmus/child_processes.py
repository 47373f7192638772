"""Child processes of a build that end with it: ``kill -9`` of the build leaves none running.

The build runs its helpers (``fmus/kernel_export.py``, the kernels' warm-up, gcc, the
standalone build's kernel compiler) through :func:`run_child`, which is
:func:`subprocess.run` with, on Linux, the child asking the kernel to be sent SIGKILL
when its parent dies (``prctl(PR_SET_PDEATHSIG, SIGKILL)``, set between fork and exec
and kept across exec). A child whose parent died before the request is made ends at
once. The signal comes when the thread that started the child ends, so a child must
be started from a thread that lives as long as the build (the main thread does).
Between fork and exec the child makes only that call and ``getppid`` (libc is loaded
before, in the parent). Elsewhere (no ``prctl``) the children run as
:func:`subprocess.run` starts them. (A sweep's workers, Python processes of the project,
watch their parent instead: :func:`scenarios.sweeps.executors._watch_parent`; a compiler
or a script holding the GIL in C code could not.)

An exception in the parent while the child runs (a SIGTERM turned into one) kills and
reaps the child before it propagates (:func:`subprocess.run` does).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import signal
import subprocess
import sys
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["PR_SET_PDEATHSIG", "run_child"]

#: ``prctl`` option: the signal sent to this process when its parent dies (linux/prctl.h).
PR_SET_PDEATHSIG = 1


@functools.cache
def _prctl() -> Callable[..., int] | None:
    """libc's ``prctl`` (loaded in the parent, never between fork and exec), or None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        prctl = libc.prctl
    except (OSError, AttributeError):
        return None
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong,
                      ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    return prctl


def _die_with_parent() -> Callable[[], None] | None:
    """The ``preexec_fn`` making a child end with this process, or None (no prctl)."""
    prctl = _prctl()
    if prctl is None:
        return None
    parent = os.getpid()

    def request() -> None:  # runs in the child, between fork and exec
        prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:  # the parent died before the request was made
            os._exit(1)

    return request


def run_child(command: Sequence[str], **kwargs: Any) -> subprocess.CompletedProcess:
    """:func:`subprocess.run` of ``command``, the child ending when this process dies.

    Parameters
    ----------
    command : sequence of str
        The program and its arguments.
    **kwargs
        As for :func:`subprocess.run` (``preexec_fn`` is this module's).
    """
    return subprocess.run(list(command), preexec_fn=_die_with_parent(), **kwargs)
