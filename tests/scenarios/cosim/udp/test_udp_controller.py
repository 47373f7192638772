"""The external controller over UDP (loopback only; every server is stopped by its test).

* the datagram layout: byte offsets, a round trip, every kind of malformed datagram;
* the scenario keys ``[units.controller] udp ...``: one-line errors naming the field;
* the loaded Fig. 10 case through the link with the project's PID server equals the
  built-in controller's run bit for bit (0.2 s, native);
* a server that answers wrongly (malformed, stale, another session) besides the right
  answer changes nothing; one that only answers wrongly loses the controller;
* a server stopped mid-run: ``controller lost`` after ``udp_max_timeouts`` timeouts, the
  currents held or zeroed in between; no server at all: lost at initialisation.
"""

from __future__ import annotations

import dataclasses
import hashlib
import hmac
import math
import socket
import struct
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from fmus.model_data.records import ModelFileError
from scenarios.cosim.system.description import unit_spec
from scenarios.cosim.udp import link as udp_link
from scenarios.cosim.udp.controller_server import (
    ControllerResponder,
    ControllerServer,
    ServerSettings,
)
from scenarios.cosim.udp.link import (
    DATAGRAM_BYTES,
    KIND_CLOSE,
    KIND_CURRENTS,
    KIND_INIT,
    KIND_SAMPLE,
    BadMACError,
    Datagram,
    LinkAuthenticator,
    MalformedDatagramError,
    decode,
    encode,
)
from scenarios.cosim.udp.link_key import KEY_ENV
from scenarios.runs.run import prepare, run_model, simulate
from scenarios.runs.scenario_file import load_scenario
from scenarios.runs.units_setup import server_parameters
from tests.scenarios.scenario_builders import scenario_from

ROOT = Path(__file__).resolve().parents[4]
FIG10 = ROOT / "scenarios" / "fig10_loaded.toml"
UDP_SCENARIO = ROOT / "scenarios" / "fig10_udp_controller.toml"
CURRENTS = [f"controller.i_{a}_amb{k}" for k in (1, 2, 3) for a in ("x", "y")]
#: The link's key in these tests (both ends; the plant reads it from MSDS_UDP_KEY).
KEY = b"0123456789abcdef-test-key"
AUTH = LinkAuthenticator(KEY)


@pytest.fixture(autouse=True)
def _link_key(monkeypatch):
    monkeypatch.setenv(KEY_ENV, KEY.decode())


def _fig10(stop_time_s: float, units: dict | None = None):
    base = load_scenario(FIG10)
    return dataclasses.replace(
        base, units=units or {},
        simulation=dataclasses.replace(base.simulation, stop_time_s=stop_time_s))


def _udp_units(port: int, **keys) -> dict:
    table = {"udp": f"127.0.0.1:{port}", **keys}
    return {"controller": unit_spec("controller", table, "case.toml: units.controller", ROOT)}


class _Serving:
    """The project's PID on a loopback socket in a thread, or a fake built around it.

    ``answer(responder, request, sender)`` (a fake) returns the datagrams to send back;
    without it, the :class:`ControllerServer` itself serves. Always stopped by the test.
    """

    def __init__(self, scenario, answer=None) -> None:
        self.responder = ControllerResponder(server_parameters(scenario), KEY)
        self.answer = answer
        if answer is None:
            self.server = ControllerServer(self.responder,
                                           ServerSettings("127.0.0.1", 0, poll_s=0.02))
            self.port = self.server.address[1]
            target = self.server.serve
        else:
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sock.bind(("127.0.0.1", 0))
            self.sock.settimeout(0.02)
            self.port = self.sock.getsockname()[1]
            self.stopping = threading.Event()
            target = self._fake
        self.thread = threading.Thread(target=target, daemon=True)

    def _fake(self) -> None:
        while not self.stopping.is_set():
            try:
                data, sender = self.sock.recvfrom(2048)
            except TimeoutError:
                continue
            for datagram in self.answer(self.responder, data, sender):
                self.sock.sendto(datagram, sender)

    def __enter__(self) -> _Serving:
        self.thread.start()
        return self

    def stop(self) -> None:
        if self.answer is None:
            self.server.stop()
            self.thread.join(timeout=5.0)
            self.server.close()
        else:
            self.stopping.set()
            self.thread.join(timeout=5.0)
            self.sock.close()
        assert not self.thread.is_alive()

    def __exit__(self, *exc) -> None:
        self.stop()


# -- the datagrams ---------------------------------------------------------------------------
def test_datagram_layout_is_the_documented_one():
    message = Datagram(KIND_SAMPLE, 0xDEADBEEF01234567, 12345, 0.25, 1e-4,
                       (1e-6, -2e-6, 3.5e-6, 0.0, -1.0, 7.0))
    data = encode(message, AUTH)
    assert len(data) == DATAGRAM_BYTES == 100
    assert data[0] == udp_link.VERSION == 2 and data[1] == KIND_SAMPLE == 2
    assert struct.unpack_from("<H", data, 2) == (6,)
    assert struct.unpack_from("<Q", data, 4) == (0xDEADBEEF01234567,)
    assert struct.unpack_from("<Q", data, 12) == (12345,)
    assert struct.unpack_from("<dd", data, 20) == (0.25, 1e-4)
    assert struct.unpack_from("<6d", data, 36) == message.values
    # the MAC: HMAC-SHA256 of bytes 0 ... 83 under the key, its first 16 bytes
    assert data[84:] == hmac.new(KEY, data[:84], hashlib.sha256).digest()[:16]
    assert decode(data, AUTH) == message
    assert decode(bytearray(data), AUTH) == message
    assert decode(memoryview(data), AUTH) == message
    unkeyed = encode(message, LinkAuthenticator(None))
    assert unkeyed[:84] == data[:84] and unkeyed[84:] == bytes(16)


@pytest.mark.parametrize("size", [16, 63, 64, 65, 200])
def test_the_mac_is_hmac_sha256_of_the_standard_library_for_any_key_length(size):
    key = bytes(range(256))[:size]
    body = encode(Datagram(KIND_SAMPLE, 5, 6, 0.5, 1e-4, (1.0,) * 6), AUTH)[:84]
    assert LinkAuthenticator(key).mac(body) == hmac.new(key, body, hashlib.sha256).digest()[:16]


def _patched(data: bytes, offset: int, fmt: str, value) -> bytes:
    out = bytearray(data)
    struct.pack_into(fmt, out, offset, value)
    return bytes(out)


def _resigned(data: bytes) -> bytes:
    """``data`` with its MAC made right again (a malformed datagram from a key holder)."""
    return data[:84] + AUTH.mac(data[:84])


GOOD = encode(Datagram(KIND_CURRENTS, 7, 3, 0.0, 1e-4, (0.1, 0.2, 0.3, 0.4, 0.5, 0.6)), AUTH)


@pytest.mark.parametrize(("data", "message"), [
    (GOOD[:20], "20 bytes, shorter than the 36-byte header"),
    (GOOD[:-8], "92 bytes, expected 100 for 6 values and the MAC"),
    (GOOD + b"\0", "101 bytes, expected 100 for 6 values and the MAC"),
    (_patched(GOOD, 0, "<B", 1), "version 1, expected 2"),
    (_resigned(_patched(GOOD, 1, "<B", 9)), "unknown kind 9"),
    (_resigned(_patched(GOOD, 2, "<H", 5)), "5 values, expected 6"),
    (_resigned(_patched(GOOD, 44, "<d", math.nan)), "a time or value is NaN or infinite"),
    (_resigned(_patched(GOOD, 20, "<d", math.inf)), "a time or value is NaN or infinite"),
])
def test_malformed_datagrams_are_refused_with_one_line(data, message):
    with pytest.raises(MalformedDatagramError) as info:
        decode(data, AUTH)
    assert str(info.value) == message
    assert not isinstance(info.value, BadMACError)


@pytest.mark.parametrize("change", ["value", "session", "sequence", "mac", "key"])
def test_a_changed_datagram_or_another_key_fails_the_mac(change):
    data = {"value": _patched(GOOD, 36, "<d", 0.11), "session": _patched(GOOD, 4, "<Q", 8),
            "sequence": _patched(GOOD, 12, "<Q", 4), "mac": GOOD[:-1] + bytes([GOOD[-1] ^ 1]),
            "key": encode(decode(GOOD, AUTH), LinkAuthenticator(b"another key, 16+ bytes"))
            }[change]
    with pytest.raises(BadMACError) as info:
        decode(data, AUTH)
    assert str(info.value) == "the MAC does not match (another key, or forged)"
    assert decode(data, LinkAuthenticator(None)).kind == KIND_CURRENTS  # no key: unchecked


@pytest.mark.parametrize(("table", "message"), [
    ({"udp": "127.0.0.1"}, 'units.controller.udp: expected "host:port", e.g. '
                           '"127.0.0.1:9750", got \'127.0.0.1\''),
    ({"udp": "127.0.0.1:70000"}, "units.controller.udp: port 70000 is not in 1 ... 65535"),
    ({"udp": "h:1", "udp_timeout_s": 0.0},
     "units.controller.udp_timeout_s: expected a finite number > 0, got 0.0"),
    ({"udp": "h:1", "udp_timeout_s": "5 ms"},
     "units.controller.udp_timeout_s: expected a number, got '5 ms'"),
    ({"udp": "h:1", "udp_on_timeout": "last"},
     "units.controller.udp_on_timeout: expected \"hold\" or \"zero\", got 'last'"),
    ({"udp": "h:1", "udp_max_timeouts": 0},
     "units.controller.udp_max_timeouts: expected an integer in 1 ... 100000, got 0"),
    ({"udp": "h:1", "udp_timeout_s": 1e9},
     "units.controller.udp_timeout_s: 1e+09 s is above the bound of 10 s"),
    ({"udp": "h:1", "udp_init_timeout_s": 601.0},
     "units.controller.udp_init_timeout_s: 601 s is above the bound of 600 s"),
    ({"udp": "h:1", "udp_max_timeouts": 100_001},
     "units.controller.udp_max_timeouts: expected an integer in 1 ... 100000, got 100001"),
    ({"udp": "h:1", "udp_timeout_s": 10.0, "udp_max_timeouts": 61},
     "units.controller.udp_max_timeouts: 61 x udp_timeout_s 10 s = 610 s of silence "
     "before the controller is lost, above the bound of 600 s"),
    ({"udp": "h:1", "udp_key_file": 3},
     "units.controller.udp_key_file: expected a file path, got 3"),
    ({"udp": "h:1", "udp_insecure": "yes"},
     "units.controller.udp_insecure: expected true or false, got 'yes'"),
    ({"udp": "h:1", "udp_insecure": True, "udp_key_file": "k"},
     "units.controller.udp_insecure: not with udp_key_file (a key, or none)"),
    ({"udp": "h:1", "role": "controller"}, "units.controller.role: not with udp"),
    ({"udp": "h:1", "fmu": "Controller"}, "units.controller.fmu: give either fmu or udp"),
])
def test_udp_keys_are_checked_with_one_line_naming_the_field(table, message):
    with pytest.raises(ModelFileError) as info:
        scenario_from(units={"controller": table})
    assert str(info.value).startswith(f"test_scenario.toml: {message}")
    assert "\n" not in str(info.value)


def test_the_shipped_scenario_is_fig10_with_the_controller_over_udp():
    udp, fig10 = load_scenario(UDP_SCENARIO), load_scenario(FIG10)
    spec = udp.units["controller"]
    assert (spec.udp.host, spec.udp.port, spec.udp.on_timeout) == ("127.0.0.1", 9750, "hold")
    assert udp.simulation.stop_time_s == 10.0 and udp.info.amb_models == ("nmcm",)
    for table in ("operation", "load", "controller", "analysis"):
        assert getattr(udp, table) == getattr(fig10, table)
    assert dataclasses.replace(udp.simulation, stop_time_s=3.0) == fig10.simulation


# -- runs through the link -------------------------------------------------------------------
def test_fig10_through_the_link_equals_the_builtin_controller_bit_for_bit():
    builtin = _fig10(0.2)
    with _Serving(builtin) as serving:
        # a generous timeout: the comparison must not depend on this machine's load
        scenario = _fig10(0.2, _udp_units(serving.port, udp_timeout_s=5.0))
        outcome = simulate(scenario, "nmcm", "native", *prepare(scenario))
    reference, _ = run_model(builtin, "nmcm", "native", *prepare(builtin))
    result = outcome.result
    assert result.verdict.status == reference.verdict.status == "stable"
    assert result.steps == reference.steps == 8000
    assert result.series.names == reference.series.names
    assert result.series.units == reference.series.units
    assert result.series.values.tobytes() == reference.series.values.tobytes()
    k = [result.series.names.index(n) for n in CURRENTS]
    assert np.abs(reference.series.values[:, k]).max() == 3.0  # the limit is reached
    link = outcome.links["controller"]
    assert link["sent"] == link["received"] == 8001  # init + 8000 steps
    assert link["timeouts"] == link["stale"] == link["malformed"] == 0
    rtt = link["round_trip_us"]
    assert 0 < rtt["median"] <= rtt["p99"] <= rtt["max"]
    assert serving.responder.counters["runs"] == 1


def _fake(kinds_before: list[str], answer_right: bool = True):
    """A server that sends wrong datagrams before (or instead of) the right answer."""

    def answer(responder, data, sender):
        right = responder.handle(data, sender)
        if right is None or decode(data, AUTH).kind in (KIND_INIT, KIND_CLOSE):
            return [] if right is None else [right]
        r = decode(right, AUTH)
        wrong = {
            "short": right[:40],
            "long": right + b"\0\0\0\0",
            "version": bytes([9]) + right[1:],
            "kind": encode(r._replace(kind=KIND_SAMPLE), AUTH),
            "count": _resigned(_patched(right, 2, "<H", 7)),
            "nan": _resigned(_patched(right, 36, "<d", math.nan)),
            "mac": _patched(right, 36, "<d", r.values[0] + 1.0),  # a changed current
            "unkeyed": encode(r._replace(values=(0.0,) * 6), LinkAuthenticator(None)),
            "old": encode(r._replace(sequence=r.sequence - 1), AUTH),
            "session": encode(r._replace(session=(r.session + 1) % 2**64), AUTH),
        }
        return [wrong[k] for k in kinds_before] + ([right] if answer_right else [])

    return answer


MALFORMED = ["short", "long", "version", "kind", "count", "nan"]
BAD_MAC = ["mac", "unkeyed"]
STALE = ["old", "session"]


def test_malformed_wrong_mac_and_stale_datagrams_are_counted_and_never_used():
    builtin = scenario_from(stop_time_s=0.03)
    with _Serving(builtin, _fake(MALFORMED + BAD_MAC + STALE)) as serving:
        scenario = scenario_from(stop_time_s=0.03, units={"controller": {
            "udp": f"127.0.0.1:{serving.port}", "udp_timeout_s": 5.0}})
        outcome = simulate(scenario, "linear", "native", *prepare(scenario))
    reference, _ = run_model(builtin, "linear", "native", *prepare(builtin))
    assert outcome.result.verdict.status == "stable" and outcome.result.steps == 1200
    assert outcome.result.series.values.tobytes() == reference.series.values.tobytes()
    link = outcome.links["controller"]
    assert link["received"] == 1201 and link["timeouts"] == 0
    assert link["malformed"] == 1200 * len(MALFORMED)
    assert link["bad_mac"] == 1200 * len(BAD_MAC)
    assert link["stale"] == 1200 * len(STALE)


def test_only_wrong_answers_lose_the_controller():
    sc = scenario_from(stop_time_s=0.03)
    with _Serving(sc, _fake(["nan", "old"], answer_right=False)) as serving:
        scenario = scenario_from(stop_time_s=0.03, units={"controller": {
            "udp": f"127.0.0.1:{serving.port}", "udp_timeout_s": 0.02,
            "udp_max_timeouts": 4}})
        outcome = simulate(scenario, "linear", "native", *prepare(scenario))
    verdict = outcome.result.verdict
    assert verdict.status == "controller lost" and verdict.where == "controller"
    assert "for 4 steps in a row" in verdict.message
    assert outcome.result.steps == 4
    link = outcome.links["controller"]
    assert (link["received"], link["timeouts"], link["malformed"], link["stale"]) == (1, 4, 4, 4)


@pytest.mark.parametrize("policy", ["hold", "zero"])
def test_a_server_stopped_mid_run_loses_the_controller_after_n_timeouts(policy):
    n, timeout_s, stop_at = 5, 0.02, 200
    sc = scenario_from(stop_time_s=0.05, load={"force_n": 150.0})
    serving = _Serving(sc).__enter__()
    stopped = {}
    scenario = scenario_from(stop_time_s=0.05, load={"force_n": 150.0}, units={"controller": {
        "udp": f"127.0.0.1:{serving.port}", "udp_timeout_s": timeout_s,
        "udp_max_timeouts": n, "udp_on_timeout": policy}})
    model, system = prepare(scenario)

    class Killer:
        def before_step(self, k):
            if k == stop_at + 1:
                serving.stop()
                stopped["t"] = time.perf_counter()

        def after_step(self, k):
            pass

    from scenarios.cosim.master.co_simulation import CoSimulation
    from scenarios.runs.run import master_settings
    from scenarios.runs.units_setup import close_all, open_units, operation_signals

    handles = open_units(system, scenario, model, "linear", "native")
    try:
        cosim = CoSimulation(system, handles, operation_signals(scenario, model),
                             master_settings(scenario, model))
        result = cosim.run(None, Killer())
        lost_after_s = time.perf_counter() - stopped["t"]
        link = handles["controller"].report()
    finally:
        close_all(handles)
        serving.stop()
    verdict = result.verdict
    assert verdict.status == "controller lost"
    assert verdict.time_s == pytest.approx((stop_at + n - 1) * scenario.simulation.step_s,
                                           abs=1e-12)
    assert result.steps == stop_at + n
    assert n * timeout_s * 0.99 <= lost_after_s < n * timeout_s + 5.0  # loose: a busy machine
    assert link["received"] == stop_at + 1 and link["timeouts"] == n
    values = result.series.values
    k = [result.series.names.index(c) for c in CURRENTS]
    last = values[stop_at, k]  # the row of t = stop_at h: the last answer
    assert np.abs(last).max() > 0
    after = values[stop_at + 1:, k]
    assert after.shape[0] == n - 1  # the timed-out steps before the last are recorded
    expected = np.broadcast_to(last if policy == "hold" else 0.0, after.shape)
    assert np.array_equal(after, expected)


def test_no_controller_listening_is_lost_at_initialisation():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:  # a port nobody serves
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    scenario = scenario_from(stop_time_s=0.01, units={"controller": {
        "udp": f"127.0.0.1:{port}", "udp_timeout_s": 0.01, "udp_init_timeout_s": 0.1}})
    t0 = time.perf_counter()
    outcome = simulate(scenario, "linear", "native", *prepare(scenario))
    assert time.perf_counter() - t0 < 30.0
    verdict = outcome.result.verdict
    assert verdict.status == "controller lost" and outcome.result.steps == 0
    assert "to the init message within 0.1 s" in verdict.message
    assert outcome.links["controller"]["received"] == 0
    assert outcome.links["controller"]["sent"] + outcome.links["controller"]["refused"] >= 2


def test_the_responder_resets_repeats_and_drops_as_documented():
    responder = ControllerResponder(server_parameters(scenario_from()), KEY)
    x = (1e-5, -2e-5, 3e-5, 0.0, 1e-6, -1e-6)

    def ask(kind, session, sequence, sender="a", t=0.0):
        answer = responder.handle(encode(Datagram(kind, session, sequence, t,
                                                  0.0 if kind == KIND_INIT else 1e-4, x),
                                         AUTH), sender)
        return None if answer is None else decode(answer, AUTH)

    first = ask(KIND_INIT, 1, 0)
    assert (first.kind, first.session, first.sequence) == (KIND_CURRENTS, 1, 0)
    assert ask(KIND_INIT, 1, 0) == first  # a repeated init: the same answer, no reset
    step1 = ask(KIND_SAMPLE, 1, 1, t=0.0)
    assert ask(KIND_SAMPLE, 1, 1, t=0.0) == step1  # repeated: same answer, no second sample
    step2 = ask(KIND_SAMPLE, 1, 2, t=1e-4)
    assert step2.values != step1.values
    assert ask(KIND_SAMPLE, 1, 1) is None  # older sequence
    assert ask(KIND_SAMPLE, 2, 3) is None  # another session
    assert ask(KIND_SAMPLE, 1, 3, sender="b") is None  # another sender
    assert ask(KIND_INIT, 1, 0) is None  # the session is past its init
    assert responder.handle(b"\x02\x02", "a") is None
    assert responder.handle(encode(step1._replace(session=1), AUTH), "a") is None
    assert responder.counters == {"runs": 1, "requests": 9, "answers": 3, "repeated": 2,
                                  "stale": 4, "malformed": 2, "bad_mac": 0, "refused": 0,
                                  "closed": 0, "errors": 0}
    assert ask(KIND_CLOSE, 1, 3) is None  # the run is over
    assert responder.counters["closed"] == 1
    assert ask(KIND_INIT, 1, 0) is None  # a replayed init of the ended session: stale
    again = ask(KIND_INIT, 7, 0, sender="b")  # a new run: reset, the same sample 0
    assert again.values == first.values and responder.counters["runs"] == 2
    assert ask(KIND_SAMPLE, 7, 1, sender="b", t=0.0).values == step1.values
