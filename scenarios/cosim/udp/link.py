r"""The datagrams of the controller link over UDP (the hardware-in-the-loop protocol).

One request and one answer per macro step, each one UDP datagram, all numbers
little-endian (protocol version 2):

======  ====  =========  ==========================================================
offset  size  type       field
======  ====  =========  ==========================================================
0       1     uint8      ``version`` = :data:`VERSION` (2)
1       1     uint8      ``kind``: 1 = init, 2 = sample, 4 = close (plant ->
                         controller); 3 = currents, 5 = refused (controller -> plant)
2       2     uint16     ``count``: number of values (6)
4       8     uint64     ``session``: random, chosen by the plant per run, echoed
12      8     uint64     ``sequence``: the plant's step counter k (0 = init), echoed
20      8     float64    ``time_s``: start t of the step (s); t0 for init; echoed
28      8     float64    ``step_s``: the step h (s); 0 for init; echoed
36      8 n   float64    values: displacements x_amb1, y_amb1, x_amb2, y_amb2, x_amb3,
                         y_amb3 (m) in a request; currents i_x_amb1 ... i_y_amb3 (A)
                         in an answer, the same axis order
84      16    bytes      ``mac``: HMAC-SHA256 of bytes 0 ... 83 under the shared key,
                         truncated to its first 16 bytes (all zero on a link without
                         a key)
======  ====  =========  ==========================================================

So a datagram of six values is 100 bytes. ``init`` (sequence 0) starts a session:
the controller resets and takes its sample 0 at t0; ``sample`` k asks for the
samples in (t, t + h] with the given displacements (those at t + h under
Gauss-Seidel); the answer ``currents`` carries the request's session, sequence and
times. ``close`` ends the session (the plant's run is over; no answer). A
controller serving another session answers an ``init`` with ``refused`` (the
request's session and sequence, the values zero).

The MAC covers every field, the session and the sequence included, so a datagram
cannot be forged or altered without the key, and a replayed one is recognised by
its session and sequence (the caller's judgement: stale).

A datagram of the wrong size, an unknown version or kind, a ``count`` other than
the expected one or a value that is NaN or infinite is *malformed*
(:class:`MalformedDatagramError`); one whose MAC does not match is *forged*
(:class:`BadMACError`, a subclass checked before kind, count and values); the
caller counts them and drops them. The functions here are pure: bytes in, values
out.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import struct
from collections.abc import Sequence
from typing import NamedTuple

__all__ = [
    "AXIS_COUNT",
    "DATAGRAM_BYTES",
    "HEADER",
    "KIND_CLOSE",
    "KIND_CURRENTS",
    "KIND_INIT",
    "KIND_REFUSED",
    "KIND_SAMPLE",
    "KINDS",
    "MAC_BYTES",
    "VERSION",
    "BadMACError",
    "Datagram",
    "LinkAuthenticator",
    "MalformedDatagramError",
    "decode",
    "encode",
    "encode_into",
]

#: Protocol version carried in byte 0 (2: the MAC and a 64-bit session).
VERSION = 2
#: Plant -> controller: reset, sample 0 at t0.
KIND_INIT = 1
#: Plant -> controller: the displacements of step k.
KIND_SAMPLE = 2
#: Controller -> plant: the currents answering a request.
KIND_CURRENTS = 3
#: Plant -> controller: the session is over.
KIND_CLOSE = 4
#: Controller -> plant: the answer to an init while another session is served.
KIND_REFUSED = 5
#: Every kind, by name.
KINDS = {KIND_INIT: "init", KIND_SAMPLE: "sample", KIND_CURRENTS: "currents",
         KIND_CLOSE: "close", KIND_REFUSED: "refused"}
#: Values per datagram: six axes (x, y of AMB 1-3).
AXIS_COUNT = 6
#: The fixed header: version, kind, count, session, sequence, time_s, step_s.
HEADER = struct.Struct("<BBHQQdd")
_FULL = struct.Struct(f"<BBHQQdd{AXIS_COUNT}d")
#: Bytes of the MAC (HMAC-SHA256 truncated).
MAC_BYTES = 16
_BODY_BYTES = _FULL.size
#: Size of a datagram with :data:`AXIS_COUNT` values and the MAC (bytes).
DATAGRAM_BYTES = _BODY_BYTES + MAC_BYTES
_NO_MAC = bytes(MAC_BYTES)


class MalformedDatagramError(ValueError):
    """A datagram that is not a well-formed message of this protocol."""


class BadMACError(MalformedDatagramError):
    """A datagram whose MAC does not match its content under the link's key."""


class LinkAuthenticator:
    """The MAC of the datagrams under one shared key (HMAC-SHA256, first 16 bytes).

    Parameters
    ----------
    key : bytes or None
        The shared key (:mod:`scenarios.cosim.udp.link_key`); None: a link without
        authentication, whose MACs are all zero and never checked.
    """

    def __init__(self, key: bytes | None) -> None:
        self.keyed = key is not None
        self._inner = self._outer = None
        if key is not None:
            # HMAC (RFC 2104) from the two padded-key hash states, copied per datagram:
            # half the cost of copying an hmac object (tested equal to hmac.new)
            block = hashlib.sha256().block_size
            padded = (hashlib.sha256(key).digest() if len(key) > block else key).ljust(
                block, b"\0")
            self._inner = hashlib.sha256(bytes(b ^ 0x36 for b in padded))
            self._outer = hashlib.sha256(bytes(b ^ 0x5C for b in padded))

    def mac(self, body: bytes | bytearray | memoryview) -> bytes:
        """The MAC of ``body`` (bytes 0 ... 83 of a datagram)."""
        if self._inner is None or self._outer is None:
            return _NO_MAC
        inner = self._inner.copy()
        inner.update(body)
        outer = self._outer.copy()
        outer.update(inner.digest())
        return outer.digest()[:MAC_BYTES]

    def matches(self, data: bytes | bytearray | memoryview) -> bool:
        """True if the MAC of the :data:`DATAGRAM_BYTES`-byte ``data`` is right (always
        without a key); compared in constant time."""
        if self._inner is None:
            return True
        view = memoryview(data)
        return hmac.compare_digest(self.mac(view[:_BODY_BYTES]),
                                   view[_BODY_BYTES:DATAGRAM_BYTES])


class Datagram(NamedTuple):
    """One message of the link (immutable; a named tuple, cheap to make per step).

    Attributes
    ----------
    kind : int
        :data:`KIND_INIT`, :data:`KIND_SAMPLE` or :data:`KIND_CURRENTS`.
    session : int
        The run's session number (0 ... 2**64 - 1).
    sequence : int
        The step counter k (0 ... 2**64 - 1; 0 = init).
    time_s : float
        Start of the step t (s); t0 for init.
    step_s : float
        The step h (s); 0 for init.
    values : tuple of float
        Six displacements (m) or six currents (A).
    """

    kind: int
    session: int
    sequence: int
    time_s: float
    step_s: float
    values: tuple[float, ...]


def encode_into(buffer: bytearray, kind: int, session: int, sequence: int,
                time_s: float, step_s: float, values: Sequence[float],
                auth: LinkAuthenticator) -> None:
    """Write one datagram, its MAC included, into the first :data:`DATAGRAM_BYTES` bytes
    of ``buffer``.

    Parameters
    ----------
    buffer : bytearray
        At least :data:`DATAGRAM_BYTES` long.
    kind, session, sequence, time_s, step_s
        As in :class:`Datagram` (times in s).
    values : sequence of float
        Six values (m or A); a list of floats is fastest.
    auth : LinkAuthenticator
        The link's key.

    Raises
    ------
    struct.error
        A field out of its range, not six values.
    """
    _FULL.pack_into(buffer, 0, VERSION, kind, AXIS_COUNT, session, sequence, time_s, step_s,
                    *values)
    buffer[_BODY_BYTES:DATAGRAM_BYTES] = auth.mac(memoryview(buffer)[:_BODY_BYTES])


def encode(message: Datagram, auth: LinkAuthenticator) -> bytes:
    """The bytes of ``message`` with its MAC (see the module docstring for the layout)."""
    buffer = bytearray(DATAGRAM_BYTES)
    encode_into(buffer, message.kind, message.session, message.sequence, message.time_s,
                message.step_s, message.values, auth)
    return bytes(buffer)


def decode(data: bytes | bytearray | memoryview, auth: LinkAuthenticator) -> Datagram:
    """The message in ``data``, its MAC checked under ``auth``.

    Raises
    ------
    BadMACError
        The MAC does not match (checked after size and version, before the rest).
    MalformedDatagramError
        Wrong size, version, kind or count, or a time or value that is not finite (one
        line).
    """
    size = len(data)
    if size < HEADER.size:
        raise MalformedDatagramError(f"{size} bytes, shorter than the {HEADER.size}-byte "
                                     "header")
    version = data[0]
    if version != VERSION:
        raise MalformedDatagramError(f"version {version}, expected {VERSION}")
    if size != DATAGRAM_BYTES:
        raise MalformedDatagramError(f"{size} bytes, expected {DATAGRAM_BYTES} for "
                                     f"{AXIS_COUNT} values and the MAC")
    if not auth.matches(data):
        raise BadMACError("the MAC does not match (another key, or forged)")
    fields = _FULL.unpack_from(data, 0)
    kind, count = fields[1], fields[2]
    if kind not in KINDS:
        raise MalformedDatagramError(f"unknown kind {kind}")
    if count != AXIS_COUNT:
        raise MalformedDatagramError(f"{count} values, expected {AXIS_COUNT}")
    for value in fields[5:]:
        if not math.isfinite(value):
            raise MalformedDatagramError("a time or value is NaN or infinite")
    return Datagram(kind, fields[3], fields[4], fields[5], fields[6], fields[7:])
