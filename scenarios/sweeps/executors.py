"""How the points of a sweep run and land on disk: backends, the loop, the point files.

The machinery under :mod:`scenarios.sweeps.engine` (use that module's API). Each backend
hands out :class:`concurrent.futures.Future` objects, so the sweep loop is written once for
all of them:

* :class:`LocalProcesses` -- a :class:`~concurrent.futures.ProcessPoolExecutor` started with
  ``spawn`` (never ``fork``: the parent has threads -- the pool's own manager thread, tqdm,
  numba's and OpenBLAS's pools -- and forking a threaded process can deadlock the child).
  Its workers ignore SIGINT (Ctrl-C is the parent's business) and are started with
  ``OMP_NUM_THREADS`` / ``OPENBLAS_NUM_THREADS`` / ``MKL_NUM_THREADS`` / ``NUMBA_NUM_THREADS``
  = 1 unless the caller set them, so ``n`` workers use ``n`` cores. The variables are put
  into the parent's environment only while the pool lives (a spawned child inherits the
  environment at its start and may import numpy, through ``__main__``, before any
  initializer runs), then restored. After a worker died (:class:`BrokenProcessPool`)
  :meth:`LocalProcesses.rebuild` starts a new pool.
* :class:`InProcess` -- runs each call at submission in this process (debugging, profiling).
* :class:`DaskCluster` -- ``distributed.Client(address).get_executor()``; dask is imported
  only here. Dask's nanny already starts its workers with one BLAS thread, and reschedules
  the task of a worker that died.

:func:`call_task` is what actually runs on a worker: it times the task, names the worker
(``host:pid``) and turns an exception into a one-line error, so a task's exception never
has to be pickled back. :class:`SweepLoop` keeps a backend busy, retries, rebuilds a broken
pool and writes each finished point through :class:`PointStore` (:func:`atomic_write_text`).

Every wait of the parent is bounded and interruptible: it waits for the points in slices
of :data:`POLL_S` (a Ctrl-C's KeyboardInterrupt ends a slice at once), for the points of
a broken pool at most :data:`BROKEN_POOL_WAIT_S`, and for terminated workers at most
:data:`TERMINATE_WAIT_S`; a worker checks its parent every :data:`PARENT_POLL_S`.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import os
import signal
import socket
import tempfile
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from scenarios.sweeps.point_spec import PointSpec

__all__ = ["BROKEN_POOL_WAIT_S", "POLL_S", "TERMINATE_WAIT_S", "THREAD_ENV", "BrokenProcessPool",
           "DaskCluster", "InProcess", "Job",
           "LocalProcesses", "PointStore", "SweepLoop", "atomic_write_text", "call_task",
           "make_backend", "normalised_payload", "one_line_error", "traceback_text"]

#: Environment that keeps one worker on one core (numerical libraries' thread pools).
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMEXPR_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1"}
_MAX_ERROR_CHARS = 1000
#: Longest single wait for a point to finish (s): keeps Ctrl-C prompt on every platform.
POLL_S = 0.5
#: Longest wait for the points of a pool that broke (a worker died) before they are
#: failed and a new pool started (s).
BROKEN_POOL_WAIT_S = 30.0
#: Longest wait for the terminated workers of an aborted sweep to end (s).
TERMINATE_WAIT_S = 5.0


def one_line_error(exc: BaseException) -> str:
    """``"ExceptionType: message"`` on one line (newlines folded, long messages cut)."""
    text = " ".join(str(exc).split())
    line = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    return line if len(line) <= _MAX_ERROR_CHARS else line[:_MAX_ERROR_CHARS - 3] + "..."


def traceback_text(exc: BaseException) -> str:
    """The whole traceback chain of ``exc`` (its causes first), as Python prints it: where
    a developer finds what a point's one-line error came from.

    Parameters
    ----------
    exc : BaseException
        The task's error (in a worker: the remote traceback is part of its chain).
    """
    return "".join(traceback.format_exception(exc))


def worker_name() -> str:
    """``"host:pid"`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def call_task(task: Callable[[dict], dict], payload: dict) -> dict[str, Any]:
    """Run ``task(payload)`` and report, never raising for the task's own errors.

    Returns
    -------
    dict
        ``ok`` (bool), ``result`` (the task's JSON-normalised dict, or None), ``error``
        (one-line str or None), ``traceback`` (the error's whole traceback chain, str, or
        None), ``wall_time_s``, ``worker`` (``host:pid``). A result that is not a JSON-able
        dict counts as an error of the task.
    """
    worker = worker_name()
    t0 = time.perf_counter()
    try:
        result = task(payload)
        if not isinstance(result, dict):
            raise TypeError(f"the task returned {type(result).__name__}, not a dict")
        try:
            result = json.loads(json.dumps(result))
        except (TypeError, ValueError) as exc:
            raise TypeError(f"the task's result is not JSON-able ({exc})") from exc
    except (Exception, SystemExit) as exc:
        return {"ok": False, "result": None, "error": one_line_error(exc),
                "traceback": traceback_text(exc), "wall_time_s": time.perf_counter() - t0,
                "worker": worker}
    return {"ok": True, "result": result, "error": None, "traceback": None,
            "wall_time_s": time.perf_counter() - t0, "worker": worker}


def _init_worker(parent: int) -> None:
    """Worker initializer: leave Ctrl-C to the parent (process ``parent``), one thread
    per numerical library, and end when the parent is gone (:func:`_watch_parent`; the
    parent's pid is passed, since it may already be gone when this runs)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for name, value in THREAD_ENV.items():
        os.environ.setdefault(name, value)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="msds-parent-watch").start()


#: How often a worker checks that its parent is alive (s).
PARENT_POLL_S = 1.0


def _watch_parent(parent: int) -> None:
    """End this worker process once its parent has died (it is then re-parented), e.g.
    after ``kill -9`` of the sweep: no orphan keeps computing or holding memory."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(3)


@contextmanager
def _thread_env() -> Iterator[None]:
    """Set the unset :data:`THREAD_ENV` variables while the block runs, then remove them."""
    added = [name for name in THREAD_ENV if name not in os.environ]
    for name in added:
        os.environ[name] = THREAD_ENV[name]
    try:
        yield
    finally:
        for name in added:
            os.environ.pop(name, None)


class LocalProcesses:
    """A pool of ``workers`` local processes (``spawn``), rebuilt after a worker died.

    Parameters
    ----------
    workers : int
        Number of worker processes (>= 1).
    start_method : str
        multiprocessing start method; ``"spawn"`` (default) or ``"forkserver"``.
    """

    def __init__(self, workers: int, start_method: str = "spawn") -> None:
        if start_method not in multiprocessing.get_all_start_methods():
            raise ValueError(f"start_method: {start_method!r} is not available here")
        self.capacity: int | None = workers
        self._workers = workers
        self._context = multiprocessing.get_context(start_method)
        self._env = _thread_env()
        self._env.__enter__()
        try:
            self._pool = self._new_pool()
        except BaseException:
            self._env.__exit__(None, None, None)
            raise

    def _new_pool(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(max_workers=self._workers, mp_context=self._context,
                                      initializer=_init_worker,
                                      initargs=(os.getpid(),))

    def submit(self, fn: Callable[..., Any], *args: Any) -> cf.Future:
        """Submit ``fn(*args)``."""
        return self._pool.submit(fn, *args)

    def rebuild(self) -> None:
        """Replace a broken pool by a new one."""
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = self._new_pool()

    def close(self, abort: bool = False) -> None:
        """Shut down; ``abort`` cancels pending calls and kills the running workers."""
        try:
            if not abort:
                self._pool.shutdown(wait=True)
                return
            # Python < 3.14 has no public way to stop running workers: ``_processes``
            processes = list((getattr(self._pool, "_processes", None) or {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                if process.is_alive():
                    process.terminate()
            deadline = time.monotonic() + TERMINATE_WAIT_S
            for process in processes:
                process.join(max(0.0, deadline - time.monotonic()))
        finally:
            self._env.__exit__(None, None, None)


class InProcess:
    """Runs each call at submission, in this process (for debugging)."""

    capacity: int | None = 1

    def submit(self, fn: Callable[..., Any], *args: Any) -> cf.Future:
        """Run ``fn(*args)`` now; the returned future is done."""
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args))
        except Exception as exc:
            future.set_exception(exc)
        return future

    def rebuild(self) -> None:
        """Nothing to rebuild."""

    def close(self, abort: bool = False) -> None:
        """Nothing to close."""


class DaskCluster:
    """A Dask distributed cluster through ``Client.get_executor`` (``pure=False``).

    Parameters
    ----------
    scheduler : str or distributed.Client
        Scheduler address (``"tcp://host:8786"``), or a client to use (not closed here).
        The task's module must be importable on the workers.
    """

    capacity: int | None = None     # Dask queues and balances: submit everything

    def __init__(self, scheduler: Any) -> None:
        from distributed import Client

        self._own = not isinstance(scheduler, Client)
        self._client = Client(scheduler, set_as_default=False) if self._own else scheduler
        self._executor = self._client.get_executor(pure=False)

    def submit(self, fn: Callable[..., Any], *args: Any) -> cf.Future:
        """Submit ``fn(*args)`` to the cluster."""
        return self._executor.submit(fn, *args)

    def rebuild(self) -> None:
        """Dask replaces lost workers itself."""

    def close(self, abort: bool = False) -> None:
        """Wait for (or, with ``abort``, cancel) the submitted tasks; close an own client."""
        try:
            self._executor.shutdown(wait=not abort)
        finally:
            if self._own:
                self._client.close()


def make_backend(workers: int | None, scheduler: Any, in_process: bool,
                 start_method: str) -> LocalProcesses | InProcess | DaskCluster:
    """The backend for these options (scheduler > in_process > local processes)."""
    if scheduler is not None:
        return DaskCluster(scheduler)
    if in_process:
        return InProcess()
    n = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    return LocalProcesses(n, start_method)


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: a temp file in the same folder, fsync, replace."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    try:
        dir_fd = os.open(path.parent, os.O_RDONLY)
    except OSError:     # no directory handles (Windows): the replace is still atomic
        return
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def normalised_payload(payload: dict) -> dict:
    """The payload as it reads back from JSON (tuples become lists, keys strings)."""
    return json.loads(json.dumps(payload))


def _same_but_version(old: object, new: dict) -> bool:
    """True if two payloads differ only in their ``scenario_digest`` (or the old one has
    none): the same point of another version of the scenario."""
    if not isinstance(old, dict):
        return False
    strip = {k: v for k, v in old.items() if k != "scenario_digest"}
    return strip == {k: v for k, v in new.items() if k != "scenario_digest"}


class PointStore:
    """The ``out_dir/points/<key>.json`` files of one sweep."""

    def __init__(self, out_dir: str | Path) -> None:
        self.out_dir = Path(out_dir)
        self.folder = self.out_dir / "points"
        #: records of an earlier version of the scenario set aside (points/earlier/)
        self.earlier = 0

    def load(self, spec: PointSpec) -> dict | None:
        """The record of ``spec`` on disk (None if none); checks it is this spec's."""
        path = self.folder / f"{spec.key}.json"
        if not path.is_file():
            return None
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ValueError(f"{path}: not a readable point record ({exc}); "
                             "delete it to run the point again") from None
        if not isinstance(record, dict) or record.get("status") not in ("ok", "failed") \
                or record.get("key") != spec.key:
            raise ValueError(f"{path}: not a point record of key {spec.key!r}; "
                             "delete it to run the point again")
        payload = normalised_payload(spec.payload)
        if record.get("payload") != payload and _same_but_version(record.get("payload"),
                                                                 payload):
            # the scenario, model, system or code changed: a new point; the old record
            # is kept in points/earlier/, never reused
            earlier = self.folder / "earlier"
            earlier.mkdir(exist_ok=True)
            version = str(record["payload"].get("scenario_digest", "unversioned"))
            os.replace(path, earlier / f"{spec.key}.{version}.json")
            self.earlier += 1
            return None
        if record.get("payload") != payload:
            raise ValueError(f"point {spec.key!r}: the payload in {self.out_dir} differs from "
                             "this sweep's; use another out_dir or delete that point's file")
        return record

    def write(self, record: dict) -> None:
        """Write one record atomically."""
        atomic_write_text(self.folder / f"{record['key']}.json", json.dumps(record, indent=1))


@dataclass(frozen=True)
class Job:
    """One submission of a point: its spec, its chain (-1: none), its attempt number."""

    spec: PointSpec
    owner: int = -1     # chain index; -1 for a plain point
    attempt: int = 1


class SweepLoop:
    """Keeps a backend busy with jobs; writes, retries and hands finished records on."""

    def __init__(self, backend: Any, task: Callable[[dict], dict], store: PointStore,
                 retries: int, on_record: Callable[[Job, dict], list[Job]]) -> None:
        self.backend, self.task, self.store = backend, task, store
        self.max_attempts = 1 + retries
        self.on_record = on_record      # takes each final record, returns follow-up jobs
        self.queue: deque[Job] = deque()
        self.flying: dict[cf.Future, tuple[Job, float]] = {}

    def run(self, jobs: list[Job]) -> None:
        """Run ``jobs`` and those that ``on_record`` adds, until none is left."""
        self.queue.extend(jobs)
        try:
            while self.queue or self.flying:
                broken = self._fill()
                if not broken:
                    done, _ = cf.wait(list(self.flying), timeout=POLL_S,
                                      return_when=cf.FIRST_COMPLETED)
                    broken = self._settle(done)
                if broken:      # a worker died: the pool fails all it had, then a new one
                    rest, _ = cf.wait(list(self.flying), timeout=BROKEN_POOL_WAIT_S)
                    self._settle(rest)
                    for future in list(self.flying):
                        self._settle_one(future, BrokenProcessPool("the pool did not answer"))
                    self.backend.rebuild()
        except BaseException:
            self._salvage()
            self.backend.close(abort=True)
            raise
        self.backend.close()

    def _fill(self) -> bool:
        """Submit queued jobs up to the backend's capacity; True if the pool is broken."""
        cap = self.backend.capacity
        while self.queue and (cap is None or len(self.flying) < cap):
            job = self.queue.popleft()
            try:
                future = self.backend.submit(call_task, self.task, job.spec.payload)
            except BrokenProcessPool:   # broke since the last wait: not this job's attempt
                self.queue.appendleft(job)
                return True
            self.flying[future] = (job, time.perf_counter())
        return False

    def _settle(self, futures: Iterable[cf.Future]) -> bool:
        """Handle finished futures; True if the process pool broke."""
        broken = False
        for future in futures:
            if future.cancelled():
                self._settle_one(future, cf.CancelledError("the point was cancelled"))
                continue
            exc = future.exception()
            broken |= isinstance(exc, BrokenProcessPool)
            self._settle_one(future, exc)
        return broken

    def _settle_one(self, future: cf.Future, exc: BaseException | None) -> None:
        job, t0 = self.flying[future]
        if exc is None:
            out = future.result()
        else:
            out = {"ok": False, "result": None, "error": one_line_error(exc),
                   "traceback": traceback_text(exc), "wall_time_s": time.perf_counter() - t0,
                   "worker": None}
        if not out["ok"] and job.attempt < self.max_attempts:
            self.queue.appendleft(replace(job, attempt=job.attempt + 1))
            del self.flying[future]
            return
        record = self._finish(job, out)
        del self.flying[future]
        self.queue.extend(self.on_record(job, record))

    def _finish(self, job: Job, out: dict) -> dict:
        record = {"key": job.spec.key, "payload": normalised_payload(job.spec.payload),
                  "status": "ok" if out["ok"] else "failed", "result": out["result"],
                  "error": out["error"], "traceback": out.get("traceback"),
                  "attempts": job.attempt,
                  "wall_time_s": round(float(out["wall_time_s"]), 6), "worker": out["worker"]}
        self.store.write(record)
        return record

    def _salvage(self) -> None:
        """On an interrupt: write every point that has finished for good."""
        for future, (job, _) in list(self.flying.items()):
            if future.done() and not future.cancelled() and future.exception() is None:
                out = future.result()
                if out["ok"] or job.attempt >= self.max_attempts:
                    self._finish(job, out)
            future.cancel()
