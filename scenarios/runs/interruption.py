"""Stopping a run on SIGINT or SIGTERM at the next step, keeping what it computed.

:class:`StopRequest` is handed down to the runs (``run_scenario`` -> ``simulate``); each
running master registers its
:meth:`~scenarios.cosim.master.co_simulation.CoSimulation.request_stop` with it.
:meth:`StopRequest.handling_signals` installs handlers for SIGINT and SIGTERM for the
duration of a command (main thread only) and restores the previous ones: a signal then
asks the running master to stop after the present step (verdict ``interrupted``), the
runs still to come are not started, and the command exits with 128 + the signal number
(130 for SIGINT, 143 for SIGTERM).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator

__all__ = ["StopRequest"]


class StopRequest:
    """A request to stop, set by a signal (or by :meth:`request`)."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._callbacks: list[Callable[[], None]] = []

    @property
    def requested(self) -> bool:
        """True once a stop was asked for."""
        return self.signum is not None

    @property
    def exit_status(self) -> int:
        """128 + the signal number (0 if none came)."""
        return 0 if self.signum is None else 128 + self.signum

    @property
    def signal_name(self) -> str:
        """SIGINT, SIGTERM, ... ("" if none came)."""
        return "" if self.signum is None else signal.Signals(self.signum).name

    def request(self, signum: int = signal.SIGINT) -> None:
        """Ask every registered run to stop after its present step."""
        if self.signum is None:
            self.signum = int(signum)
        for callback in list(self._callbacks):
            callback()

    @contextlib.contextmanager
    def watching(self, callback: Callable[[], None]) -> Iterator[None]:
        """Register ``callback`` (a master's ``request_stop``) for the block; it is
        called at once if the stop was already requested."""
        self._callbacks.append(callback)
        if self.requested:
            callback()
        try:
            yield
        finally:
            self._callbacks.remove(callback)

    @contextlib.contextmanager
    def handling_signals(self) -> Iterator[StopRequest]:
        """SIGINT and SIGTERM call :meth:`request` for the block (main thread only;
        elsewhere the block runs with the handlers as they are)."""
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        previous = {sig: signal.signal(sig, lambda signum, _frame: self.request(signum))
                    for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
