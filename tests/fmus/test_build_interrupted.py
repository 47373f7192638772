"""A build killed or stopped by a signal leaves no running child and no temporary folder.

Issue 22, rows B01 and B03: ``kill -9`` of ``msds build`` used to leave its
``kernel_export.py`` child running and a ``msds_fmus_*`` folder in the temporary
directory; SIGTERM printed nothing. Each build here has its own temporary directory
(``TMPDIR``) and an empty cache (so the kernels are really compiled, by a child), and is
stopped within seconds of its child's start.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import pytest

from fmus.build_scratch import MARKER, PREFIX, build_scratch, remove_stale_scratch

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="reads /proc; the children end by prctl (Linux)")


def _children(pid: int) -> list[int]:
    found = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found += [int(p) for p in (task / "children").read_text().split()]
        except OSError:
            pass
    return found


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def _running(pid: int, marker: str) -> bool:
    """Whether ``pid`` still runs the command holding ``marker`` (not a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state != "Z" and marker in _cmdline(pid)


def _wait_for(predicate, timeout_s: float, what: str):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"not within {timeout_s:g} s: {what}")


def _start_build(tmp_path: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp_path / "tmp"),
           "XDG_CACHE_HOME": str(tmp_path / "cache")}
    (tmp_path / "tmp").mkdir(exist_ok=True)
    return subprocess.Popen([sys.executable, "-m", "scenarios.cli.main", "build", "--force",
                             "--dest", str(tmp_path / "fmus")], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _end(process: subprocess.Popen) -> None:
    """Kill ``process`` if it still runs and reap it (a test's clean-up)."""
    if process.poll() is None:
        process.kill()
        process.communicate(timeout=30)


def _kernel_export_child(parent: subprocess.Popen) -> int:
    def found() -> int | None:
        if parent.poll() is not None:
            raise AssertionError(f"the build ended first: {parent.communicate()}")
        hits = [p for p in _children(parent.pid) if "kernel_export.py" in _cmdline(p)]
        return hits[0] if hits else None

    return _wait_for(found, 90.0, "the build started its kernel_export.py child")


def _scratch_folders(tmp_path: Path) -> list[Path]:
    return sorted((tmp_path / "tmp").glob(f"{PREFIX}*"))


def test_killed_build_leaves_no_child_and_the_next_build_removes_its_folder(tmp_path):
    first = _start_build(tmp_path)
    try:
        child = _kernel_export_child(first)
        first.kill()  # kill -9: no clean-up in the build
        first.communicate(timeout=30)
        _wait_for(lambda: not _running(child, "kernel_export.py"), 10.0,
                  f"the kernel_export.py child {child} ended with its parent")
    finally:
        _end(first)
    left = _scratch_folders(tmp_path)
    assert [f.name.split("_")[2] for f in left] == [str(first.pid)]
    assert json.loads((left[0] / MARKER).read_text())["pid"] == first.pid

    second = _start_build(tmp_path)
    try:
        child = _kernel_export_child(second)
        assert not left[0].exists(), "the next build did not remove the killed one's folder"
        assert [f.name.split("_")[2] for f in _scratch_folders(tmp_path)] == [str(second.pid)]
        second.send_signal(signal.SIGTERM)
        _, err = second.communicate(timeout=30)
    finally:
        _end(second)
    assert second.returncode == 143
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("msds build: stopped by SIGTERM;"), err
    assert _scratch_folders(tmp_path) == []
    assert not _running(child, "kernel_export.py")
    assert not (tmp_path / "fmus" / "manifest.json").exists()


def test_sigint_stops_a_build_in_one_line_exit_130(tmp_path):
    build = _start_build(tmp_path)
    try:
        child = _kernel_export_child(build)
        build.send_signal(signal.SIGINT)
        _, err = build.communicate(timeout=30)
    finally:
        _end(build)
    assert build.returncode == 130
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("msds build: stopped by SIGINT;"), err
    assert _scratch_folders(tmp_path) == []
    assert not _running(child, "kernel_export.py")


def test_run_child_ends_with_its_parent_killed(tmp_path):
    parent_script = textwrap.dedent("""
        import sys
        from fmus.child_processes import run_child
        run_child([sys.executable, "-c", "import time; time.sleep(60)  # msds-test-sleeper"])
    """)
    parent = subprocess.Popen([sys.executable, "-c", parent_script], cwd=ROOT,
                              env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        child = _wait_for(lambda: next((p for p in _children(parent.pid)
                                        if "msds-test-sleeper" in _cmdline(p)), None),
                          30.0, "the parent started its child")
        parent.kill()
        parent.wait(timeout=10)
        _wait_for(lambda: not _running(child, "msds-test-sleeper"), 5.0,
                  "the child ended with its parent")
    finally:
        parent.kill()
        parent.wait(timeout=10)


def _dead_pid() -> int:
    probe = subprocess.Popen([sys.executable, "-c", "pass"])
    probe.wait(timeout=30)
    return probe.pid


def _folder(tmp: Path, pid: int, marker: dict | None, token: str = "0123abcd") -> Path:
    folder = tmp / f"{PREFIX}{pid}_{token}"
    folder.mkdir()
    (folder / "work.txt").write_text("x")
    if marker is not None:
        (folder / MARKER).write_text(json.dumps(marker))
    return folder


def test_only_folders_of_dead_builds_are_removed(tmp_path):
    dead, me = _dead_pid(), os.getpid()
    stale = _folder(tmp_path, dead, {"pid": dead, "start_ticks": None})
    # our own pid, but a start time that is not ours: the pid was reused
    reused = _folder(tmp_path, me, {"pid": me, "start_ticks": 1}, token="89abcdef")
    alive = _folder(tmp_path, me, {"pid": me}, token="00000000")
    no_marker = _folder(tmp_path, dead, None, token="11111111")
    other_pid = _folder(tmp_path, dead, {"pid": me}, token="22222222")
    foreign = tmp_path / f"{PREFIX}{dead}_notours"
    foreign.mkdir()
    (foreign / MARKER).write_text(json.dumps({"pid": dead}))
    users = tmp_path / "msds_fmus_abc"
    users.mkdir()

    removed = remove_stale_scratch(tmp_path)

    assert sorted(removed) == sorted([stale, reused])
    assert not stale.exists() and not reused.exists()
    for kept in (alive, no_marker, other_pid, foreign, users):
        assert kept.is_dir(), kept


def test_build_scratch_is_removed_and_tempdir_restored_on_an_error(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr(tempfile, "tempdir", None)
    with pytest.raises(KeyboardInterrupt), build_scratch() as folder:
        assert tempfile.gettempdir() == str(folder)
        assert os.environ["TMPDIR"] == str(folder)
        assert json.loads((folder / MARKER).read_text())["pid"] == os.getpid()
        Path(tempfile.mkdtemp()).joinpath("partial").write_text("x")
        raise KeyboardInterrupt
    assert not folder.exists()
    assert os.environ["TMPDIR"] == str(tmp_path)
    assert tempfile.gettempdir() == str(tmp_path)
