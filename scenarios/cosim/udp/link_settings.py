"""The settings of the plant's end of the controller link, and their bounds.

:class:`UDPControllerSettings` (``[units.<name>] udp = "host:port"`` and the ``udp_*``
keys) checks every value against its documented bound, so that no wait of the link is
unbounded: :data:`TIMEOUT_MAX_S`, :data:`INIT_TIMEOUT_MAX_S`, :data:`MAX_TIMEOUTS_MAX`
and :data:`SILENCE_MAX_S`. :func:`parse_address` reads ``"host:port"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

__all__ = ["INIT_TIMEOUT_MAX_S", "MAX_TIMEOUTS_MAX", "SILENCE_MAX_S", "TIMEOUT_MAX_S",
           "UDPControllerSettings", "parse_address"]

#: Upper bound of ``udp_timeout_s``, the wait for one step's answer (s).
TIMEOUT_MAX_S = 10.0
#: Upper bound of ``udp_init_timeout_s``, the wait for the init's answer (s).
INIT_TIMEOUT_MAX_S = 600.0
#: Upper bound of ``udp_max_timeouts``.
MAX_TIMEOUTS_MAX = 100_000
#: Upper bound of ``udp_timeout_s * udp_max_timeouts``, the silence before the
#: controller is lost (s).
SILENCE_MAX_S = 600.0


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
    key_file : Path, optional
        The shared key's file (:mod:`scenarios.cosim.udp.link_key`); without it the key
        comes from ``MSDS_UDP_KEY``.
    insecure : bool
        No key: datagrams without a MAC (a development link; never with ``key_file``).

    Raises
    ------
    ValueError
        A value out of its range, a bound included (:data:`TIMEOUT_MAX_S`,
        :data:`INIT_TIMEOUT_MAX_S`, :data:`MAX_TIMEOUTS_MAX`, :data:`SILENCE_MAX_S`); one
        line starting with the field's name.
    """

    host: str
    port: int
    timeout_s: float = 0.005
    on_timeout: Literal["hold", "zero"] = "hold"
    max_timeouts: int = 10
    init_timeout_s: float = 1.0
    key_file: Path | None = None
    insecure: bool = False

    def __post_init__(self) -> None:
        bounds = {"timeout_s": TIMEOUT_MAX_S, "init_timeout_s": INIT_TIMEOUT_MAX_S}
        for name, bound in bounds.items():
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"udp_{name}: expected a finite number > 0, got {value!r}")
            if value > bound:
                raise ValueError(f"udp_{name}: {value:g} s is above the bound of {bound:g} s")
        if self.on_timeout not in ("hold", "zero"):
            raise ValueError(f"udp_on_timeout: expected \"hold\" or \"zero\", got "
                             f"{self.on_timeout!r}")
        if isinstance(self.max_timeouts, bool) or not isinstance(self.max_timeouts, int) \
                or not 1 <= self.max_timeouts <= MAX_TIMEOUTS_MAX:
            raise ValueError(f"udp_max_timeouts: expected an integer in 1 ... "
                             f"{MAX_TIMEOUTS_MAX}, got {self.max_timeouts!r}")
        silence = self.timeout_s * self.max_timeouts
        if silence > SILENCE_MAX_S:
            raise ValueError(f"udp_max_timeouts: {self.max_timeouts} x udp_timeout_s "
                             f"{self.timeout_s:g} s = {silence:g} s of silence before the "
                             f"controller is lost, above the bound of {SILENCE_MAX_S:g} s")
        if self.key_file is not None and self.insecure:
            raise ValueError("udp_insecure: not with udp_key_file (a key, or none)")
        if not 1 <= self.port <= 65535:
            raise ValueError(f"udp: port {self.port} is not in 1 ... 65535")

    @property
    def address(self) -> str:
        """``host:port`` as written."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{host}:{self.port}"
