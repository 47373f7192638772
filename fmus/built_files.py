"""Whether the FMU files a build wrote are still the ones it wrote.

A build records the SHA-256 of every FMU it wrote in its manifest
(:func:`file_digests`); before the FMUs are reused, :func:`changed_files` compares them
with the files (a few MB, a few ms), so that an FMU truncated or edited since (issue 22,
L03) is built again instead of failing later in fmpy with a message that names neither
the file nor what to do.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

__all__ = ["changed_files", "damage_notice", "file_digests"]


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def file_digests(paths: list[Path]) -> dict[str, str]:
    """File name -> SHA-256 (hex) of each of ``paths`` (files of one folder)."""
    return {Path(p).name: _sha256(Path(p)) for p in paths}


def changed_files(recorded: object, paths: list[Path]) -> list[Path]:
    """Those of ``paths`` that are missing or differ from the digests ``recorded`` (the
    manifest's, by file name); every path if nothing usable was recorded."""
    if not isinstance(recorded, dict):
        return list(paths)
    changed = []
    for path in paths:
        try:
            same = recorded.get(Path(path).name) == _sha256(Path(path))
        except OSError:
            same = False
        if not same:
            changed.append(Path(path))
    return changed


def damage_notice(path: Path) -> str:
    """The one line telling that ``path``, a built FMU, is not the file its build wrote."""
    return (f"msds: warning: {path} is not the FMU the build wrote (damaged, truncated or "
            "edited since): building the FMUs again")
