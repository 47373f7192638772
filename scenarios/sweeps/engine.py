"""A generic, resumable, parallel sweep: independent points or adaptive chains of points.

A sweep is a list of :class:`PointSpec` (a file-safe ``key`` and a JSON ``payload``) and a
picklable top-level ``task(payload) -> dict``. :func:`run_points` runs the points in
parallel (local processes, or a Dask cluster with ``scheduler``) and writes each finished
point at once, atomically, to ``out_dir/points/<key>.json``::

    {"key", "payload", "status": "ok" | "failed", "result": dict | null,
     "error": "Type: message" | null, "traceback": str | null, "attempts": n,
     "wall_time_s": x, "worker": "host:pid"}

(``worker`` is null when the worker died with the point; ``traceback`` is the failed
attempt's whole traceback chain, down to the exception the task's code raised, where
``error`` is one line). Calling it again resumes: a point
whose file exists is taken from disk (``retry_failed=True`` runs the failed ones again); a
file whose payload differs from the new spec's is an error, never silently mixed in. A
point whose task raised is tried ``1 + retries`` times, then recorded as failed; the sweep
goes on. A killed local worker breaks the pool: the pool is rebuilt and the points that were
in flight are submitted again (one failed attempt each). Ctrl-C cancels what is pending,
stops the workers without waiting, writes every finished point and re-raises.

:func:`run_chains` runs adaptive chains (each point depends on the previous results of its
chain, e.g. a :class:`Bisection`) in parallel with each other, with the same files, resume
and retry rules. :func:`write_results_table` and :func:`write_results_json` put a sweep's
records into one file a user can open.
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from scenarios.runs.progress import progress_bar
from scenarios.sweeps.executors import (
    Job,
    PointStore,
    SweepLoop,
    atomic_write_text,
    make_backend,
    normalised_payload,
)
from scenarios.sweeps.point_spec import PointSpec

__all__ = ["Bisection", "Chain", "PointSpec", "SweepOutcome", "run_chains", "run_points",
           "write_results_json", "write_results_table"]

@dataclass(frozen=True)
class SweepOutcome:
    """What :func:`run_points` did.

    Attributes
    ----------
    records : dict of str to dict
        Every point's record (from disk and new), keyed by key, in the order of the points.
    ran : int
        Points run now (finished ok or failed).
    skipped : int
        Points taken from disk.
    failed : list of str
        Keys of the points whose record is failed (from disk or new).
    wall_time_s : float
        Wall time of the call (s).
    earlier : int
        Records of an earlier version of the scenario found and set aside
        (``points/earlier/``), their points run again.
    """

    records: dict[str, dict]
    ran: int
    skipped: int
    failed: list[str]
    wall_time_s: float
    earlier: int = 0


class Chain(Protocol):
    """An adaptive sequence of points: each next point depends on the results so far."""

    name: str

    def next_point(self, history: list[dict]) -> PointSpec | None:
        """The next point given this chain's records so far, in order; None = finished."""


def _check_options(retries: int) -> None:
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ValueError(f"retries: must be an integer >= 0, got {retries!r}")


def run_points(points: Sequence[PointSpec], task: Callable[[dict], dict], out_dir: str | Path,
               *, workers: int | None = None, scheduler: Any = None, retries: int = 1,
               progress: bool = True, label: str = "sweep", retry_failed: bool = False,
               in_process: bool = False, start_method: str = "spawn") -> SweepOutcome:
    """Run independent points in parallel, one JSON file per finished point, resumable.

    Parameters
    ----------
    points : sequence of PointSpec
        The points; keys must be unique.
    task : callable
        Picklable top-level ``task(payload) -> dict`` (JSON-able result); may raise.
    out_dir : str or Path
        Sweep folder; the records go to ``out_dir/points/<key>.json``.
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``; 1 is still one worker process);
        ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Dask scheduler address (or client): run on that cluster instead.
    retries : int
        Further attempts of a point whose task raised or whose worker died.
    progress : bool
        Show a progress bar (points on disk count as done at start).
    label : str
        The bar's label.
    retry_failed : bool
        Run again the points recorded as failed on disk.
    in_process : bool
        Run the points one by one in this process (debugging; no crash isolation).
    start_method : str
        multiprocessing start method of the local pool (``"spawn"`` or ``"forkserver"``).

    Returns
    -------
    SweepOutcome

    Raises
    ------
    ValueError
        Bad option or key, a duplicate key, or a file on disk with another payload.
    KeyboardInterrupt
        Re-raised after the finished points are written and the workers stopped.
    """
    t0 = time.perf_counter()
    _check_options(retries)
    store = PointStore(out_dir)
    seen: set[str] = set()
    found: dict[str, dict] = {}
    jobs = []
    for spec in points:
        if not isinstance(spec, PointSpec):
            raise ValueError(f"points: expected PointSpec items, got {type(spec).__name__}")
        if spec.key in seen:
            raise ValueError(f"points: duplicate key {spec.key!r}")
        seen.add(spec.key)
        record = store.load(spec)
        if record is not None and not (retry_failed and record["status"] == "failed"):
            found[spec.key] = record
        else:
            jobs.append(Job(spec))
    new: dict[str, dict] = {}
    with progress_bar(len(points), label, progress, unit="point", initial=len(found)) as bar:
        if jobs:
            def on_record(job: Job, record: dict) -> list[Job]:
                new[job.spec.key] = record
                bar.update_to(len(found) + len(new))
                return []

            backend = make_backend(workers, scheduler, in_process, start_method)
            SweepLoop(backend, task, store, retries, on_record).run(jobs)
    records = {spec.key: found.get(spec.key) or new[spec.key] for spec in points}
    failed = [key for key, record in records.items() if record["status"] == "failed"]
    return SweepOutcome(records, len(new), len(found), failed, time.perf_counter() - t0,
                        store.earlier)


def run_chains(chains: Sequence[Chain], task: Callable[[dict], dict], out_dir: str | Path,
               *, workers: int | None = None, scheduler: Any = None, retries: int = 1,
               progress: bool = True, label: str = "sweep", retry_failed: bool = False,
               in_process: bool = False, start_method: str = "spawn") -> dict[str, list[dict]]:
    """Advance adaptive chains in parallel with each other; same files and rules as run_points.

    A chain's next point is submitted as soon as its previous record is known; a point whose
    file exists (and is this spec's) is taken from disk without running. A failed point goes
    into the chain's history with status failed: the chain decides what follows. Chains
    share points: one that asks for a point another chain is running (the same key and
    payload) waits for it and takes its record, so each point runs once.

    Parameters
    ----------
    chains : sequence of Chain
        Objects with a unique ``name`` and ``next_point(history) -> PointSpec | None``; one
        with a ``max_points`` attribute (int) makes the progress bar's total known.
    task, out_dir, workers, scheduler, retries, progress, label, retry_failed, in_process, \
start_method
        As for :func:`run_points`.

    Returns
    -------
    dict of str to list of dict
        Each chain's history (its point records in order), keyed by chain name.

    Raises
    ------
    ValueError
        Duplicate chain names, a next point that is not a PointSpec, two chains asking for
        one key with two payloads, a file on disk with another payload.
    """
    _check_options(retries)
    names = [chain.name for chain in chains]
    if len(set(names)) != len(names):
        raise ValueError(f"chains: duplicate names in {names}")
    store = PointStore(out_dir)
    histories: list[list[dict]] = [[] for _ in chains]
    known: dict[str, dict] = {}     # records of this call, from disk or run, by key
    flying: dict[str, PointSpec] = {}    # points running, by key
    waiting: dict[str, list[int]] = {}   # chains waiting for a running point, by key
    budgets = [getattr(chain, "max_points", None) for chain in chains]
    total = sum(budgets) if all(isinstance(b, int) for b in budgets) else None
    state = {"done": 0}

    with progress_bar(total, label, progress, unit="point") as bar:  # type: ignore[arg-type]
        def advance(i: int) -> list[Job]:
            """Ask chain i for its next point until one must run (or the chain is done)."""
            while True:
                spec = chains[i].next_point(list(histories[i]))
                if spec is None:
                    if total is not None:
                        state["done"] += max(0, budgets[i] - len(histories[i]))
                        bar.update_to(state["done"])
                    return []
                if not isinstance(spec, PointSpec):
                    raise ValueError(f"chain {chains[i].name!r}: next_point returned "
                                     f"{type(spec).__name__}, not a PointSpec or None")
                running = flying.get(spec.key)
                if running is not None:
                    if normalised_payload(running.payload) != normalised_payload(spec.payload):
                        raise ValueError(f"chain {chains[i].name!r}: point {spec.key!r} was "
                                         "asked with two different payloads")
                    waiting.setdefault(spec.key, []).append(i)  # shared: no second run
                    return []
                record = known.get(spec.key)
                if record is not None and record["payload"] != normalised_payload(spec.payload):
                    raise ValueError(f"chain {chains[i].name!r}: point {spec.key!r} was asked "
                                     "with two different payloads")
                if record is None:
                    record = store.load(spec)
                    if record is None or (retry_failed and record["status"] == "failed"):
                        flying[spec.key] = spec
                        return [Job(spec, owner=i)]
                    known[spec.key] = record
                    count()
                histories[i].append(record)

        def count() -> None:
            state["done"] += 1
            bar.update_to(state["done"])

        def on_record(job: Job, record: dict) -> list[Job]:
            flying.pop(job.spec.key, None)
            known[job.spec.key] = record
            jobs = []
            for i in [job.owner, *waiting.pop(job.spec.key, [])]:
                count()
                histories[i].append(record)
                jobs += advance(i)
            return jobs

        jobs = [job for i in range(len(chains)) for job in advance(i)]
        if jobs:
            backend = make_backend(workers, scheduler, in_process, start_method)
            SweepLoop(backend, task, store, retries, on_record).run(jobs)
    return {chain.name: history for chain, history in zip(chains, histories, strict=True)}


class Bisection:
    """A chain bisecting the largest value in [low, high] for which ``is_success`` holds.

    Runs ``low`` first (if it fails: done, no success in range), then ``high`` (if it
    succeeds: done), then ``steps`` midpoints of the bracket, which ends (high - low) /
    2**steps wide. Assumes one success/failure boundary in the range.

    Parameters
    ----------
    name : str
        Chain name.
    make_point : callable
        ``make_point(value) -> PointSpec``: the point for a value (deterministic).
    low, high : float
        The range, low < high.
    is_success : callable
        ``is_success(record) -> bool`` on a point record; a record with status failed has
        result None, so check ``record["status"]`` first (a failed point usually counts as
        no success).
    steps : int
        Number of bisection steps (>= 0).
    """

    def __init__(self, name: str, make_point: Callable[[float], PointSpec], low: float,
                 high: float, is_success: Callable[[dict], bool], steps: int) -> None:
        if not low < high:
            raise ValueError(f"Bisection {name!r}: low must be < high, got {low}, {high}")
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"Bisection {name!r}: steps must be an integer >= 0, got {steps!r}")
        self.name, self.make_point, self.is_success = name, make_point, is_success
        self.low, self.high, self.steps = float(low), float(high), steps
        self.max_points = 2 + steps

    def _replay(self, history: list[dict]) -> tuple[list[float], float, float]:
        """The values of the history's points, checked against its keys, and the bracket."""
        values = [self.low, self.high][:len(history)]
        lo, hi = self.low, self.high
        for record in history[2:]:
            mid = 0.5 * (lo + hi)
            values.append(mid)
            lo, hi = (mid, hi) if self.is_success(record) else (lo, mid)
        for value, record in zip(values, history, strict=True):
            if record["key"] != self.make_point(value).key:
                raise ValueError(f"Bisection {self.name!r}: history point {record['key']!r} "
                                 f"is not this chain's point for {value!r}")
        return values, lo, hi

    def next_point(self, history: list[dict]) -> PointSpec | None:
        """The next value to try, or None when the bracket is found."""
        values, lo, hi = self._replay(history)
        if not history:
            return self.make_point(self.low)
        if not self.is_success(history[0]):
            return None
        if len(history) == 1:
            return self.make_point(self.high)
        if self.is_success(history[1]) or len(history) - 2 >= self.steps:
            return None
        return self.make_point(0.5 * (lo + hi))

    def result(self, history: list[dict]) -> tuple[float | None, float | None]:
        """``(largest success, smallest failure)``; None where none was seen."""
        _, lo, hi = self._replay(history)
        if not history:
            return None, None
        if not self.is_success(history[0]):
            return None, self.low
        if len(history) == 1:
            return self.low, None
        if self.is_success(history[1]):
            return self.high, None
        return lo, hi


def _flatten(value: Any, prefix: str, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(v, f"{prefix}.{k}" if prefix else str(k), out)
    elif isinstance(value, list | tuple):
        out[prefix] = json.dumps(value)
    else:
        out[prefix] = "" if value is None else value


def write_results_table(records: dict[str, dict], path_csv: str | Path,
                        columns: Callable[[dict], dict]) -> None:
    """One CSV row per point: key, status, attempts, the caller's columns, error; atomic.

    Parameters
    ----------
    records : dict of str to dict
        Point records (e.g. :attr:`SweepOutcome.records`).
    path_csv : str or Path
        The CSV file.
    columns : callable
        ``columns(result) -> dict`` for each ok point's result; nested dicts become dotted
        column names, lists JSON text. Failed points leave these cells empty.
    """
    rows, names = [], ["key", "status", "attempts"]
    for key, record in records.items():
        row: dict[str, Any] = {"key": key, "status": record["status"],
                               "attempts": record["attempts"]}
        if record["status"] == "ok":
            extra: dict[str, Any] = {}
            _flatten(columns(record["result"]), "", extra)
            names.extend(name for name in extra if name not in names)
            row.update(extra)
        row["error"] = record.get("error") or ""
        rows.append(row)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=[*names, "error"], restval="",
                            lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(Path(path_csv), buffer.getvalue())


def write_results_json(records: dict[str, dict], path: str | Path) -> None:
    """All records in one JSON file, keyed by key; atomic."""
    atomic_write_text(Path(path), json.dumps(records, indent=1))
