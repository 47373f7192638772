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

Per client, one run at a time: an ``init`` of a new session (any sender) resets
the controller and makes that sender the client. A repeated request (same
session and sequence) gets the same answer again; an older sequence, another
session or another sender is *stale* and gets none; a datagram that does not
decode (or is a ``currents``) is *malformed* and gets none.
:class:`ControllerServer` puts a responder on a UDP socket.
"""

from __future__ import annotations

import socket
from dataclasses import dataclass
from typing import Any

import numpy as np

from fmus.controller_unit import AXES, ControllerUnit
from scenarios.cosim.udp.link import (
    DATAGRAM_BYTES,
    KIND_CURRENTS,
    KIND_INIT,
    Datagram,
    MalformedDatagramError,
    decode,
    encode_into,
)

__all__ = ["ControllerResponder", "ControllerServer", "ServerSettings"]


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
        How often the serving loop looks whether it is asked to stop (s).
    """

    host: str = "127.0.0.1"
    port: int = 9750
    poll_s: float = 0.1


class ControllerResponder:
    """The protocol's controller side, without a socket: datagram in, answer out.

    Parameters
    ----------
    parameters : dict
        Controller parameters by :class:`ControllerUnit` name
        (:func:`scenarios.runs.units_setup.server_parameters`).

    Raises
    ------
    ValueError
        A parameter the controller refuses. A throw-away controller is initialised and
        stepped once at construction, so this shows at once and any compilation is done
        before the first run (which would otherwise wait for it).
    """

    def __init__(self, parameters: dict[str, Any]) -> None:
        self.parameters = dict(parameters)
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
                         "malformed": 0, "errors": 0}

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
            request = decode(data)
        except MalformedDatagramError:
            c["malformed"] += 1
            return None
        if request.kind == KIND_CURRENTS:
            c["malformed"] += 1
            return None
        c["requests"] += 1
        ours = sender == self._client and request.session == self._session
        if ours and request.sequence == self._sequence:
            c["repeated"] += 1
            return self._answer
        if request.kind == KIND_INIT and not ours:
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
                    request.time_s, request.step_s, self._unit.real[self._out].tolist())
        self._answer = bytes(self._buffer)
        self.counters["answers"] += 1
        return self._answer

    def _failed(self, exc: Exception) -> None:
        """Count a controller error; the client's session ends here."""
        self.counters["errors"] += 1
        self.last_error = f"{type(exc).__name__}: {exc}"
        self._session = -1  # every later request of that run is stale
        return None

    def summary_line(self) -> str:
        """The counters in one line."""
        c = self.counters
        text = (f"{c['runs']} runs, {c['requests']} requests, {c['answers']} answers "
                f"({c['repeated']} repeated), {c['stale']} stale, {c['malformed']} malformed")
        return text + (f", {c['errors']} errors (last: {self.last_error})" if c["errors"] else "")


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
