"""The temporary folder of one build, and the removal of those a killed build left.

Everything a build writes to the temporary directory, in this process and in its child
processes, goes under one folder, ``<tmp>/msds_build_<pid>_<8 hex>``, holding the
marker file ``msds-build-owner.json`` (the owner's pid and, on Linux, its start time in
clock ticks since boot). :func:`build_scratch` makes it, points :mod:`tempfile` and the
children's ``TMPDIR`` at it for the block and removes it at the end, whatever ends the
block. A build killed with ``kill -9`` cannot remove it; :func:`remove_stale_scratch`,
called when the next build starts, removes every such folder whose owner is gone (no
process with that pid, or one started at another time). A folder is removed only if its
name has that form and its marker names the same pid: nothing else in the temporary
directory is touched.
"""

from __future__ import annotations

import json
import os
import re
import secrets
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["MARKER", "PREFIX", "build_scratch", "owner_alive", "remove_stale_scratch"]

#: Name start of a build's temporary folder.
PREFIX = "msds_build_"
#: The marker file naming the folder's owner.
MARKER = "msds-build-owner.json"
_NAME = re.compile(rf"^{PREFIX}(\d+)_[0-9a-f]{{8}}$")


def _start_ticks(pid: int) -> int | None:
    """Start time of process ``pid`` (clock ticks since boot, ``/proc/<pid>/stat``
    field 22), or None where there is no ``/proc`` or no such process."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text(encoding="ascii", errors="replace")
    except OSError:
        return None
    fields = stat.rpartition(")")[2].split()  # after the command name, which may hold spaces
    try:
        return int(fields[19])
    except (IndexError, ValueError):
        return None


def owner_alive(pid: int, start_ticks: int | None) -> bool:
    """Whether the process ``pid`` that started at ``start_ticks`` still runs.

    Parameters
    ----------
    pid : int
        Process id from a marker.
    start_ticks : int or None
        Its start time from the marker (None: unknown, the pid alone decides).
    """
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # another user's process: it exists
    except OSError:
        return True  # cannot tell: keep the folder
    if start_ticks is None:
        return True
    now = _start_ticks(pid)
    return now is None or now == start_ticks


def remove_stale_scratch(tmp: Path | None = None) -> list[Path]:
    """Remove the build folders under ``tmp`` whose owner is gone; the folders removed.

    Parameters
    ----------
    tmp : Path, optional
        The temporary directory; default :func:`tempfile.gettempdir`.
    """
    tmp = Path(tempfile.gettempdir() if tmp is None else tmp)
    removed = []
    try:
        entries = list(tmp.iterdir())
    except OSError:
        return removed
    for folder in entries:
        match = _NAME.match(folder.name)
        if match is None or folder.is_symlink() or not folder.is_dir():
            continue
        try:
            marker = json.loads((folder / MARKER).read_text(encoding="utf-8"))
            pid, ticks = int(marker["pid"]), marker.get("start_ticks")
        except (OSError, ValueError, KeyError, TypeError):
            continue  # no marker (yet): not provably a build's, or one being made
        if pid != int(match.group(1)) or owner_alive(pid, None if ticks is None else int(ticks)):
            continue
        shutil.rmtree(folder, ignore_errors=True)
        if not folder.exists():
            removed.append(folder)
    return removed


@contextmanager
def build_scratch() -> Iterator[Path]:
    """A build's temporary folder (module doc) for the block; removed at its end.

    Within the block :func:`tempfile.gettempdir` and the ``TMPDIR`` of child processes
    name it; both are restored at the end.
    """
    pid = os.getpid()
    folder = Path(tempfile.gettempdir()) / f"{PREFIX}{pid}_{secrets.token_hex(4)}"
    folder.mkdir(mode=0o700)
    saved_tempdir, saved_env = tempfile.tempdir, os.environ.get("TMPDIR")
    try:
        marker = {"pid": pid, "start_ticks": _start_ticks(pid)}
        (folder / MARKER).write_text(json.dumps(marker) + "\n", encoding="utf-8")
        tempfile.tempdir = str(folder)
        os.environ["TMPDIR"] = str(folder)
        yield folder
    finally:
        tempfile.tempdir = saved_tempdir
        if saved_env is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = saved_env
        shutil.rmtree(folder, ignore_errors=True)
