"""S12c: a signal stops a long run, the summary is on disk first, and a second signal
aborts the post-processing at once (exit 128 + the first signal, the summary saying
what is missing)."""

from __future__ import annotations

import json
import os
import queue
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from tests.scenarios.scenario_builders import scenario_file_from

ROOT = Path(__file__).resolve().parents[3]


def _long_case(tmp_path: Path) -> Path:
    """The default scenario, one model, 200 s, recording every step (40 kHz): a record
    of about 2 MB per simulated second."""
    return scenario_file_from(tmp_path, [
        ("stop_time_s = 3.0", "stop_time_s = 200.0"),
        ("output_interval_s = 1.0e-4", "output_interval_s = 2.5e-5"),
        ('amb_models = ["nmcm", "linear"]', 'amb_models = ["nmcm"]')], name="long.toml")


def _reader(stream, lines: queue.Queue) -> None:
    """Put every piece of ``stream`` that ends in a newline or a carriage return (tqdm)."""
    for piece in iter(lambda: stream.readline(), ""):
        for part in re.split(r"(?<=\r)", piece):
            lines.put(part)
    lines.put(None)


def _wait_for(lines: queue.Queue, pattern: str, timeout_s: float, seen: list[str]) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            part = lines.get(timeout=0.1)
        except queue.Empty:
            continue
        if part is None:
            return False
        seen.append(part)
        if re.search(pattern, part):
            return True
    return False


@pytest.mark.parametrize(("second", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 130)])
def test_a_second_signal_aborts_the_post_processing_with_the_summary_on_disk(
        tmp_path, second, status):
    path = _long_case(tmp_path)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    stdout_path = tmp_path / "stdout.txt"
    with stdout_path.open("w") as stdout_file:
        proc = subprocess.Popen([sys.executable, "-m", "scenarios.cli.main", "run", str(path),
                                 "--backend", "native", "--out", str(out)],
                                cwd=ROOT, env=env, stdout=stdout_file,
                                stderr=subprocess.PIPE, text=True, bufsize=1)
    lines: queue.Queue = queue.Queue()
    seen: list[str] = []
    reader = threading.Thread(target=_reader, args=(proc.stderr, lines), daemon=True)
    reader.start()
    try:
        # the progress bar shows thousands of steps done: the run is stepping
        assert _wait_for(lines, r"\d(\.\d+)?k/", 180.0, seen), "".join(seen)[-2000:]
        time.sleep(1.5)
        proc.send_signal(signal.SIGINT)
        assert _wait_for(lines, r"msds run: post-processing nmcm", 60.0, seen), \
            "".join(seen)[-2000:]
        summary_path = out.parent.glob(".out.partial-*/nmcm/summary.json")
        first = json.loads(next(summary_path).read_text())  # on disk before the rest
        assert first["verdict"]["status"] == "interrupted"
        assert first["post_processing"]["state"] == "running"
        proc.send_signal(second)
        proc.wait(timeout=60)  # a bounded end, not a speed test
    finally:
        proc.kill()
        proc.wait()
    reader.join(timeout=10)
    stderr = "".join(seen)
    while not lines.empty():
        stderr += lines.get() or ""
    stdout = stdout_path.read_text()
    assert proc.returncode == status, stderr[-2000:]
    summary = json.loads((out / "nmcm" / "summary.json").read_text())
    assert summary["verdict"]["status"] == "interrupted"
    assert summary["stopped_by_signal"] == "SIGINT"
    post = summary["post_processing"]
    assert post["state"] == "aborted"
    assert post["aborted_by"] == signal.Signals(second).name
    assert post["missing"], post  # something was left undone
    assert "figures" in post["missing"]
    on_disk = sorted(p.name for p in (out / "nmcm").iterdir())
    assert on_disk == sorted([*post["written"], "summary.json"])  # no half-written file
    assert not list(out.rglob("*.partial"))
    assert not list(tmp_path.glob(".out.partial-*"))  # the folder was put in place
    manifest = json.loads((out / "msds-results.json").read_text())
    assert "nmcm/summary.json" in manifest["files"]
    assert f"{signal.Signals(second).name}: post-processing of nmcm aborted; missing: " \
        in stderr, stderr[-3000:]
    assert "nmcm [native]: interrupted" in stdout
