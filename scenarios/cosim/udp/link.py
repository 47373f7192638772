r"""The datagrams of the controller link over UDP (the hardware-in-the-loop protocol).

One request and one answer per macro step, each one UDP datagram, all numbers
little-endian:

======  ====  =========  ==========================================================
offset  size  type       field
======  ====  =========  ==========================================================
0       1     uint8      ``version`` = :data:`VERSION` (1)
1       1     uint8      ``kind``: 1 = init, 2 = sample (plant -> controller),
                         3 = currents (controller -> plant)
2       2     uint16     ``count``: number of values (6)
4       4     uint32     ``session``: chosen by the plant per run, echoed
8       8     uint64     ``sequence``: the plant's step counter k (0 = init), echoed
16      8     float64    ``time_s``: start t of the step (s); t0 for init; echoed
24      8     float64    ``step_s``: the step h (s); 0 for init; echoed
32      8 n   float64    values: displacements x_amb1, y_amb1, x_amb2, y_amb2, x_amb3,
                         y_amb3 (m) in a request; currents i_x_amb1 ... i_y_amb3 (A)
                         in an answer, the same axis order
======  ====  =========  ==========================================================

So a datagram of six values is 80 bytes. ``init`` (sequence 0) resets the
controller and is its sample 0 at t0; ``sample`` k asks for the samples in
(t, t + h] with the given displacements (those at t + h under Gauss-Seidel); the
answer ``currents`` carries the request's session, sequence and times.

A datagram of the wrong size, an unknown version or kind, a ``count`` other than
the expected one or a value that is NaN or infinite is *malformed*
(:class:`MalformedDatagramError`); the caller counts it and drops it. Whether an
answer is *stale* (another session, an old sequence) is the caller's judgement.
The functions here are pure: bytes in, values out.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from typing import NamedTuple

__all__ = [
    "AXIS_COUNT",
    "DATAGRAM_BYTES",
    "HEADER",
    "KIND_CURRENTS",
    "KIND_INIT",
    "KIND_SAMPLE",
    "KINDS",
    "VERSION",
    "Datagram",
    "MalformedDatagramError",
    "decode",
    "encode",
    "encode_into",
]

#: Protocol version carried in byte 0.
VERSION = 1
#: Plant -> controller: reset, sample 0 at t0.
KIND_INIT = 1
#: Plant -> controller: the displacements of step k.
KIND_SAMPLE = 2
#: Controller -> plant: the currents answering a request.
KIND_CURRENTS = 3
#: Every kind, by name.
KINDS = {KIND_INIT: "init", KIND_SAMPLE: "sample", KIND_CURRENTS: "currents"}
#: Values per datagram: six axes (x, y of AMB 1-3).
AXIS_COUNT = 6
#: The fixed header: version, kind, count, session, sequence, time_s, step_s.
HEADER = struct.Struct("<BBHIQdd")
_FULL = struct.Struct(f"<BBHIQdd{AXIS_COUNT}d")
#: Size of a datagram with :data:`AXIS_COUNT` values (bytes).
DATAGRAM_BYTES = _FULL.size


class MalformedDatagramError(ValueError):
    """A datagram that is not a well-formed message of this protocol."""


class Datagram(NamedTuple):
    """One message of the link (immutable; a named tuple, cheap to make per step).

    Attributes
    ----------
    kind : int
        :data:`KIND_INIT`, :data:`KIND_SAMPLE` or :data:`KIND_CURRENTS`.
    session : int
        The run's session number (0 ... 2**32 - 1).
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


def encode_into(buffer: bytearray | memoryview, kind: int, session: int, sequence: int,
                time_s: float, step_s: float, values: Sequence[float]) -> None:
    """Write one datagram into the first :data:`DATAGRAM_BYTES` bytes of ``buffer``.

    Parameters
    ----------
    buffer : bytearray or memoryview
        At least :data:`DATAGRAM_BYTES` long.
    kind, session, sequence, time_s, step_s
        As in :class:`Datagram` (times in s).
    values : sequence of float
        Six values (m or A); a list of floats is fastest.

    Raises
    ------
    struct.error
        A field out of its range, not six values.
    """
    _FULL.pack_into(buffer, 0, VERSION, kind, AXIS_COUNT, session, sequence, time_s, step_s,
                    *values)


def encode(message: Datagram) -> bytes:
    """The bytes of ``message`` (see the module docstring for the layout)."""
    buffer = bytearray(DATAGRAM_BYTES)
    encode_into(buffer, message.kind, message.session, message.sequence, message.time_s,
                message.step_s, message.values)
    return bytes(buffer)


def decode(data: bytes | bytearray | memoryview) -> Datagram:
    """The message in ``data``.

    Raises
    ------
    MalformedDatagramError
        Wrong size, version, kind or count, or a time or value that is not finite (one
        line).
    """
    size = len(data)
    if size < HEADER.size:
        raise MalformedDatagramError(f"{size} bytes, shorter than the {HEADER.size}-byte "
                                     "header")
    fields = _FULL.unpack_from(data, 0) if size == DATAGRAM_BYTES else \
        HEADER.unpack_from(data, 0)
    version, kind, count = fields[0], fields[1], fields[2]
    if version != VERSION:
        raise MalformedDatagramError(f"version {version}, expected {VERSION}")
    if kind not in KINDS:
        raise MalformedDatagramError(f"unknown kind {kind}")
    if count != AXIS_COUNT:
        raise MalformedDatagramError(f"{count} values, expected {AXIS_COUNT}")
    if size != DATAGRAM_BYTES:
        raise MalformedDatagramError(f"{size} bytes, expected {DATAGRAM_BYTES} for "
                                     f"{AXIS_COUNT} values")
    for value in fields[5:]:
        if not math.isfinite(value):
            raise MalformedDatagramError("a time or value is NaN or infinite")
    return Datagram(kind, fields[3], fields[4], fields[5], fields[6], fields[7:])
