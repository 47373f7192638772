"""The project's own PID behind the UDP link: a controller to close the loop on one machine.

:class:`ControllerResponder` answers the datagrams of :mod:`scenarios.cosim.udp.link`
with the built-in :class:`fmus.controller_unit.ControllerUnit`, run natively with
the parameters the master would set on the built-in Controller
(:func:`scenarios.runs.units_setup.server_parameters`: the scenario's PID over the
model's, the sample time ``[controller] sample_time_s`` or ``simulation.step_s``) and
called exactly as the master calls it: ``init`` sets the six displacements and calls
``initialise(t0)`` (sample 0), ``sample`` k sets them and calls
``do_step(t, h)`` with the request's t and h. So a run through the link
computes what the run with the built-in controller computes, bit for bit.

One session at a time. Every datagram's MAC is checked under the shared key first
(:class:`~scenarios.cosim.udp.link.LinkAuthenticator`); a wrong one is counted
(``bad_mac``), logged once per sender and gets no answer. With no session running, an
``init`` of a new session resets the controller and makes that sender and session the
client. While one runs, an ``init`` from anyone else (another sender, or another
session) is *refused*: counted, logged in one line once per sender and session,
answered ``refused``; the running session goes on untouched (the log stops after
100 such lines; the counters do not). The session ends with the
client's ``close``, a controller error, or ``idle_s`` without a request from the
client (a plant that died). An ``init`` of a session that has ended (a replay) is
stale.

Within the session, a repeated request (same session and sequence) gets the same
answer again; an older sequence, another session or another sender is *stale* and
gets none; a datagram that does not decode (or is a ``currents``) is *malformed*
and gets none. :class:`ControllerServer` puts a responder on a UDP socket.
"""

from __future__ import annotations

import ipaddress
import socket
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from fmus.controller_unit import AXES, ControllerUnit
from scenarios.cosim.udp.link import (
    AXIS_COUNT,
    DATAGRAM_BYTES,
    KIND_CLOSE,
    KIND_CURRENTS,
    KIND_INIT,
    KIND_REFUSED,
    BadMACError,
    Datagram,
    LinkAuthenticator,
    MalformedDatagramError,
    decode,
    encode,
    encode_into,
)

__all__ = ["IDLE_MAX_S", "ControllerResponder", "ControllerServer", "ServerSettings",
           "exposure_warning"]

#: Upper bound of ``idle_s`` (s).
IDLE_MAX_S = 600.0
_REMEMBERED = 1024  # ended sessions kept (replayed inits refused)
_LOGGED_MAX = 100  # distinct log lines, then silence (a flood from many ports logs no more)


def _index(value_references: np.ndarray) -> slice | np.ndarray:
    """A slice where the value references are consecutive (faster to assign), else them."""
    first = int(value_references[0])
    if np.array_equal(value_references, np.arange(first, first + value_references.size)):
        return slice(first, first + value_references.size)
    return value_references


@dataclass(frozen=True)
class ServerSettings:
    """Where the server listens.

    Parameters
    ----------
    host : str
        Address to bind (``127.0.0.1`` = this machine only; ``0.0.0.0`` = every
        interface).
    port : int
        UDP port (0 = any free one, see :attr:`ControllerServer.address`).
    poll_s : float
        How often the serving loop looks whether it is asked to stop (s), at most 0.1 s.
    """

    host: str = "127.0.0.1"
    port: int = 9750
    poll_s: float = 0.1

    def __post_init__(self) -> None:
        if not 0 < self.poll_s <= 0.1:
            raise ValueError(f"poll_s: expected a time in (0, 0.1] s, got {self.poll_s!r}")


class ControllerResponder:
    """The protocol's controller side, without a socket: datagram in, answer out.

    Parameters
    ----------
    parameters : dict
        Controller parameters by :class:`ControllerUnit` name
        (:func:`scenarios.runs.units_setup.server_parameters`).
    key : bytes or None
        The shared key (:mod:`scenarios.cosim.udp.link_key`); None: no MAC checked (a
        development link).
    idle_s : float
        A session without a request from its client for this long has ended (s), in
        (0, :data:`IDLE_MAX_S`].
    log : callable, optional
        Called with one line per event worth a log (a refused init, a wrong MAC: once per
        sender).
    clock : callable
        Monotonic time (s); a test's fake clock.

    Raises
    ------
    ValueError
        A parameter the controller refuses, or ``idle_s`` out of range. A throw-away
        controller is initialised and stepped once at construction, so this shows at
        once and any compilation is done before the first run (which would otherwise
        wait for it).
    """

    def __init__(self, parameters: dict[str, Any], key: bytes | None, idle_s: float = 10.0,
                 log: Callable[[str], None] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not 0 < idle_s <= IDLE_MAX_S:
            raise ValueError(f"idle_s: expected a time in (0, {IDLE_MAX_S:g}] s, got "
                             f"{idle_s!r}")
        self.parameters = dict(parameters)
        self._auth = LinkAuthenticator(key)
        self.idle_s = float(idle_s)
        self._log = log or (lambda line: None)
        self._clock = clock
        self._last_request = 0.0
        self._ended: deque[int] = deque(maxlen=_REMEMBERED)
        self._logged: set[Any] = set()
        self._warm_up()
        self._unit: ControllerUnit | None = None
        self._in = _index(ControllerUnit.value_references(AXES))
        self._out = _index(ControllerUnit.value_references([f"i_{a}" for a in AXES]))
        self._buffer = bytearray(DATAGRAM_BYTES)
        self._client: Any = None
        self._session = -1
        self._sequence = -1
        self._answer = b""
        self.last_error = ""
        self.counters = {"runs": 0, "requests": 0, "answers": 0, "repeated": 0, "stale": 0,
                         "malformed": 0, "bad_mac": 0, "refused": 0, "closed": 0,
                         "errors": 0}

    def _warm_up(self) -> None:
        unit = self._new_unit()
        unit.initialise(0.0, None)
        h = float(unit.get("sample_time"))  # the parameters' or the unit's default
        unit.do_step(0.0, h)

    def _new_unit(self) -> ControllerUnit:
        unit = ControllerUnit()
        for name, value in self.parameters.items():
            unit.set(name, value)
        return unit

    def handle(self, data: bytes | memoryview, sender: Any) -> bytes | None:
        """The answer to one datagram from ``sender`` (any hashable address), or None
        (counted as stale, malformed or an error of the controller)."""
        c = self.counters
        try:
            request = decode(data, self._auth)
        except BadMACError:
            c["bad_mac"] += 1
            self._log_once(("mac", sender), f"dropped a datagram with a wrong MAC from "
                           f"{_name(sender)} (another key, or not the plant); further ones "
                           "from there are counted, not logged")
            return None
        except MalformedDatagramError:
            c["malformed"] += 1
            return None
        if request.kind in (KIND_CURRENTS, KIND_REFUSED):
            c["malformed"] += 1
            return None
        c["requests"] += 1
        now = self._clock()
        ours = self._client is not None and sender == self._client \
            and request.session == self._session
        if ours:
            self._last_request = now
        elif self._client is not None and now - self._last_request > self.idle_s:
            self._end()  # the client went silent: its session is over
        if ours and request.kind == KIND_CLOSE:
            c["closed"] += 1
            self._end()
            return None
        if ours and request.sequence == self._sequence:
            c["repeated"] += 1
            return self._answer
        if request.kind == KIND_INIT and not ours:
            if self._client is not None:
                return self._refuse(request, sender)
            if request.session in self._ended:
                c["stale"] += 1  # a replayed init of a session that has ended
                return None
            self._last_request = now
            return self._reset(request, sender)
        if not ours or request.kind == KIND_INIT or request.sequence < self._sequence:
            c["stale"] += 1
            return None
        assert self._unit is not None
        unit = self._unit
        unit.real[self._in] = request.values
        try:
            unit.do_step(request.time_s, request.step_s)
        except Exception as exc:  # the unit's own error: no answer, the plant times out
            return self._failed(exc)
        return self._reply(request)

    def _log_once(self, key: Any, line: str) -> None:
        """Log ``line`` the first time ``key`` comes; after :data:`_LOGGED_MAX` lines, one
        last line and no more (the counters go on)."""
        if key in self._logged or len(self._logged) > _LOGGED_MAX:
            return
        self._logged.add(key)
        if len(self._logged) > _LOGGED_MAX:
            line = (f"{_LOGGED_MAX} lines logged; further wrong MACs and refused inits are "
                    "counted, not logged")
        self._log(line)

    def _end(self) -> None:
        """The session is over: the next init of a new session starts one."""
        if self._client is not None:
            self._ended.append(self._session)
        self._client, self._session, self._sequence, self._unit = None, -1, -1, None

    def _refuse(self, request: Datagram, sender: Any) -> bytes:
        """An init while a session runs: counted, logged once, answered ``refused``."""
        self.counters["refused"] += 1
        self._log_once(("refused", sender, request.session),
                       f"refused an init from {_name(sender)} (session "
                       f"{request.session:016x}): serving {_name(self._client)} (session "
                       f"{self._session:016x}), one session at a time")
        return encode(request._replace(kind=KIND_REFUSED, values=(0.0,) * AXIS_COUNT),
                      self._auth)

    def _reset(self, request: Datagram, sender: Any) -> bytes | None:
        """A new run: a fresh controller, its sample 0 at t0."""
        self._client, self._session, self._sequence = sender, request.session, -1
        self._unit = None
        try:
            unit = self._new_unit()
            unit.real[self._in] = request.values
            unit.initialise(request.time_s, None)
        except Exception as exc:
            return self._failed(exc)
        self._unit = unit
        self.counters["runs"] += 1
        return self._reply(request)

    def _reply(self, request: Datagram) -> bytes:
        assert self._unit is not None
        self._sequence = request.sequence
        encode_into(self._buffer, KIND_CURRENTS, request.session, request.sequence,
                    request.time_s, request.step_s, self._unit.real[self._out].tolist(),
                    self._auth)
        self._answer = bytes(self._buffer)
        self.counters["answers"] += 1
        return self._answer

    def _failed(self, exc: Exception) -> None:
        """Count a controller error; the client's session ends here."""
        self.counters["errors"] += 1
        self.last_error = f"{type(exc).__name__}: {exc}"
        self._end()  # every later request of that run is stale
        return None

    def summary_line(self) -> str:
        """The counters in one line."""
        c = self.counters
        text = (f"{c['runs']} runs, {c['requests']} requests, {c['answers']} answers "
                f"({c['repeated']} repeated), {c['stale']} stale, {c['malformed']} malformed, "
                f"{c['bad_mac']} with a wrong MAC, {c['refused']} inits refused")
        return text + (f", {c['errors']} errors (last: {self.last_error})" if c["errors"] else "")


def exposure_warning(host: str, keyed: bool) -> str | None:
    """What a server bound to ``host`` exposes, in one line; None on a loopback address.

    Parameters
    ----------
    host : str
        The bound address (``0.0.0.0``: every interface).
    keyed : bool
        Whether the datagrams are authenticated.
    """
    try:
        if ipaddress.ip_address(host).is_loopback:
            return None
    except ValueError:  # a host name: not known to be loopback
        pass
    who = ("anyone who can reach it and holds the key can drive the plant's currents, and "
           "anyone on the path can read the datagrams (not encrypted)" if keyed else
           "WITHOUT a key (--insecure) anyone who can reach it can drive the plant's "
           "currents")
    return f"listening on {host}, not loopback: {who}"


def _name(sender: Any) -> str:
    """``host:port`` of a socket address (any other sender as it is)."""
    if isinstance(sender, tuple) and len(sender) >= 2:
        host = f"[{sender[0]}]" if ":" in str(sender[0]) else sender[0]
        return f"{host}:{sender[1]}"
    return str(sender)


class ControllerServer:
    """A :class:`ControllerResponder` on a UDP socket.

    Parameters
    ----------
    responder : ControllerResponder
        Computes the answers.
    settings : ServerSettings
        Address to bind.

    Raises
    ------
    OSError
        The address cannot be resolved or bound.
    """

    def __init__(self, responder: ControllerResponder, settings: ServerSettings) -> None:
        self.responder = responder
        self.settings = settings
        family, kind, proto, _, address = socket.getaddrinfo(
            settings.host, settings.port, 0, socket.SOCK_DGRAM)[0]
        self._sock = socket.socket(family, kind, proto)
        try:
            self._sock.bind(address)
        except OSError:
            self._sock.close()
            raise
        self._sock.settimeout(settings.poll_s)
        self._buffer = bytearray(2048)
        self._stop = False

    @property
    def address(self) -> tuple[str, int]:
        """The bound (host, port)."""
        host, port = self._sock.getsockname()[:2]
        return host, port

    def serve(self) -> None:
        """Answer datagrams until :meth:`stop` (from another thread or a signal handler)."""
        sock, view, handle = self._sock, memoryview(self._buffer), self.responder.handle
        while not self._stop:
            try:
                n, sender = sock.recvfrom_into(self._buffer)
            except TimeoutError:
                continue
            except OSError:
                if self._stop:
                    break
                continue
            answer = handle(view[:n], sender)
            if answer is not None:
                try:
                    sock.sendto(answer, sender)
                except OSError:  # the client is gone; its next request decides
                    pass

    def stop(self) -> None:
        """Ask :meth:`serve` to return (within ``poll_s``)."""
        self._stop = True

    def close(self) -> None:
        """Close the socket."""
        self._sock.close()
