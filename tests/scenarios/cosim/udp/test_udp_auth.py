"""The controller link admits only its client (issue 22, item 2; row U19).

Loopback only; every server thread is stopped by its test, every wait is bounded.

* a forged ``init`` during a run (no MAC, another key, or a key holder's from another
  address) changes nothing: the run equals the built-in controller's bit for bit, the
  server counts and logs them (one line each), the session goes on;
* a second client is refused (``refused`` answer, one logged line): its run ends
  ``controller lost`` at once; after the first one's ``close`` it is served;
* a plant whose key differs never starts a session (one clear line on each side);
* the key: from a file (mode 0600, relative to the scenario) or ``MSDS_UDP_KEY``, never
  shorter than 16 bytes; none at all only when asked for (``udp_insecure``);
  ``msds controller-key`` writes one; a non-loopback server warns.
"""

from __future__ import annotations

import os
import socket
import threading
from pathlib import Path

import pytest

from fmus.model_data.records import ModelFileError
from scenarios.cli.main import main
from scenarios.cosim.udp.controller_handle import (
    ControllerLostError,
    UDPControllerHandle,
    UDPControllerSettings,
)
from scenarios.cosim.udp.controller_server import (
    ControllerResponder,
    ControllerServer,
    ServerSettings,
    exposure_warning,
)
from scenarios.cosim.udp.link import (
    KIND_INIT,
    KIND_REFUSED,
    Datagram,
    LinkAuthenticator,
    decode,
    encode,
)
from scenarios.cosim.udp.link_key import KEY_ENV, LinkKeyError, read_key_file, resolve_key
from scenarios.runs.run import prepare, run_model, simulate
from scenarios.runs.units_setup import check_udp_addresses, server_parameters
from tests.scenarios.scenario_builders import scenario_from

KEY = b"auth-test-key-0123456789"
AUTH = LinkAuthenticator(KEY)
X0 = (1e-5, -2e-5, 3e-5, 0.0, 1e-6, -1e-6)


@pytest.fixture(autouse=True)
def _link_key(monkeypatch):
    monkeypatch.setenv(KEY_ENV, KEY.decode())


class _Server:
    """The project's PID server on a loopback port in a thread, its log kept."""

    def __init__(self, key: bytes | None = KEY) -> None:
        self.lines: list[str] = []
        self.responder = ControllerResponder(server_parameters(scenario_from()), key,
                                             log=self.lines.append)
        self.server = ControllerServer(self.responder, ServerSettings("127.0.0.1", 0, 0.02))
        self.port = self.server.address[1]
        self.thread = threading.Thread(target=self.server.serve, daemon=True)

    def __enter__(self) -> _Server:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.server.stop()
        self.thread.join(timeout=5.0)
        self.server.close()
        assert not self.thread.is_alive()


def _udp(port: int, **keys) -> dict:
    return {"controller": {"udp": f"127.0.0.1:{port}", "udp_timeout_s": 5.0, **keys}}


def _init(session: int, auth: LinkAuthenticator) -> bytes:
    return encode(Datagram(KIND_INIT, session, 0, 0.0, 0.0, X0), auth)


def test_forged_inits_during_a_run_change_nothing():
    builtin = scenario_from(stop_time_s=0.03)
    reference, _ = run_model(builtin, "linear", "native", *prepare(builtin))
    forgeries = {"no MAC": _init(1, LinkAuthenticator(None)),
                 "another key": _init(2, LinkAuthenticator(b"the attacker's own key")),
                 "a key holder elsewhere": _init(3, AUTH)}
    with _Server() as serving, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as attacker:
        attacker.settimeout(5.0)
        scenario = scenario_from(stop_time_s=0.03, units=_udp(serving.port))
        model, system = prepare(scenario)
        from scenarios.cosim.master.co_simulation import CoSimulation
        from scenarios.runs.run import master_settings
        from scenarios.runs.units_setup import close_all, open_units, operation_signals

        answers = []

        class Forger:  # mid-run, from another socket: each forgery twice
            def before_step(self, k):
                if k == 600:
                    for data in [*forgeries.values()] * 2:
                        attacker.sendto(data, ("127.0.0.1", serving.port))
                    answers.append(attacker.recv(2048))  # the key holder's: refused
                    answers.append(attacker.recv(2048))

            def after_step(self, k):
                pass

        handles = open_units(system, scenario, model, "linear", "native")
        try:
            result = CoSimulation(system, handles, operation_signals(scenario, model),
                                  master_settings(scenario, model)).run(None, Forger())
        finally:
            close_all(handles)
        attacker.settimeout(0.2)
        with pytest.raises(TimeoutError):  # nothing else came back
            attacker.recv(2048)
        port = attacker.getsockname()[1]
    assert result.verdict.status == reference.verdict.status == "stable"
    assert result.steps == reference.steps == 1200
    assert result.series.values.tobytes() == reference.series.values.tobytes()
    assert [decode(a, AUTH)[:3] for a in answers] == [(KIND_REFUSED, 3, 0)] * 2
    c = serving.responder.counters
    assert (c["runs"], c["bad_mac"], c["refused"], c["closed"]) == (1, 4, 2, 1)
    assert c["answers"] == 1201 and c["errors"] == 0
    assert len(serving.lines) == 2  # once per sender and cause, not per datagram
    assert serving.lines[0] == (f"dropped a datagram with a wrong MAC from 127.0.0.1:{port} "
                                "(another key, or not the plant); further ones from there "
                                "are counted, not logged")
    assert serving.lines[1].startswith(f"refused an init from 127.0.0.1:{port} (session "
                                       "0000000000000003): serving 127.0.0.1:")
    assert serving.lines[1].endswith("), one session at a time")


def test_a_flood_at_both_ends_during_a_run_is_dropped_and_changes_nothing():
    builtin = scenario_from(stop_time_s=0.03)
    reference, _ = run_model(builtin, "linear", "native", *prepare(builtin))
    flood = 300
    with _Server() as serving, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as attacker:
        scenario = scenario_from(stop_time_s=0.03, units=_udp(serving.port))
        model, system = prepare(scenario)
        from scenarios.cosim.master.co_simulation import CoSimulation
        from scenarios.runs.run import master_settings
        from scenarios.runs.units_setup import close_all, open_units, operation_signals

        handles = open_units(system, scenario, model, "linear", "native")
        plant = handles["controller"].local_address

        class Flooder:
            def before_step(self, k):
                if k % 100 == 0 and k <= 1000:  # 10 bursts
                    for j in range(flood // 10):
                        garbage = os.urandom(100) if j % 2 else _init(k + j, LinkAuthenticator(
                            b"not the key, but 16+ bytes"))
                        attacker.sendto(garbage, ("127.0.0.1", serving.port))
                        # forged currents at the plant: its socket is connected to the
                        # server, the kernel drops them before the plant sees them
                        attacker.sendto(encode(Datagram(3, 0, k, 0.0, 0.0, (3.0,) * 6), AUTH),
                                        plant)

            def after_step(self, k):
                pass

        try:
            result = CoSimulation(system, handles, operation_signals(scenario, model),
                                  master_settings(scenario, model)).run(None, Flooder())
            link = handles["controller"].report()
        finally:
            close_all(handles)
    assert result.series.values.tobytes() == reference.series.values.tobytes()
    assert link["received"] == 1201 and link["timeouts"] == 0
    assert link["stale"] == link["malformed"] == link["bad_mac"] == 0  # never seen
    c = serving.responder.counters
    # random bytes are malformed (wrong size or version) or fail the MAC; never answered
    assert c["bad_mac"] + c["malformed"] == flood and c["runs"] == 1
    assert c["answers"] == 1201 and c["refused"] == 0
    assert len(serving.lines) == 1  # one line for the one sender


def _handle(port: int, **settings) -> UDPControllerHandle:
    settings = {"timeout_s": 0.5, "init_timeout_s": 5.0, **settings}
    handle = UDPControllerHandle("controller", UDPControllerSettings(
        "127.0.0.1", port, **settings), 10)
    handle.real[:6] = X0
    handle.start(0.0)
    return handle


def test_a_second_client_is_refused_in_one_line_and_served_after_the_first_closes():
    with _Server() as serving:
        first, second = _handle(serving.port), _handle(serving.port)
        try:
            first.exit_initialization()
            first.do_step(0.0, 1e-4)
            with pytest.raises(ControllerLostError) as info:
                second.exit_initialization()
            assert str(info.value) == (
                "unit 'controller': exitInitializationMode returned refused at t = 0 s: the "
                f"controller at udp://127.0.0.1:{serving.port} serves another session (one "
                "at a time): end that run, or wait for it to end")
            first.do_step(1e-4, 1e-4)  # the first session goes on
            assert first.counters["received"] == 3 and first.counters["timeouts"] == 0
            first.close()
            second.start(0.0)
            second.exit_initialization()  # now served
            second.do_step(0.0, 1e-4)
            assert second.counters["received"] == 2
        finally:
            first.close()
            second.close()
    refused = [line for line in serving.lines if line.startswith("refused an init")]
    assert len(refused) == 1 and len(serving.lines) == 1
    assert serving.responder.counters["runs"] == 2


def test_a_plant_with_another_key_never_starts_a_session(monkeypatch):
    with _Server(key=b"the server's key, not the plant's") as serving:
        scenario = scenario_from(stop_time_s=0.01, units=_udp(
            serving.port, udp_timeout_s=0.05, udp_init_timeout_s=0.3))
        outcome = simulate(scenario, "linear", "native", *prepare(scenario))
    verdict = outcome.result.verdict
    assert verdict.status == "controller lost" and outcome.result.steps == 0
    assert verdict.message.endswith(
        "to the init message within 0.3 s (is a controller, e.g. `msds controller-server "
        f"--port {serving.port}`, listening there, with the same key?)")
    c = serving.responder.counters
    assert c["runs"] == 0 and c["answers"] == 0 and c["bad_mac"] >= 2
    assert len(serving.lines) == 1 and "with a wrong MAC from 127.0.0.1:" in serving.lines[0]


def test_an_insecure_plant_and_server_work_and_a_keyed_plant_refuses_their_answers():
    with _Server(key=None) as serving:
        insecure = _handle(serving.port, insecure=True)
        try:
            insecure.exit_initialization()
            insecure.do_step(0.0, 1e-4)
            assert insecure.counters["received"] == 2 and insecure.report()[
                "authenticated"] is False
        finally:
            insecure.close()
        keyed = _handle(serving.port, timeout_s=0.05)  # the key from MSDS_UDP_KEY
        try:
            with pytest.raises(ControllerLostError):
                keyed.exit_initialization()  # answered without a MAC: dropped
            assert keyed.counters["bad_mac"] >= 1 and keyed.counters["received"] == 0
        finally:
            keyed.close()


# -- the key ---------------------------------------------------------------------------------
def _key_file(tmp_path: Path, text: str, mode: int = 0o600) -> Path:
    path = tmp_path / "link.key"
    path.write_text(text)
    path.chmod(mode)
    return path


def test_the_key_comes_from_the_file_else_the_variable_else_nowhere(tmp_path):
    path = _key_file(tmp_path, "  " + "ab" * 16 + "\n")
    assert read_key_file(path) == b"ab" * 16
    assert resolve_key(path, False, environ={KEY_ENV: "x" * 20}) == b"ab" * 16
    assert resolve_key(None, False, environ={KEY_ENV: "x" * 20}) == b"x" * 20
    assert resolve_key(None, True, environ={KEY_ENV: "x" * 20}) is None
    with pytest.raises(LinkKeyError) as info:
        resolve_key(None, False, "udp_insecure = true", environ={})
    assert str(info.value) == (
        "no key for the authenticated UDP link: give a key file (mode 0600; `msds "
        "controller-key PATH` writes one) or set MSDS_UDP_KEY, or choose an unauthenticated "
        "development link with udp_insecure = true")


@pytest.mark.skipif(os.name != "posix", reason="file modes are POSIX")
@pytest.mark.parametrize(("text", "mode", "message"), [
    ("ab" * 16, 0o644, "readable or writable by group/others (mode 0644); keep it private: "
                       "chmod 600 {path}"),
    ("ab" * 16, 0o620, "readable or writable by group/others (mode 0620); keep it private: "
                       "chmod 600 {path}"),
    ("short key\n", 0o600, "the key is 9 bytes, expected at least 16 (`msds controller-key "
                           "PATH` writes a good one)"),
])
def test_a_bad_key_file_is_one_line_naming_it(tmp_path, text, mode, message):
    path = _key_file(tmp_path, text, mode)
    with pytest.raises(LinkKeyError) as info:
        read_key_file(path)
    assert str(info.value) == f"key file {path}: " + message.format(path=path)


def test_a_short_key_in_the_variable_is_refused_naming_it():
    with pytest.raises(LinkKeyError) as info:
        resolve_key(None, False, environ={KEY_ENV: "0123456789"})
    assert str(info.value).startswith("environment variable MSDS_UDP_KEY: the key is 10 "
                                      "bytes, expected at least 16")


def test_the_scenario_key_file_is_relative_to_the_scenario_and_checked_before_the_run(
        tmp_path, monkeypatch):
    monkeypatch.delenv(KEY_ENV)
    path = _key_file(tmp_path, "cd" * 16, 0o640)
    scenario = scenario_from(units=_udp(9, udp_key_file="link.key"),
                             source=tmp_path / "test_scenario.toml")
    assert scenario.units["controller"].udp.key_file == path
    _, system = prepare(scenario)
    with pytest.raises(ModelFileError) as info:
        check_udp_addresses(system, scenario)
    assert str(info.value) == (
        f"test_scenario.toml: units.controller.udp_key_file: key file {path}: readable or "
        f"writable by group/others (mode 0640); keep it private: chmod 600 {path}")
    path.chmod(0o600)
    check_udp_addresses(system, scenario)  # now accepted
    bare = scenario_from(units=_udp(9))
    with pytest.raises(ModelFileError) as info:
        check_udp_addresses(prepare(bare)[1], bare)
    assert str(info.value).startswith("test_scenario.toml: units.controller: no key for the "
                                      "authenticated UDP link: ")


def test_controller_key_writes_a_private_key_once(tmp_path, capsys):
    path = tmp_path / "new.key"
    assert main(["controller-key", str(path)]) == 0
    text = path.read_text()
    assert len(text) == 65 and text.endswith("\n") and int(text, 16) >= 0
    assert os.name != "posix" or path.stat().st_mode & 0o777 == 0o600
    assert read_key_file(path) == text.strip().encode()
    assert capsys.readouterr().out.startswith(f"wrote {path}: a key of 32 random bytes")
    assert main(["controller-key", str(path)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"msds: error: key file {path}: exists already; not replaced (remove it first to "
        "make a new key; both ends need the same one)")
    assert path.read_text() == text


def test_the_server_refuses_to_start_without_a_key(monkeypatch, capsys):
    monkeypatch.delenv(KEY_ENV)
    assert main(["controller-server", "--port", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("msds: error: no key for the authenticated UDP link: ")
    assert err.endswith("development link with --insecure") and "\n" not in err


def test_the_key_is_never_a_command_line_option(capsys):
    with pytest.raises(SystemExit):
        main(["controller-server", "--port", "0", "--key", "secret"])
    assert "unrecognized arguments: --key secret" in capsys.readouterr().err


@pytest.mark.parametrize(("host", "keyed", "expected"), [
    ("127.0.0.1", True, None), ("::1", False, None), ("127.0.0.2", False, None),
    ("0.0.0.0", True, "listening on 0.0.0.0, not loopback: anyone who can reach it and "
                      "holds the key can drive the plant's currents, and anyone on the path "
                      "can read the datagrams (not encrypted)"),
    ("192.168.1.5", False, "listening on 192.168.1.5, not loopback: WITHOUT a key "
                           "(--insecure) anyone who can reach it can drive the plant's "
                           "currents"),
])
def test_a_server_beyond_loopback_names_its_exposure(host, keyed, expected):
    assert exposure_warning(host, keyed) == expected


def test_a_plant_without_a_key_warns_in_one_line_before_the_run():
    scenario = scenario_from(units=_udp(9, udp_insecure=True))
    lines = []
    check_udp_addresses(prepare(scenario)[1], scenario, lines.append)
    assert lines == ["test_scenario.toml: units.controller.udp_insecure: the link to "
                     "127.0.0.1:9 is not authenticated: any process on this machine can "
                     "send the plant its currents"]
    keyed = scenario_from(units=_udp(9))  # the key from MSDS_UDP_KEY: no warning
    check_udp_addresses(prepare(keyed)[1], keyed, lines.append)
    assert len(lines) == 1


def test_the_server_log_is_bounded_under_a_flood_from_many_senders():
    lines = []
    responder = ControllerResponder(server_parameters(scenario_from()), KEY, log=lines.append)
    forged = _init(1, LinkAuthenticator(b"not the key, but 16+ bytes"))
    for port in range(1000, 1300):
        assert responder.handle(forged, ("127.0.0.1", port)) is None
    assert responder.counters["bad_mac"] == 300
    assert len(lines) == 101
    assert lines[-1] == ("100 lines logged; further wrong MACs and refused inits are counted, "
                         "not logged")


@pytest.mark.parametrize("value", ["0", "601", "nan"])
def test_the_server_idle_time_is_bounded(value, capsys):
    assert main(["controller-server", "--port", "0", "--idle-s", value]) == 2
    assert capsys.readouterr().err.strip() == (
        f"msds: error: --idle-s {float(value):g}: expected a time in (0, 600] s")
