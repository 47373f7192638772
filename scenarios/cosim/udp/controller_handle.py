"""An external controller over UDP as a unit of the master (the hardware-in-the-loop link).

:class:`UDPControllerHandle` is a :class:`~scenarios.cosim.handles.unit_handle.UnitHandle`
with the built-in Controller's variables (:class:`fmus.controller_unit.ControllerUnit`):
inputs ``x_amb1`` ... ``y_amb3`` (m), outputs ``i_x_amb1`` ... ``i_y_amb3`` (A); it
offers none of the interface-law outputs, whose connections are optional. Behind
it, a controller anywhere on the network speaks :mod:`scenarios.cosim.udp.link`:

* ``exit_initialization``: an ``init`` datagram with the displacements at t0 (the
  controller's sample 0, as :meth:`ControllerUnit.initialise`), resent every
  ``timeout_s`` until the answer comes or ``init_timeout_s`` has passed (then the
  controller is lost);
* ``do_step(t, h)``: a ``sample`` datagram with sequence k (the step counter) and
  the displacements, then a wait of at most ``timeout_s`` for the ``currents``
  answering this session and sequence. A datagram that is malformed, of another
  session or of another sequence (a late answer) is counted and dropped. On a
  timeout the policy ``on_timeout`` applies (``hold`` the last currents or
  ``zero`` them) and is counted; ``max_timeouts`` timeouts in a row raise
  :class:`ControllerLostError`, which ends the run with the verdict
  ``controller lost``.

Nothing is ever retransmitted within a step: a step's answer is used in that step
or never. The socket is connected to the controller's address, so the kernel
drops datagrams from anywhere else; an ICMP "port unreachable" (no controller
listening) is counted as ``refused`` and waited through like silence, as is any
other socket error (``socket_errors``).

Counters of :meth:`UDPControllerHandle.report`: ``sent`` requests, ``received``
answers used, ``timeouts``, ``stale`` and ``malformed`` datagrams dropped,
``refused``, ``socket_errors``, ``longest_timeout_run``; and the round trip (send
to answer) of the answered steps, median / 99th percentile / max in µs.
"""

from __future__ import annotations

import math
import secrets
import socket
import time
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from fmus.controller_unit import AXES, ControllerUnit
from scenarios.cosim.handles.unit_handle import RealPort, UnitCallError, VariableInfo
from scenarios.cosim.realtime.latency import percentiles_us
from scenarios.cosim.udp.link import (
    DATAGRAM_BYTES,
    KIND_CURRENTS,
    KIND_INIT,
    KIND_SAMPLE,
    MalformedDatagramError,
    decode,
    encode_into,
)

__all__ = ["ROUND_TRIP_QUANTILES", "ControllerLostError", "UDPControllerHandle",
           "UDPControllerSettings", "parse_address"]

#: The round-trip percentiles reported.
ROUND_TRIP_QUANTILES = {"median": 0.5, "p99": 0.99, "max": 1.0}


class ControllerLostError(UnitCallError):
    """The external controller did not answer ``max_timeouts`` steps in a row."""

    verdict_status = "controller lost"


def parse_address(text: str) -> tuple[str, int]:
    """``"host:port"`` (``"[v6 address]:port"`` for IPv6) as (host, port).

    Raises
    ------
    ValueError
        Not of that form, or the port not in 1 ... 65535 (one line).
    """
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"expected \"host:port\", e.g. \"127.0.0.1:9750\", got {text!r}")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    number = int(port)
    if not 1 <= number <= 65535:
        raise ValueError(f"port {number} is not in 1 ... 65535")
    return host, number


@dataclass(frozen=True)
class UDPControllerSettings:
    """How the plant talks to an external controller (``[units.<name>] udp = ...``).

    Parameters
    ----------
    host : str
        The controller's host name or address.
    port : int
        Its UDP port.
    timeout_s : float
        Longest wait for a step's answer (s).
    on_timeout : {"hold", "zero"}
        Currents after a timeout: the last ones, or zero.
    max_timeouts : int
        This many timeouts in a row end the run (``controller lost``).
    init_timeout_s : float
        Longest wait for the answer to the init message (s).
    """

    host: str
    port: int
    timeout_s: float = 0.005
    on_timeout: Literal["hold", "zero"] = "hold"
    max_timeouts: int = 10
    init_timeout_s: float = 1.0

    def __post_init__(self) -> None:
        for name in ("timeout_s", "init_timeout_s"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"udp_{name}: expected a finite number > 0, got {value!r}")
        if self.on_timeout not in ("hold", "zero"):
            raise ValueError(f"udp_on_timeout: expected \"hold\" or \"zero\", got "
                             f"{self.on_timeout!r}")
        if isinstance(self.max_timeouts, bool) or not isinstance(self.max_timeouts, int) \
                or self.max_timeouts < 1:
            raise ValueError(f"udp_max_timeouts: expected an integer >= 1, got "
                             f"{self.max_timeouts!r}")
        if not 1 <= self.port <= 65535:
            raise ValueError(f"udp: port {self.port} is not in 1 ... 65535")

    @property
    def address(self) -> str:
        """``host:port`` as written."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{host}:{self.port}"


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
    OSError
        The address cannot be resolved, or no socket can be bound and connected to it.
    """

    def __init__(self, name: str, settings: UDPControllerSettings, capacity: int) -> None:
        self.name = name
        self.settings = settings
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
        self._rtt_ns = np.zeros(max(int(capacity), 1), dtype=np.int64)
        self._steps_answered = 0
        self._init_rtt_ns = -1
        self._session = 0
        self._sequence = 0
        self._start = 0.0
        self._in_a_row = 0
        self.counters = {"sent": 0, "received": 0, "timeouts": 0, "stale": 0, "malformed": 0,
                         "refused": 0, "socket_errors": 0, "longest_timeout_run": 0}

    # -- the UnitHandle calls ----------------------------------------------------------------
    def set_parameters(self, values: dict[str, Any]) -> None:
        """The external controller holds its own parameters: only ``{}`` is accepted."""
        if values:
            raise ValueError(f"unit {self.name!r} is an external controller over UDP; it has "
                             f"no parameters ({', '.join(values)} given)")

    def start(self, start_time_s: float) -> None:
        """A new session: a random session number, the step counter at 0."""
        self._start = float(start_time_s)
        self._session = secrets.randbits(32)
        self._sequence = 0

    def exit_initialization(self) -> None:
        """Sample 0: send ``init`` with the displacements at t0 until it is answered."""
        s = self.settings
        deadline = time.perf_counter_ns() + int(s.init_timeout_s * 1e9)
        while True:
            wait = min(self._timeout_ns, deadline - time.perf_counter_ns())
            if wait > 0 and self._exchange(KIND_INIT, self._start, 0.0, wait):
                break
            if time.perf_counter_ns() >= deadline:
                raise ControllerLostError(
                    self.name, "exitInitializationMode", "timeout", self._start,
                    f"no answer from udp://{s.address} to the init message within "
                    f"{s.init_timeout_s:g} s (is a controller, e.g. `msds controller-server "
                    f"--port {s.port}`, listening there?)")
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

    def close(self) -> None:
        """Close the socket (never raises)."""
        self._sock.close()

    # -- the link ----------------------------------------------------------------------------
    def _exchange(self, kind: int, time_s: float, step_s: float, wait_ns: int) -> bool:
        """Send one request; True when its answer came within ``wait_ns`` (currents set)."""
        c = self.counters
        encode_into(self._out, kind, self._session, self._sequence, time_s, step_s,
                    self._x.tolist())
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
            remaining = deadline - time.perf_counter_ns()
            if remaining <= 0:
                return False
            sock.settimeout(remaining / 1e9)
            try:
                n = sock.recv_into(self._in)
            except TimeoutError:
                return False
            except ConnectionRefusedError:
                c["refused"] += 1
                continue
            except OSError:
                c["socket_errors"] += 1
                return False
            try:
                answer = decode(self._in_view[:n])
            except MalformedDatagramError:
                c["malformed"] += 1
                continue
            if answer.kind != KIND_CURRENTS:
                c["malformed"] += 1
                continue
            if answer.session != self._session or answer.sequence != self._sequence:
                c["stale"] += 1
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
                "max_timeouts": s.max_timeouts, **self.counters,
                "round_trip_us": percentiles_us(rtt, ROUND_TRIP_QUANTILES),
                "init_round_trip_us": self._init_rtt_ns / 1e3 if self._init_rtt_ns >= 0
                else None}
