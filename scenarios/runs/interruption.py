"""Stopping a run on SIGINT or SIGTERM at the next step, keeping what it computed.

:class:`StopRequest` is handed down to the runs (``run_scenario`` -> ``simulate``); each
running master (and a real-time pacer's wait) registers its ``request_stop`` with it.
:meth:`StopRequest.handling_signals` installs handlers for SIGINT and SIGTERM for the
duration of a command (main thread only) and restores the previous ones: a signal then
asks the running master to stop after the present step (verdict ``interrupted``), the
runs still to come are not started, and the command exits with 128 + the signal number
(130 for SIGINT, 143 for SIGTERM).

**A second signal aborts the post-processing.** Once a run has ended and its summary is
on disk, its post-processing (analysis, time series, figures) runs inside
:meth:`StopRequest.aborting_post_processing`: a signal there (the second Ctrl-C of an
interrupted run, or the first one after a run that finished) raises
:class:`PostProcessingAborted` from the handler at once, between two Python operations
(the writers work in chunks, so that is within a fraction of a second), and the run
writes its summary again, saying what is missing.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator

__all__ = ["PostProcessingAborted", "StopRequest"]


class PostProcessingAborted(BaseException):  # noqa: N818 - an abort, not an error
    """A signal during post-processing: stop it now (a BaseException, so that no
    ``except Exception`` of a plotting or writing library swallows it).

    Parameters
    ----------
    signum : int
        The signal that aborted it.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)

    @property
    def signal_name(self) -> str:
        """SIGINT, SIGTERM, ..."""
        return signal.Signals(self.signum).name


class StopRequest:
    """A request to stop, set by a signal (or by :meth:`request`).

    Hand one to :func:`scenarios.run` (``stop=``) to end a run after its present step,
    from a signal handler (:meth:`handling_signals`) or another thread
    (:meth:`request`); the run's verdict is then ``interrupted`` and what it computed
    is kept.

    Attributes
    ----------
    signum : int or None
        The first signal (None: none came).
    received : list of int
        Every signal received, in order.

    Examples
    --------
    End a run after 5 s of wall time, from another thread:

    >>> import threading
    >>> from scenarios import StopRequest, run
    >>> stop = StopRequest()
    >>> threading.Timer(5.0, stop.request).start()  # doctest: +SKIP
    >>> result = run("scenarios/fig9_unloaded.toml", "out/fig9", stop=stop)  # doctest: +SKIP
    >>> result.interrupted  # doctest: +SKIP
    True
    """

    def __init__(self) -> None:
        self.signum: int | None = None
        self.received: list[int] = []
        self._callbacks: list[Callable[[], None]] = []
        self._aborting = False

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
        """Ask every registered run to stop after its present step.

        Parameters
        ----------
        signum : int
            The signal recorded as the reason (default SIGINT: exit status 130).
        """
        if self.signum is None:
            self.signum = int(signum)
        for callback in list(self._callbacks):
            callback()

    def _on_signal(self, signum: int, _frame: object) -> None:
        self.received.append(int(signum))
        self.request(signum)
        if self._aborting:
            self._aborting = False  # one abort; a third signal only asks again
            raise PostProcessingAborted(signum)

    @contextlib.contextmanager
    def watching(self, callback: Callable[[], None]) -> Iterator[None]:
        """Register ``callback`` (a master's ``request_stop``) for the block; it is
        called at once if the stop was already requested.

        Parameters
        ----------
        callback : callable
            Called without arguments when a stop is requested.
        """
        self._callbacks.append(callback)
        if self.requested:
            callback()
        try:
            yield
        finally:
            self._callbacks.remove(callback)

    @contextlib.contextmanager
    def aborting_post_processing(self, since: int = 0) -> Iterator[None]:
        """A signal in the block raises :class:`PostProcessingAborted` (see the module
        docstring); so does entering it when more than ``since`` signals came already
        (one arrived between the end of the run and here).

        Parameters
        ----------
        since : int
            ``len(received)`` when the run ended.
        """
        if len(self.received) > since:
            raise PostProcessingAborted(self.received[-1])
        self._aborting = True
        try:
            yield
        finally:
            self._aborting = False

    @contextlib.contextmanager
    def handling_signals(self) -> Iterator[StopRequest]:
        """SIGINT and SIGTERM call :meth:`request` for the block (main thread only;
        elsewhere the block runs with the handlers as they are).

        Yields
        ------
        StopRequest
            This request; the previous handlers are restored after the block.
        """
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        previous = {sig: signal.signal(sig, self._on_signal)
                    for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
