"""An external controller over UDP as a unit of the master (the hardware-in-the-loop link).

:class:`UDPControllerHandle` is a :class:`~scenarios.cosim.handles.unit_handle.UnitHandle`
with the built-in Controller's variables (:class:`fmus.controller_unit.ControllerUnit`):
inputs ``x_amb1`` ... ``y_amb3`` (m), outputs ``i_x_amb1`` ... ``i_y_amb3`` (A); it
offers none of the interface-law outputs, whose connections are optional. Behind
it, a controller anywhere on the network speaks :mod:`scenarios.cosim.udp.link`:

* ``exit_initialization``: an ``init`` datagram with a new random 64-bit session and the
  displacements at t0 (the controller's sample 0, as :meth:`ControllerUnit.initialise`),
  resent every ``timeout_s`` until the answer comes or ``init_timeout_s`` has passed
  (then the controller is lost; also at once if it answers ``refused``: it serves
  another session);
* ``do_step(t, h)``: a ``sample`` datagram with sequence k (the step counter) and
  the displacements, then a wait of at most ``timeout_s`` for the ``currents``
  answering this session and sequence. A datagram that is malformed, of another
  session or of another sequence (a late answer) is counted and dropped. On a
  timeout the policy ``on_timeout`` applies (``hold`` the last currents or
  ``zero`` them) and is counted; ``max_timeouts`` timeouts in a row raise
  :class:`ControllerLostError`, which ends the run with the verdict
  ``controller lost``;
* ``close``: a ``close`` datagram ends the session at the controller (best effort).

Every datagram carries the HMAC of :class:`~scenarios.cosim.udp.link.LinkAuthenticator`
under the key of :func:`~scenarios.cosim.udp.link_key.resolve_key` (``key_file``, else
``MSDS_UDP_KEY``; none only if ``insecure``); an answer whose MAC does not match is
counted (``bad_mac``) and dropped.

Every wait is bounded (:mod:`~scenarios.cosim.udp.link_settings`) and sliced into
waits of at most :data:`WAIT_SLICE_S`:
:meth:`UDPControllerHandle.interrupt` (the master's ``request_stop``, from a signal
handler) ends a wait within one slice with :class:`LinkInterruptedError` (verdict
``interrupted``).

Nothing is ever retransmitted within a step: a step's answer is used in that step
or never. The socket is connected to the controller's address, so the kernel
drops datagrams from anywhere else; an ICMP "port unreachable" (no controller
listening) is counted as ``refused`` and waited through like silence, as is any
other socket error (``socket_errors``).

Counters of :meth:`UDPControllerHandle.report`: ``sent`` requests, ``received``
answers used, ``timeouts``, ``stale``, ``malformed`` and ``bad_mac`` datagrams dropped,
``refused``, ``socket_errors``, ``longest_timeout_run``; and the round trip (send
to answer) of the answered steps, median / 99th percentile / max in µs.
"""

from __future__ import annotations

import math
import secrets
import socket
import time
from typing import Any

import numpy as np

from fmus.controller_unit import AXES, ControllerUnit
from scenarios.cosim.handles.unit_handle import RealPort, UnitCallError, VariableInfo
from scenarios.cosim.realtime.latency import percentiles_us
from scenarios.cosim.udp.link import (
    DATAGRAM_BYTES,
    KIND_CLOSE,
    KIND_CURRENTS,
    KIND_INIT,
    KIND_REFUSED,
    KIND_SAMPLE,
    BadMACError,
    LinkAuthenticator,
    MalformedDatagramError,
    decode,
    encode_into,
)
from scenarios.cosim.udp.link_key import resolve_key
from scenarios.cosim.udp.link_settings import UDPControllerSettings, parse_address

__all__ = ["ROUND_TRIP_QUANTILES", "WAIT_SLICE_S", "ControllerLostError",
           "LinkInterruptedError", "UDPControllerHandle", "UDPControllerSettings",
           "parse_address"]

#: The round-trip percentiles reported.
ROUND_TRIP_QUANTILES = {"median": 0.5, "p99": 0.99, "max": 1.0}
#: Longest single wait on the socket (s): a stop request is seen within it.
WAIT_SLICE_S = 0.1


class ControllerLostError(UnitCallError):
    """The external controller did not answer ``max_timeouts`` steps in a row."""

    verdict_status = "controller lost"


class LinkInterruptedError(UnitCallError):
    """A stop was requested (:meth:`UDPControllerHandle.interrupt`) during a wait."""

    verdict_status = "interrupted"


_BUFFER_BYTES = 2048  # a larger datagram is truncated, still the wrong size


class UDPControllerHandle:
    """The controller unit as a UDP client; see the module docstring.

    Parameters
    ----------
    name : str
        The unit's name (``controller``).
    settings : UDPControllerSettings
        Address, timeouts, policy.
    capacity : int
        Most answered steps to record the round trip of (the run's steps).

    Raises
    ------
    LinkKeyError
        No usable key (:func:`~scenarios.cosim.udp.link_key.resolve_key`).
    OSError
        The address cannot be resolved, or no socket can be bound and connected to it.
    """

    def __init__(self, name: str, settings: UDPControllerSettings, capacity: int) -> None:
        self.name = name
        self.settings = settings
        self._auth = LinkAuthenticator(resolve_key(settings.key_file, settings.insecure,
                                                   "udp_insecure = true"))
        self.time_s = math.nan
        ports = {p.name: p for p in ControllerUnit.ports}
        names = [*AXES, *(f"i_{a}" for a in AXES)]
        self.variables = {n: VariableInfo(n, vr, "Real", ports[n].causality, ports[n].unit)
                          for vr, n in enumerate(names)}
        self.real = np.zeros(len(names))
        self._x = self.real[: len(AXES)]
        self._i = self.real[len(AXES):]
        family, kind, proto, _, address = socket.getaddrinfo(
            settings.host, settings.port, 0, socket.SOCK_DGRAM)[0]
        self._sock = socket.socket(family, kind, proto)
        try:
            self._sock.connect(address)
        except OSError:
            self._sock.close()
            raise
        self._out = bytearray(_BUFFER_BYTES)
        self._in = bytearray(_BUFFER_BYTES)
        self._in_view = memoryview(self._in)
        self._out_view = memoryview(self._out)[:DATAGRAM_BYTES]
        self._timeout_ns = int(settings.timeout_s * 1e9)
        self._slice_s = min(settings.timeout_s, WAIT_SLICE_S)
        self._interrupted = False
        self._opened = False  # an init was sent: close the session at the end
        self._rtt_ns = np.zeros(max(int(capacity), 1), dtype=np.int64)
        self._steps_answered = 0
        self._init_rtt_ns = -1
        self._session = 0
        self._sequence = 0
        self._start = 0.0
        self._in_a_row = 0
        self.counters = {"sent": 0, "received": 0, "timeouts": 0, "stale": 0, "malformed": 0,
                         "bad_mac": 0, "refused": 0, "socket_errors": 0,
                         "longest_timeout_run": 0}

    # -- the UnitHandle calls ----------------------------------------------------------------
    def set_parameters(self, values: dict[str, Any]) -> None:
        """The external controller holds its own parameters: only ``{}`` is accepted."""
        if values:
            raise ValueError(f"unit {self.name!r} is an external controller over UDP; it has "
                             f"no parameters ({', '.join(values)} given)")

    def start(self, start_time_s: float) -> None:
        """A new session: a random 64-bit session number, the step counter at 0."""
        self._start = float(start_time_s)
        self._session = secrets.randbits(64)
        self._sequence = 0

    def exit_initialization(self) -> None:
        """Sample 0: send ``init`` with the displacements at t0 until it is answered."""
        s = self.settings
        deadline = time.perf_counter_ns() + int(s.init_timeout_s * 1e9)
        self._opened = True
        while True:
            wait = min(self._timeout_ns, deadline - time.perf_counter_ns())
            if wait > 0 and self._exchange(KIND_INIT, self._start, 0.0, wait):
                break
            if time.perf_counter_ns() >= deadline:
                raise ControllerLostError(
                    self.name, "exitInitializationMode", "timeout", self._start,
                    f"no answer from udp://{s.address} to the init message within "
                    f"{s.init_timeout_s:g} s (is a controller, e.g. `msds controller-server "
                    f"--port {s.port}`, listening there, with the same key?"
                    f"{self._bad_mac_note()})")
        self.time_s = self._start

    def set_real(self, port: RealPort) -> None:
        """Write ``port.values`` to the variables ``port.index``."""
        self.real[port.index] = port.values

    def get_real(self, port: RealPort) -> None:
        """Read the variables ``port.index`` into ``port.values``."""
        np.take(self.real, port.index, out=port.values)

    def get_value(self, name: str) -> float:
        """A variable by name."""
        return float(self.real[self.variables[name].value_reference])

    def do_step(self, time_s: float, step_s: float) -> None:
        """One request and its answer; a timeout applies the policy (module docstring)."""
        self._sequence += 1
        if self._exchange(KIND_SAMPLE, time_s, step_s, self._timeout_ns):
            self._in_a_row = 0
        else:
            c = self.counters
            c["timeouts"] += 1
            self._in_a_row += 1
            c["longest_timeout_run"] = max(c["longest_timeout_run"], self._in_a_row)
            if self.settings.on_timeout == "zero":
                self._i[:] = 0.0
            if self._in_a_row >= self.settings.max_timeouts:
                s = self.settings
                raise ControllerLostError(
                    self.name, "doStep", "timeout", time_s,
                    f"no answer from udp://{s.address} for {self._in_a_row} steps in a row "
                    f"(udp_max_timeouts), {s.timeout_s * 1e3:g} ms each")
        self.time_s = time_s + step_s

    @property
    def peer_host(self) -> str:
        """The controller's address the socket is connected to (numeric)."""
        return str(self._sock.getpeername()[0])

    @property
    def local_address(self) -> tuple[str, int]:
        """The plant's own (host, port) of the link."""
        host, port = self._sock.getsockname()[:2]
        return str(host), int(port)

    def interrupt(self) -> None:
        """Stop waiting: a wait in progress or to come ends within :data:`WAIT_SLICE_S`
        with :class:`LinkInterruptedError` (safe to call from a signal handler)."""
        self._interrupted = True

    def close(self) -> None:
        """End the session (a ``close`` datagram, best effort) and close the socket (never
        raises)."""
        if self._opened:
            self._opened = False
            self._sequence += 1
            encode_into(self._out, KIND_CLOSE, self._session, self._sequence,
                        self.time_s if math.isfinite(self.time_s) else self._start, 0.0,
                        [0.0] * len(AXES), self._auth)
            try:
                self._sock.send(self._out_view)
            except OSError:
                pass
        self._sock.close()

    def _bad_mac_note(self) -> str:
        n = self.counters["bad_mac"]
        return f"; {n} answers with a wrong MAC dropped" if n else ""

    # -- the link ----------------------------------------------------------------------------
    def _exchange(self, kind: int, time_s: float, step_s: float, wait_ns: int) -> bool:
        """Send one request; True when its answer came within ``wait_ns`` (currents set)."""
        c = self.counters
        encode_into(self._out, kind, self._session, self._sequence, time_s, step_s,
                    self._x.tolist(), self._auth)
        sent = time.perf_counter_ns()
        deadline = sent + wait_ns
        sock = self._sock
        for _ in range(2):
            try:
                sock.send(self._out_view)
            except ConnectionRefusedError:  # an earlier ICMP "port unreachable", reported
                c["refused"] += 1           # now instead of sending: send again
                continue
            except OSError:  # e.g. no buffer space: this step's request is lost
                c["socket_errors"] += 1
                break
            c["sent"] += 1
            break
        while True:
            if self._interrupted:
                raise LinkInterruptedError(
                    self.name, "exitInitializationMode" if kind == KIND_INIT else "doStep",
                    "interrupted", time_s, f"a stop was requested while waiting for "
                    f"udp://{self.settings.address}")
            remaining = deadline - time.perf_counter_ns()
            if remaining <= 0:
                return False
            sock.settimeout(min(remaining / 1e9, self._slice_s))
            try:
                n = sock.recv_into(self._in)
            except TimeoutError:
                continue  # a slice: the deadline and a stop request decide
            except ConnectionRefusedError:
                c["refused"] += 1
                continue
            except OSError:
                c["socket_errors"] += 1
                return False
            try:
                answer = decode(self._in_view[:n], self._auth)
            except BadMACError:
                c["bad_mac"] += 1
                continue
            except MalformedDatagramError:
                c["malformed"] += 1
                continue
            if answer.session != self._session or answer.sequence != self._sequence:
                c["stale"] += 1
                continue
            if answer.kind == KIND_REFUSED and kind == KIND_INIT:
                self._opened = False
                raise ControllerLostError(
                    self.name, "exitInitializationMode", "refused", time_s,
                    f"the controller at udp://{self.settings.address} serves another "
                    "session (one at a time): end that run, or wait for it to end")
            if answer.kind != KIND_CURRENTS:
                c["malformed"] += 1
                continue
            rtt = time.perf_counter_ns() - sent
            if kind == KIND_INIT:
                self._init_rtt_ns = rtt
            elif self._steps_answered < self._rtt_ns.size:
                self._rtt_ns[self._steps_answered] = rtt
                self._steps_answered += 1
            c["received"] += 1
            self._i[:] = answer.values
            return True

    def report(self) -> dict[str, Any]:
        """Counters and round-trip times (µs) of the run, JSON-ready.

        ``round_trip_us``: from sending a step's request to its answer, over the answered
        steps; ``init_round_trip_us``: the init message's (the controller's start-up,
        None if unanswered).
        """
        s = self.settings
        rtt = self._rtt_ns[: self._steps_answered]
        return {"address": s.address, "timeout_s": s.timeout_s, "on_timeout": s.on_timeout,
                "max_timeouts": s.max_timeouts, "authenticated": self._auth.keyed,
                **self.counters,
                "round_trip_us": percentiles_us(rtt, ROUND_TRIP_QUANTILES),
                "init_round_trip_us": self._init_rtt_ns / 1e3 if self._init_rtt_ns >= 0
                else None}
