"""SIGTERM ends a sweep as Ctrl-C does: one line, exit 143, its folder says it is not
complete, the finished points kept (issue 22, item 3)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from scenarios.runs.results_folder import MANIFEST
from tests.scenarios.scenario_builders import scenario_file_from

ROOT = Path(__file__).resolve().parents[3]


def test_sigterm_during_a_sweep_keeps_its_points_and_says_it_stopped(tmp_path):
    scenario = scenario_file_from(tmp_path, [
        ("stop_time_s = 3.0", "stop_time_s = 0.4"),
        ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')], name="short.toml")
    out = tmp_path / "sweep"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "scenarios.cli.main", "sweep", str(scenario), "--param",
         "load.force_n", "--values", "0:300:40", "--workers", "1", "--no-progress",
         "--out", str(out)], cwd=ROOT, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 240.0
        while not list((out / "points").glob("*.json")) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.2)
        assert list((out / "points").glob("*.json")), "no point finished in 240 s"
        proc.send_signal(signal.SIGTERM)
        t0 = time.monotonic()
        _, stderr = proc.communicate(timeout=60)
        ended_s = time.monotonic() - t0
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 143, stderr
    assert stderr.strip().splitlines()[-1] == (
        "msds sweep: stopped by SIGTERM; every finished point is kept in the output's "
        "points/ folder, run the same command again to resume")
    assert ended_s < 30.0  # one point's run at most, not the remaining 39
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["complete"] is False
    assert manifest["folders"] == ["points"]
    kept = [p.name for p in (out / "points").glob("*.json")]
    assert 1 <= len(kept) < 40
    assert not (out / "results.csv").exists()  # never claims a finished sweep
