"""``msds run --realtime``, ``msds controller-server`` and a run over the UDP link.

Loopback only; every server process is stopped by its test (SIGTERM, or SIGKILL in the
test of a lost controller, and killed in any case at the end). No timing is asserted.
"""

from __future__ import annotations

import dataclasses
import json
import os
import selectors
import signal
import socket
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

from fmus.model_data.records import DEFAULT_MODEL_FILE
from scenarios.cli.main import main
from scenarios.cosim.master.co_simulation import CoSimulation
from scenarios.cosim.system.description import unit_spec
from scenarios.cosim.udp.link_key import KEY_ENV
from scenarios.runs.run import master_settings, prepare
from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE, load_scenario
from scenarios.runs.units_setup import close_all, open_units, operation_signals

ROOT = Path(__file__).resolve().parents[3]
UDP_SCENARIO = ROOT / "scenarios" / "fig10_udp_controller.toml"
#: At standstill nothing is analysed and only the real-time figure is drawn (fast tests).
NO_SPEED = ("omega_inner_rad_s = 200.0", "omega_inner_rad_s = 0.0")
#: The link's key in these tests (both ends: MSDS_UDP_KEY).
KEY = "cli-test-key-0123456789"
REALTIME_KEYS = {"steps", "step_s", "misses", "miss_percent", "computation_us", "lateness_us",
                 "wall_time_s", "real_time_factor", "too_slow", "setup_us", "figure"}


@pytest.fixture(autouse=True)
def _link_key(monkeypatch):
    monkeypatch.setenv(KEY_ENV, KEY)


def _case(tmp_path: Path, source: Path, changes: list[tuple[str, str]]) -> Path:
    text = source.read_text()
    for old, new in changes:
        assert old in text
        text = text.replace(old, new)
    text = text.replace('model = ""', f'model = "{DEFAULT_MODEL_FILE}"')
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


@contextmanager
def _server(*args: str):
    """``msds controller-server --port 0`` in a subprocess: yields (process, port)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "scenarios.cli.main", "controller-server", "--port", "0", *args],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT), KEY_ENV: KEY})
    try:
        selector = selectors.DefaultSelector()
        selector.register(proc.stdout, selectors.EVENT_READ)
        assert selector.select(timeout=120.0), "the server printed nothing within 120 s"
        line = proc.stdout.readline()
        assert line.startswith("msds controller-server: listening on udp://127.0.0.1:"), line
        port = int(line.split("udp://127.0.0.1:")[1].split()[0])
        yield proc, port, line
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=30)
        proc.stdout.close()
        proc.stderr.close()


def test_run_realtime_reports_steps_misses_and_writes_the_figure(tmp_path, capsys):
    path = _case(tmp_path, DEFAULT_SCENARIO_FILE, [
        ("stop_time_s = 3.0", "stop_time_s = 0.02"), NO_SPEED,
        ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')])
    out = tmp_path / "out"
    assert main(["run", str(path), "--backend", "native", "--out", str(out), "--no-progress",
                 "--realtime"]) == 0
    printed = capsys.readouterr().out.splitlines()
    summary = json.loads((out / "linear" / "summary.json").read_text())
    rt = summary["realtime"]
    assert REALTIME_KEYS <= set(rt)
    # step 1 is the set-up step (the rotor builds its operator), then 799 paced ones
    assert summary["steps"] == 800 and rt["steps"] == 799 and len(rt["setup_us"]) == 1
    assert 0 <= rt["misses"] <= 799
    assert rt["figure"] == "realtime_latency.png"
    assert (out / "linear" / "realtime_latency.png").stat().st_size > 10_000
    lines = [line.strip() for line in printed if "real time" in line]
    assert lines[0].startswith(f"real time: 799 steps of 25 us, {rt['misses']} late (")
    slow = [line for line in lines if line.startswith("real time NOT kept")]
    assert len(slow) == (1 if rt["too_slow"] else 0)
    assert [line for line in printed if line.startswith("wrote ")][0].endswith(
        ", realtime_latency.png")


def test_a_bad_udp_address_is_one_line_and_exit_2(tmp_path, capsys):
    path = _case(tmp_path, UDP_SCENARIO, [('udp = "127.0.0.1:9750"',
                                           'udp = "no-such-host.invalid:9750"')])
    out = tmp_path / "out"
    assert main(["run", str(path), "--backend", "native", "--out", str(out),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("msds: error: case.toml: units.controller.udp: cannot resolve or "
                          "connect to 'no-such-host.invalid:9750': ")
    assert "\n" not in err
    assert not out.exists()


def test_an_address_that_cannot_be_connected_is_one_line_and_exit_2(tmp_path, capsys):
    path = _case(tmp_path, UDP_SCENARIO, [('udp = "127.0.0.1:9750"',
                                           'udp = "255.255.255.255:9750"')])
    assert main(["run", str(path), "--backend", "native", "--out", str(tmp_path / "out"),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("msds: error: case.toml: units.controller.udp: cannot resolve or connect "
                   "to '255.255.255.255:9750': Permission denied")


def test_the_server_refuses_a_port_in_use_with_one_line(capsys):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        assert main(["controller-server", "--port", str(port)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"msds: error: --host 127.0.0.1 --port {port}: cannot listen there: ")
    assert "\n" not in err


def test_a_run_against_the_controller_server_and_its_clean_stop(tmp_path, capsys):
    with _server("--scenario", str(UDP_SCENARIO)) as (proc, port, listening):
        assert "with the PID of fig10_udp_controller (kp 40, ki 100 1/s, kd 0.05 s, " \
               "T_s 2.5e-05 s), authenticated;" in listening
        path = _case(tmp_path, UDP_SCENARIO, [
            ('udp = "127.0.0.1:9750"', f'udp = "127.0.0.1:{port}"'),
            ("udp_timeout_s = 0.005", "udp_timeout_s = 5.0"), NO_SPEED,
            ("stop_time_s = 10.0", "stop_time_s = 0.02")])
        out = tmp_path / "out"
        for _ in range(2):  # two runs: the server resets on the second's init
            assert main(["run", str(path), "--backend", "native", "--out", str(out),
                         "--no-progress", "--realtime"]) == 0
        printed = capsys.readouterr().out
        assert "nmcm [native]: stable" in printed
        assert f"controller over udp://127.0.0.1:{port}: sent 801, received 801, timeouts 0, " \
               "stale 0, malformed 0, wrong MAC 0; round trip median/p99/max " in printed
        link = json.loads((out / "nmcm" / "summary.json").read_text())["links"]["controller"]
        assert link["sent"] == link["received"] == 801
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 0
        stdout, stderr = proc.communicate(timeout=30)
    # each run ends its session with a close: the second one's init is served at once
    assert stdout.strip() == ("msds controller-server: stopped after 2 runs, 1604 requests, "
                              "1602 answers (0 repeated), 0 stale, 0 malformed, 0 with a "
                              "wrong MAC, 0 inits refused")
    assert stderr == ""


def test_a_server_killed_mid_run_ends_it_controller_lost():
    n, timeout_s, kill_at = 4, 0.05, 100
    with _server() as (proc, port, _):
        scenario = load_scenario(UDP_SCENARIO)
        spec = unit_spec("controller", {"udp": f"127.0.0.1:{port}", "udp_timeout_s": timeout_s,
                                        "udp_max_timeouts": n}, "case.toml: units.controller",
                         ROOT)
        scenario = dataclasses.replace(
            scenario, units={"controller": spec},
            simulation=dataclasses.replace(scenario.simulation, stop_time_s=0.05))
        killed = {}

        class Kill:
            def before_step(self, k):
                if k == kill_at + 1:
                    proc.kill()
                    proc.wait(timeout=30)
                    killed["t"] = time.perf_counter()

            def after_step(self, k):
                pass

        model, system = prepare(scenario)
        handles = open_units(system, scenario, model, "nmcm", "native")
        try:
            result = CoSimulation(system, handles, operation_signals(scenario, model),
                                  master_settings(scenario, model)).run(None, Kill())
            lost_after = time.perf_counter() - killed["t"]
            link = handles["controller"].report()
        finally:
            close_all(handles)
    assert result.verdict.status == "controller lost"
    assert result.steps == kill_at + n
    assert n * timeout_s * 0.99 <= lost_after < n * timeout_s + 5.0  # loose: a busy machine
    assert link["received"] == kill_at + 1 and link["timeouts"] == n


@pytest.mark.parametrize("argv", [["run", "--help"], ["controller-server", "--help"]])
def test_help_names_the_new_options(argv, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    text = capsys.readouterr().out
    assert ("--realtime" in text) if argv[0] == "run" else ("--port" in text and "--host" in text)


def test_a_udp_controller_cannot_be_exported_as_ssp(tmp_path, capsys):
    assert main(["export-ssp", str(UDP_SCENARIO), "--out", str(tmp_path / "x.ssp")]) == 2
    assert capsys.readouterr().err.strip() == (
        "msds: error: fig10_udp_controller.toml: units.controller.udp: an external "
        "controller over UDP is no FMU (give the unit an fmu)")
    assert not (tmp_path / "x.ssp").exists()


def test_run_with_no_controller_listening_ends_controller_lost_and_exit_1(tmp_path, capsys):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:  # a port nobody serves
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    path = _case(tmp_path, UDP_SCENARIO, [
        ('udp = "127.0.0.1:9750"', f'udp = "127.0.0.1:{port}"'), NO_SPEED,
        ("udp_init_timeout_s = 1.0", "udp_init_timeout_s = 0.05")])
    out = tmp_path / "out"
    assert main(["run", str(path), "--backend", "native", "--out", str(out),
                 "--no-progress"]) == 1
    printed = capsys.readouterr().out
    assert (f"nmcm [native]: controller lost - unit 'controller': exitInitializationMode "
            f"returned timeout at t = 0 s: no answer from udp://127.0.0.1:{port} to the init "
            "message within 0.05 s") in printed
    summary = json.loads((out / "nmcm" / "summary.json").read_text())
    assert summary["verdict"]["status"] == "controller lost"
    assert summary["links"]["controller"]["received"] == 0
