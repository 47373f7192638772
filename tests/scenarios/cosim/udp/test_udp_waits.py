"""Every wait of the UDP link is bounded and interruptible (issue 22, item 3; row U21).

Loopback only; every process and thread is stopped by its test, every wait bounded.

* the bounds themselves are refused above (tests of the scenario keys in
  ``test_udp_controller.py``);
* a handle waiting for a controller that went silent, with the longest allowed timeout
  (10 s per step, 60 in a row), ends at once with ``interrupted`` when asked to stop;
* ``msds run`` against a controller that goes silent mid-run: SIGINT or SIGTERM ends it
  long before its 10 s timeout, exit 130 / 143, verdict ``interrupted``, the summary on
  disk.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from fmus.model_data.records import DEFAULT_MODEL_FILE
from scenarios.cosim.udp.controller_handle import (
    WAIT_SLICE_S,
    LinkInterruptedError,
    UDPControllerHandle,
    UDPControllerSettings,
)
from scenarios.cosim.udp.controller_server import ControllerResponder
from scenarios.cosim.udp.link import KIND_SAMPLE, LinkAuthenticator, decode
from scenarios.cosim.udp.link_key import KEY_ENV
from scenarios.runs.scenario_file import load_scenario
from scenarios.runs.units_setup import server_parameters
from tests.scenarios.scenario_builders import scenario_file_from

ROOT = Path(__file__).resolve().parents[4]
UDP_SCENARIO = ROOT / "scenarios" / "fig10_udp_controller.toml"
KEY = b"waits-test-key-0123456789"
#: The longest step timeout allowed, and as many in a row as the silence bound allows.
LONG = {"udp_timeout_s": 10.0, "udp_max_timeouts": 60}


class _GoesSilent:
    """The project's PID on a loopback socket (a thread) that stops answering after
    ``answered`` sample requests; ``silent`` is set then."""

    def __init__(self, answered: int) -> None:
        self.responder = ControllerResponder(server_parameters(load_scenario(UDP_SCENARIO)),
                                             KEY)
        self.answered = answered
        self.silent = threading.Event()
        self.stopping = threading.Event()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.02)
        self.port = self.sock.getsockname()[1]
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self._auth = LinkAuthenticator(KEY)

    def _serve(self) -> None:
        while not self.stopping.is_set():
            try:
                data, sender = self.sock.recvfrom(2048)
            except TimeoutError:
                continue
            request = decode(data, self._auth)
            if request.kind == KIND_SAMPLE and request.sequence > self.answered:
                self.silent.set()
                continue
            answer = self.responder.handle(data, sender)
            if answer is not None:
                self.sock.sendto(answer, sender)

    def __enter__(self) -> _GoesSilent:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stopping.set()
        self.thread.join(timeout=5.0)
        self.sock.close()
        assert not self.thread.is_alive()


def test_a_handle_waiting_for_a_silent_controller_stops_when_asked(monkeypatch):
    monkeypatch.setenv(KEY_ENV, KEY.decode())
    with _GoesSilent(answered=3) as serving:
        handle = UDPControllerHandle("controller", UDPControllerSettings(
            "127.0.0.1", serving.port, timeout_s=10.0, max_timeouts=60), 10)
        try:
            handle.start(0.0)
            handle.exit_initialization()
            for k in range(3):
                handle.do_step(k * 1e-4, 1e-4)
            timer = threading.Timer(0.3, handle.interrupt)
            timer.start()
            t0 = time.perf_counter()
            with pytest.raises(LinkInterruptedError) as info:
                handle.do_step(3e-4, 1e-4)  # no answer comes: 10 s, unless interrupted
            waited = time.perf_counter() - t0
            timer.join()
        finally:
            handle.close()
    assert info.value.verdict_status == "interrupted"
    assert str(info.value) == (
        "unit 'controller': doStep returned interrupted at t = 0.0003 s: a stop was "
        f"requested while waiting for udp://127.0.0.1:{serving.port}")
    assert handle.counters["timeouts"] == 0 and handle.counters["received"] == 4
    assert waited < 10.0  # it did not wait out the step's timeout (0.3 s + one slice)
    assert WAIT_SLICE_S == 0.1


def test_the_init_wait_of_up_to_600_s_stops_when_asked(monkeypatch):
    monkeypatch.setenv(KEY_ENV, KEY.decode())
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as mute:  # receives, never answers
        mute.bind(("127.0.0.1", 0))
        handle = UDPControllerHandle("controller", UDPControllerSettings(
            "127.0.0.1", mute.getsockname()[1], timeout_s=10.0, max_timeouts=60,
            init_timeout_s=600.0), 10)
        try:
            handle.start(0.0)
            handle.interrupt()  # e.g. a signal before the run's first wait
            with pytest.raises(LinkInterruptedError) as info:
                handle.exit_initialization()
        finally:
            handle.close()
        mute.settimeout(1.0)
        assert mute.recv(2048)[1] == 1  # the init was sent, then the wait ended at once
    assert str(info.value).startswith("unit 'controller': exitInitializationMode returned "
                                      "interrupted at t = 0 s: a stop was requested")


def _case(tmp_path: Path, port: int) -> Path:
    return scenario_file_from(tmp_path, [
        ('udp = "127.0.0.1:9750"', f'udp = "127.0.0.1:{port}"'),
        ("udp_timeout_s = 0.005", f"udp_timeout_s = {LONG['udp_timeout_s']}"),
        ("udp_max_timeouts = 10", f"udp_max_timeouts = {LONG['udp_max_timeouts']}"),
        ("omega_inner_rad_s = 200.0", "omega_inner_rad_s = 0.0"),
        ('model = ""', f'model = "{DEFAULT_MODEL_FILE}"')], base=UDP_SCENARIO)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_a_run_waiting_for_a_silent_controller_with_its_summary(
        tmp_path, signum):
    out = tmp_path / "out"
    with _GoesSilent(answered=400) as serving:
        proc = subprocess.Popen(
            [sys.executable, "-m", "scenarios.cli.main", "run",
             str(_case(tmp_path, serving.port)), "--backend", "native", "--out", str(out),
             "--no-progress"],
            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env={**os.environ, "PYTHONPATH": str(ROOT), KEY_ENV: KEY.decode()})
        try:
            assert serving.silent.wait(timeout=120.0), "the run never reached step 401"
            time.sleep(0.3)  # well inside the 10 s wait for step 401's answer
            assert proc.poll() is None
            proc.send_signal(signum)
            t0 = time.perf_counter()
            stdout, stderr = proc.communicate(timeout=60.0)
            ended_after = time.perf_counter() - t0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate(timeout=30)
    assert proc.returncode == 128 + signum, stderr
    assert ended_after < 10.0  # not the step's 10 s timeout, let alone 60 of them
    summary = json.loads((out / "nmcm" / "summary.json").read_text())
    assert summary["verdict"]["status"] == "interrupted"
    assert summary["steps"] == 401  # the step in progress, as when a unit fails in it
    link = summary["links"]["controller"]
    assert link["received"] == 401 and link["timeouts"] == 0
    name = signal.Signals(signum).name
    # the step in progress counts as reached, as when a unit fails in it (t = 401 h)
    assert f"msds run: {name}: stopped at t = 0.010025 s" in stderr
    assert "nmcm [native]: interrupted - unit 'controller': doStep returned interrupted at " \
           "t = 0.01 s: a stop was requested while waiting for udp://127.0.0.1:" in stdout
