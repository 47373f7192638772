"""The shared key of the controller link: where it comes from, what it must be.

Both ends of the link (the plant, :mod:`~scenarios.cosim.udp.controller_handle`, and
the controller, :mod:`~scenarios.cosim.udp.controller_server`) authenticate every
datagram with the same secret key (:class:`~scenarios.cosim.udp.link.LinkAuthenticator`).
The key is never given on a command line (where ``ps`` shows it to every user):

* a *key file* (``--key-file PATH``, ``[units.controller] udp_key_file = "PATH"``): its
  content, surrounding whitespace removed, is the key. The file must not be readable by
  the group or others (mode ``0600``; not checked on Windows). :func:`write_key_file`
  (``msds controller-key PATH``) writes 32 random bytes as 64 hex digits, mode ``0600``;
* else the environment variable :data:`KEY_ENV` (``MSDS_UDP_KEY``): its value, encoded
  as UTF-8, is the key;
* else no key: refused, unless the link is explicitly insecure (``--insecure``,
  ``udp_insecure = true``), for a development link on one machine.

A key shorter than :data:`MIN_KEY_BYTES` is refused. Every refusal is one line naming
the file or the variable (:class:`LinkKeyError`).
"""

from __future__ import annotations

import os
import secrets
import stat
from collections.abc import Mapping
from pathlib import Path

__all__ = ["KEY_ENV", "MIN_KEY_BYTES", "LinkKeyError", "read_key_file", "resolve_key",
           "write_key_file"]

#: The environment variable that holds the key itself.
KEY_ENV = "MSDS_UDP_KEY"
#: Shortest key accepted (bytes).
MIN_KEY_BYTES = 16
#: Random bytes in a key file written by :func:`write_key_file`.
NEW_KEY_BYTES = 32


class LinkKeyError(ValueError):
    """No usable key for the controller link (one line naming the file or variable)."""


def _checked(key: bytes, where: str) -> bytes:
    if len(key) < MIN_KEY_BYTES:
        raise LinkKeyError(f"{where}: the key is {len(key)} bytes, expected at least "
                           f"{MIN_KEY_BYTES} (`msds controller-key PATH` writes a good one)")
    return key


def read_key_file(path: Path) -> bytes:
    """The key in ``path`` (its content, surrounding whitespace removed).

    Raises
    ------
    LinkKeyError
        The file cannot be read, is readable by the group or others (POSIX), or holds
        fewer than :data:`MIN_KEY_BYTES` bytes (one line naming the file).
    """
    try:
        mode = path.stat().st_mode
        data = path.read_bytes()
    except OSError as exc:
        raise LinkKeyError(f"key file {path}: cannot read it: {exc.strerror or exc}") from None
    if os.name == "posix" and mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise LinkKeyError(f"key file {path}: readable or writable by group/others (mode "
                           f"{stat.S_IMODE(mode):04o}); keep it private: chmod 600 {path}")
    return _checked(data.strip(), f"key file {path}")


def resolve_key(key_file: Path | None, insecure: bool, insecure_name: str = "--insecure",
                environ: Mapping[str, str] | None = None) -> bytes | None:
    """The link's key: from ``key_file``, else from :data:`KEY_ENV`, else None if
    ``insecure`` (see the module docstring).

    Parameters
    ----------
    key_file : Path, optional
        The key file.
    insecure : bool
        No key at all: an unauthenticated link (never together with ``key_file``).
    insecure_name : str
        How the user asks for ``insecure`` (``--insecure``, ``udp_insecure = true``), for
        the message when no key is found.
    environ : mapping, optional
        The environment (default ``os.environ``).

    Raises
    ------
    LinkKeyError
        A bad key file or variable, or no key and not ``insecure`` (one line).
    """
    if insecure:
        return None
    if key_file is not None:
        return read_key_file(key_file)
    value = (os.environ if environ is None else environ).get(KEY_ENV)
    if value is not None:
        return _checked(value.strip().encode(), f"environment variable {KEY_ENV}")
    raise LinkKeyError(f"no key for the authenticated UDP link: give a key file (mode 0600; "
                       f"`msds controller-key PATH` writes one) or set {KEY_ENV}, or choose "
                       f"an unauthenticated development link with {insecure_name}")


def write_key_file(path: Path) -> None:
    """Write a new key (:data:`NEW_KEY_BYTES` random bytes as hex digits and a newline) to
    ``path``, created with mode ``0600``.

    Raises
    ------
    LinkKeyError
        ``path`` exists already, or cannot be created (one line naming it).
    """
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise LinkKeyError(f"key file {path}: exists already; not replaced (remove it first "
                           "to make a new key; both ends need the same one)") from None
    except OSError as exc:
        raise LinkKeyError(f"key file {path}: cannot create it: {exc.strerror or exc}") \
            from None
    with os.fdopen(fd, "w") as file:
        file.write(secrets.token_hex(NEW_KEY_BYTES) + "\n")
