"""The generic sweep engine: parallel points, files, resume, failures, dead workers, Dask,
adaptive chains (bisection), Ctrl-C."""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenarios.sweeps.engine import (
    Bisection,
    PointSpec,
    run_chains,
    run_points,
    write_results_json,
    write_results_table,
)
from tests.scenarios import sweep_tasks

ROOT = Path(__file__).resolve().parents[3]
FIELDS = {"key", "payload", "status", "result", "error", "traceback", "attempts",
          "wall_time_s", "worker"}


def _points(n: int, **extra) -> list[PointSpec]:
    return [PointSpec(f"x={i}", {"x": i, **extra}) for i in range(n)]


def _files(out: Path) -> list[str]:
    return sorted(p.name for p in (out / "points").iterdir())


def _comparable(records: dict) -> dict:
    return {k: {f: v for f, v in r.items() if f not in ("worker", "wall_time_s")}
            for k, r in records.items()}


def test_all_points_come_back_as_atomic_json_files(tmp_path):
    outcome = run_points(_points(5), sweep_tasks.square, tmp_path, workers=2, progress=False)
    assert (outcome.ran, outcome.skipped, outcome.failed) == (5, 0, [])
    assert list(outcome.records) == [f"x={i}" for i in range(5)]
    assert _files(tmp_path) == [f"x={i}.json" for i in range(5)]        # no *.tmp left
    workers = set()
    for i in range(5):
        record = json.loads((tmp_path / "points" / f"x={i}.json").read_text())
        assert set(record) == FIELDS
        assert record == outcome.records[f"x={i}"]
        assert (record["status"], record["result"]["y"], record["attempts"]) == ("ok", i * i, 1)
        assert record["error"] is None and record["traceback"] is None
        assert record["wall_time_s"] >= 0.05
        host, pid = record["worker"].rsplit(":", 1)
        assert host and int(pid) != os.getpid()
        workers.add(pid)
    assert len(workers) == 2


def test_resume_skips_points_on_disk(tmp_path, capsys):
    first = run_points(_points(4), sweep_tasks.square, tmp_path, workers=2, progress=False)
    again = run_points(_points(4), sweep_tasks.always_raise, tmp_path, workers=2, progress=True)
    assert (again.ran, again.skipped) == (0, 4)
    assert again.records == first.records
    assert re.search(r"\b4(\.00)?/4(\.00)?\b", capsys.readouterr().err)    # the bar's final count
    (tmp_path / "points" / "x=2.json").unlink()
    third = run_points(_points(4), sweep_tasks.square, tmp_path, workers=2, progress=False)
    assert (third.ran, third.skipped) == (1, 3)
    assert _comparable(third.records) == _comparable(first.records)


def test_failing_point_is_retried_once_then_recorded(tmp_path):
    points = [PointSpec(f"x={i}", {"x": i, "fail": i == 1}) for i in range(4)]
    outcome = run_points(points, sweep_tasks.fail_if, tmp_path, workers=2, progress=False)
    assert (outcome.ran, outcome.failed) == (4, ["x=1"])
    bad = json.loads((tmp_path / "points" / "x=1.json").read_text())
    assert (bad["status"], bad["attempts"], bad["result"]) == ("failed", 2, None)
    assert bad["error"] == "ValueError: bad point 1 second line"
    assert all(outcome.records[f"x={i}"]["status"] == "ok" for i in (0, 2, 3))
    assert run_points(points, sweep_tasks.fail_if, tmp_path, workers=2, progress=False).ran == 0
    again = run_points(points, sweep_tasks.fail_if, tmp_path, workers=2, progress=False,
                       retry_failed=True)
    assert (again.ran, again.skipped, again.failed) == (1, 3, ["x=1"])


def test_fail_once_recovers_on_the_retry(tmp_path):
    points = _points(3, marker_dir=str(tmp_path))
    outcome = run_points(points, sweep_tasks.fail_once, tmp_path / "out", workers=2,
                         progress=False)
    assert [(r["status"], r["attempts"]) for r in outcome.records.values()] == [("ok", 2)] * 3
    nothing = run_points(points, sweep_tasks.fail_once, tmp_path / "r0", workers=1,
                         retries=0, progress=False)
    assert nothing.ran == 3 and nothing.failed == []     # markers exist: no failure now


def test_killed_worker_is_survived(tmp_path):
    points = [PointSpec(f"x={i}", {"x": i, "die": i == 2, "marker_dir": str(tmp_path)})
              for i in range(6)]
    outcome = run_points(points, sweep_tasks.die, tmp_path / "out", workers=2, progress=False)
    assert outcome.failed == [] and outcome.ran == 6
    assert outcome.records["x=2"]["attempts"] == 2
    assert all(r["result"]["y"] == int(k[2:]) ** 2 for k, r in outcome.records.items())
    assert _files(tmp_path / "out") == [f"x={i}.json" for i in range(6)]


def test_killed_worker_twice_fails_that_point_only(tmp_path):
    points = [PointSpec(f"x={i}", {"x": i, "die": True, "marker_dir": str(tmp_path / str(i))})
              for i in range(2)]
    for i in range(2):
        (tmp_path / str(i)).mkdir()
    outcome = run_points(points, sweep_tasks.die, tmp_path / "out", workers=1, retries=0,
                         progress=False)
    assert outcome.failed == ["x=0", "x=1"]
    assert outcome.records["x=0"]["error"].startswith("BrokenProcessPool")
    assert outcome.records["x=0"]["worker"] is None


def test_mismatched_payload_is_refused(tmp_path):
    run_points(_points(2), sweep_tasks.square, tmp_path, workers=1, progress=False)
    changed = [PointSpec("x=0", {"x": 0}), PointSpec("x=1", {"x": 10})]
    with pytest.raises(ValueError, match=r"'x=1'.*" + str(tmp_path).replace("\\", "\\\\")):
        run_points(changed, sweep_tasks.square, tmp_path, workers=1, progress=False)


def test_bad_specs_and_options(tmp_path):
    with pytest.raises(ValueError, match="key"):
        PointSpec("a/b", {})
    with pytest.raises(ValueError, match="JSON"):
        PointSpec("a", {"x": object()})
    with pytest.raises(ValueError, match="duplicate"):
        run_points([PointSpec("a", {}), PointSpec("a", {})], sweep_tasks.square, tmp_path)
    with pytest.raises(ValueError, match="workers"):
        run_points(_points(1), sweep_tasks.square, tmp_path, workers=0, progress=False)
    with pytest.raises(ValueError, match="retries"):
        run_points(_points(1), sweep_tasks.square, tmp_path, retries=-1, progress=False)


def test_workers_run_single_threaded_and_env_is_restored(tmp_path, monkeypatch):
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setenv("MKL_NUM_THREADS", "3")
    outcome = run_points([PointSpec("env", {})], sweep_tasks.thread_env, tmp_path, workers=1,
                         progress=False)
    assert outcome.records["env"]["result"]["OMP_NUM_THREADS"] == "1"
    assert outcome.records["env"]["result"]["OPENBLAS_NUM_THREADS"] == "1"
    assert outcome.records["env"]["result"]["MKL_NUM_THREADS"] == "3"   # the caller's wins
    assert "OMP_NUM_THREADS" not in os.environ


def test_in_process_interrupt_keeps_finished_points(tmp_path):
    points = [PointSpec(f"x={i}", {"x": i, "interrupt": i == 3, "sleep": 0}) for i in range(5)]
    with pytest.raises(KeyboardInterrupt):
        run_points(points, sweep_tasks.interrupt_at, tmp_path, in_process=True, progress=False)
    assert _files(tmp_path) == ["x=0.json", "x=1.json", "x=2.json"]


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


_INTERRUPTED_SWEEP = """
import signal, sys
# Ctrl-C as in a terminal's foreground job: a test session started in the background
# of a non-interactive shell would otherwise pass SIGINT on ignored (POSIX)
signal.signal(signal.SIGINT, signal.default_int_handler)
from scenarios.sweeps.engine import PointSpec, run_points
from tests.scenarios import sweep_tasks
out, pid_dir = sys.argv[1], sys.argv[2]
points = [PointSpec(f"p{i}", {"x": i, "sleep": 0.1 if i < 2 else 60, "pid_dir": pid_dir})
          for i in range(6)]
try:
    run_points(points, sweep_tasks.sleepy, out, workers=2, progress=False)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(3)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
def test_ctrl_c_stops_at_once_and_keeps_finished_points(tmp_path):
    out, pids = tmp_path / "out", tmp_path / "pids"
    pids.mkdir()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", _INTERRUPTED_SWEEP, str(out), str(pids)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 15
        wanted = {"p0.json", "p1.json"}
        while time.monotonic() < deadline and not (
                (out / "points").is_dir() and wanted <= set(_files(out))
                and {"2.pid", "3.pid"} <= {p.name for p in pids.iterdir()}):
            time.sleep(0.05)
        t_int = time.monotonic()
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert time.monotonic() - t_int < 6, "did not stop at once"
    assert proc.returncode == 3 and "interrupted" in stdout, stderr
    assert _files(out) == ["p0.json", "p1.json"]            # finished ones, no *.tmp
    assert json.loads((out / "points" / "p1.json").read_text())["status"] == "ok"
    running = [int((pids / f"{i}.pid").read_text()) for i in (2, 3)]
    assert not any(_alive(pid) for pid in running), "a worker outlived the sweep"


def _bisection(name: str, limit: float, steps: int) -> Bisection:
    def make_point(x: float) -> PointSpec:
        return PointSpec(f"{name}__x={x!r}", {"x": x, "limit": limit, "sleep": 0.05})

    return Bisection(name, make_point, 0.0, 1.0,
                     lambda r: r["status"] == "ok" and r["result"]["success"], steps)


def test_bisection_chains_run_in_parallel_and_resume(tmp_path):
    chains = [_bisection("a", 0.37, 6), _bisection("b", 0.61, 6)]
    histories = run_chains(chains, sweep_tasks.threshold, tmp_path, workers=2, progress=False)
    for chain, limit in zip(chains, (0.37, 0.61), strict=True):
        history = histories[chain.name]
        assert len(history) == 8 and all(r["status"] == "ok" for r in history)
        lo, hi = chain.result(history)
        assert lo <= limit < hi and hi - lo == pytest.approx(1 / 2**6)
    spans = [[(r["result"]["t0"], r["result"]["t1"]) for r in histories[n]] for n in "ab"]
    assert any(a0 < b1 and b0 < a1 for a0, a1 in spans[0] for b0, b1 in spans[1]), \
        "the two chains did not run at the same time"
    assert len(_files(tmp_path)) == 16
    again = run_chains(chains, sweep_tasks.always_raise, tmp_path, workers=2, progress=False)
    assert again == histories
    (tmp_path / "points" / _files(tmp_path)[-1]).unlink()       # b's last point
    third = run_chains(chains, sweep_tasks.threshold, tmp_path, workers=2, progress=False)
    assert _comparable({n: h[-1] for n, h in third.items()}) == \
        _comparable({n: h[-1] for n, h in histories.items()})


def test_chains_asking_for_one_point_share_its_run(tmp_path):
    """Two bisections on the same points with different criteria (the stable area and its
    ISO zone A/B part): the points both ask for run once, the second chain waits for the
    first's record; each chain still brackets its own limit."""
    def make_point(x: float) -> PointSpec:
        return PointSpec(f"shared__x={x!r}", {"x": x, "limit": 0.37, "sleep": 0.05})

    def record_x(r: dict) -> float:
        return float(r["key"].split("=")[1])

    loose = Bisection("loose", make_point, 0.0, 1.0,
                      lambda r: r["status"] == "ok" and r["result"]["success"], 6)
    strict = Bisection("strict", make_point, 0.0, 1.0,
                       lambda r: r["status"] == "ok" and r["result"]["success"]
                       and record_x(r) <= 0.25, 6)
    histories = run_chains([loose, strict], sweep_tasks.threshold, tmp_path, workers=2,
                           progress=False)
    for chain, limit in ((loose, 0.37), (strict, 0.25)):
        lo, hi = chain.result(histories[chain.name])
        assert lo <= limit < hi and hi - lo == pytest.approx(1 / 2**6)
    xs = {record_x(r) for h in histories.values() for r in h}
    assert len(_files(tmp_path)) == len(xs) < 16      # 0, 1, 0.5, 0.25 shared
    shared = {0.0, 1.0, 0.5, 0.25}
    for x in shared:  # the same run in both histories: one task, one record
        a, b = ([r for r in histories[n] if record_x(r) == x] for n in ("loose", "strict"))
        assert a == b and len(a) == 1


def test_bisection_edges():
    ok = {"status": "ok", "result": {"success": True}}
    bad = {"status": "ok", "result": {"success": False}}
    chain = _bisection("c", 0.5, 3)
    assert chain.next_point([]).payload["x"] == 0.0
    low_fails = [{**bad, "key": chain.make_point(0.0).key}]
    assert chain.next_point(low_fails) is None and chain.result(low_fails) == (None, 0.0)
    high_ok = [{**ok, "key": chain.make_point(x).key} for x in (0.0, 1.0)]
    assert chain.next_point(high_ok) is None and chain.result(high_ok) == (1.0, None)
    with pytest.raises(ValueError, match="not this chain"):
        chain.next_point([{**ok, "key": "other"}])
    with pytest.raises(ValueError, match="duplicate"):
        run_chains([chain, _bisection("c", 0.1, 1)], sweep_tasks.threshold, ".")


def test_results_table_and_json(tmp_path):
    points = [PointSpec(f"x={i}", {"x": i, "fail": i == 1, "sleep": 0}) for i in range(3)]
    outcome = run_points(points, sweep_tasks.fail_if, tmp_path, in_process=True,
                         progress=False)
    write_results_table(outcome.records, tmp_path / "results.csv", lambda r: r)
    write_results_json(outcome.records, tmp_path / "results.json")
    with open(tmp_path / "results.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["key", "status", "attempts", "y", "nested.x", "nested.list",
                             "error"]
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert rows[2]["y"] == "4" and rows[2]["nested.list"] == "[1, 2]"
    assert rows[1]["y"] == "" and rows[1]["error"].startswith("ValueError: bad point 1")
    assert json.loads((tmp_path / "results.json").read_text()) == outcome.records
    assert not list(tmp_path.glob("*.tmp"))


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    yield cluster
    cluster.close()


def test_dask_backend_gives_the_same_records(tmp_path, dask_cluster):
    points = [PointSpec(f"x={i}", {"x": i, "fail": i == 3}) for i in range(6)]
    local = run_points(points, sweep_tasks.fail_if, tmp_path / "local", workers=2,
                       progress=False)
    dask = run_points(points, sweep_tasks.fail_if, tmp_path / "dask", progress=False,
                      scheduler=dask_cluster.scheduler_address)
    assert _comparable(dask.records) == _comparable(local.records)
    assert dask.failed == ["x=3"] and dask.records["x=3"]["attempts"] == 2
    assert len({r["worker"] for r in dask.records.values()}) == 2
    again = run_points(points, sweep_tasks.always_raise, tmp_path / "dask", progress=False,
                       scheduler=dask_cluster.scheduler_address)
    assert again.ran == 0


def test_dask_chains_and_a_killed_worker(tmp_path, dask_cluster):
    chains = [_bisection("a", 0.37, 4), _bisection("b", 0.61, 4)]
    histories = run_chains(chains, sweep_tasks.threshold, tmp_path / "c", progress=False,
                           scheduler=dask_cluster.scheduler_address)
    assert chains[0].result(histories["a"]) == (0.3125, 0.375)
    points = [PointSpec(f"x={i}", {"x": i, "die": i == 1, "marker_dir": str(tmp_path)})
              for i in range(4)]
    outcome = run_points(points, sweep_tasks.die, tmp_path / "d", progress=False,
                         scheduler=dask_cluster.scheduler_address)
    assert (tmp_path / "1.died").exists()                   # a worker did die
    assert outcome.failed == [] and outcome.records["x=1"]["result"]["y"] == 1
