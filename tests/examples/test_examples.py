"""The scripts of ``examples/`` run as a user runs them, and write what they say.

Each test runs one script in a subprocess (this Python, the working directory a fresh
temporary folder, the source tree on ``PYTHONPATH``) with its short options (a stop
time of 0.05-0.1 s, one AMB model, the native backend where the script offers it) and
checks the exit status and the files and numbers it wrote. Slow for unit tests, about
10-20 s each on a 2-core machine: every script is a new Python process that imports
numpy, scipy, numba and matplotlib and loads the compiled kernels, and the SSP example
needs the FMUs (built once per session, about 10 s with the kernel cache warm).
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
#: The first bytes of every PNG file.
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _run(script: str, *args: str, cwd: Path, timeout_s: float = 600.0) -> str:
    """Run ``examples/<script>`` in ``cwd``; its standard output (exit status 0 asserted)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout_s, check=False)
    assert done.returncode == 0, f"{script} exit {done.returncode}:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def _summary(folder: Path, amb_model: str) -> dict:
    return json.loads((folder / "summary.json").read_text(encoding="utf-8"))[amb_model]


def test_every_example_has_a_docstring_saying_how_to_run_it():
    scripts = sorted(EXAMPLES.glob("*.py"))
    assert [p.name for p in scripts] == [
        "own_controller_fmu.py", "run_and_plot_disk1.py", "ssp_in_libcosim.py",
        "sweep_load.py", "udp_controller_loopback.py"]
    texts = {path.name: path.read_text(encoding="utf-8") for path in scripts}
    assert [name for name, text in texts.items() if not text.startswith('"""')] == []
    assert [name for name, text in texts.items()
            if f"python examples/{name}" not in text] == []


def test_run_and_plot_disk1_writes_the_figure_and_the_results_folder(tmp_path):
    out = _run("run_and_plot_disk1.py", "--stop-time-s", "0.05", "--amb-model", "linear",
               "--backend", "native", "--out", "out", cwd=tmp_path)
    png = tmp_path / "out" / "disk1.png"
    data = png.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (1210, 495)  # 11 x 4.5 in at 110 dpi
    summary = _summary(tmp_path / "out" / "run", "linear")
    assert summary["verdict"]["status"] == "stable"
    assert summary["stop_time_s"] == 0.05
    assert summary["backend"] == "native"
    low, high = (float(v) for v in re.search(r"second half (\S+) to (\S+) m", out).groups())
    assert 1e-7 < low < high < 2.5e-4  # m: moving, well inside the 0.5 mm air gap


def test_sweep_load_reads_one_row_per_load(tmp_path):
    out = _run("sweep_load.py", "--values", "0", "200", "--stop-time-s", "0.1",
               "--amb-model", "linear", "--workers", "1", "--out", "out", cwd=tmp_path)
    table = tmp_path / "out" / "sweep" / "results.csv"
    with table.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["load.force_n"]) for r in rows] == [0.0, 200.0]
    assert [(r["amb_model"], r["verdict"]) for r in rows] == [("linear", "stable")] * 2
    for row in rows:
        amplitude = float(row["disk1_y_fo_m"])
        assert 1e-7 < amplitude < 2.5e-4, row
    currents = [float(r["amb1_y_current_max_a"]) for r in rows]
    assert currents[1] > currents[0]  # the load is carried by the AMBs' currents
    assert f"read {Path('out') / 'sweep' / 'results.csv'} (2 rows)" in out
    # the copy of the scenario file has the short stop time and finds the model
    copy = (tmp_path / "out" / "fig10_loaded.toml").read_text(encoding="utf-8")
    assert "\nstop_time_s = 0.1\n" in copy


def test_own_controller_fmu_equals_the_builtin_controller(tmp_path):
    out = _run("own_controller_fmu.py", "--stop-time-s", "0.05", "--backend", "native",
               "--amb-model", "linear", "--out", "out", cwd=tmp_path)
    assert (tmp_path / "out" / "fmus" / "PIDBoard.fmu").is_file()
    for folder in ("own_controller", "builtin"):
        summary = _summary(tmp_path / "out" / folder, "linear")
        assert summary["verdict"]["status"] == "stable", folder
    differences = re.findall(r"^  (controller\.i_\w+|rotor\.\w+) +(\S+) (A|m)$", out, re.M)
    assert len(differences) == 8, out
    assert [float(d) for _, d, _ in differences] == [0.0] * 8  # PIDBoard is the PID, bit for bit


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory) -> Path:
    """The FMUs (built-in, PIDBoard, OperationSignals) built once for the SSP example."""
    from fmus.build import build_fmus

    dest = tmp_path_factory.mktemp("example_fmus")
    build_fmus(dest)
    return dest


def test_ssp_in_libcosim_equals_the_masters_jacobi_run(tmp_path, fmu_dir):
    pytest.importorskip("libcosimpy", reason="libcosim: pip install -e '.[engines]'")
    out = _run("ssp_in_libcosim.py", "--stop-time-s", "0.05", "--fmu-dir", str(fmu_dir),
               "--out", "out", cwd=tmp_path)
    assert (tmp_path / "out" / "fig9_unloaded.ssp").is_file()
    assert "libcosim: 2000 steps of 2.5e-05 s" in out
    differences = re.findall(r"max \|libcosim - master\| of rotor\.[xy]_disk1: (\S+) m", out)
    assert [float(d) for d in differences] == [0.0, 0.0], out
    assert _summary(tmp_path / "out" / "master_jacobi", "nmcm")["coupling"] == "jacobi"


def test_udp_controller_loopback_equals_the_builtin_controller(tmp_path):
    # a 5 s wait for each answer: a busy machine's late answer must not hold the currents
    out = _run("udp_controller_loopback.py", "--stop-time-s", "0.1", "--port", "0",
               "--udp-timeout-s", "5", "--out", "out", cwd=tmp_path)
    assert "msds controller-server: listening on udp://127.0.0.1:" in out
    assert "msds controller-server: stopped after 1 runs" in out
    summary = _summary(tmp_path / "out" / "udp", "nmcm")
    assert summary["verdict"]["status"] == "stable"
    link = summary["links"]["controller"]
    assert (link["sent"], link["received"], link["timeouts"], link["bad_mac"]) == \
        (4001, 4001, 0, 0)
    assert link["authenticated"] is True
    assert math.isfinite(link["round_trip_us"]["median"])
    difference = float(re.search(r"control currents (\S+) A", out)[1])
    assert difference == 0.0
    assert (tmp_path / "out" / "link.key").stat().st_mode & 0o777 == 0o600
