"""Which files of a folder msds wrote: the manifest ``msds-results.json``.

Every results folder carries :data:`MANIFEST`, a small JSON file::

    {"written_by": "msds", "command": "msds run scenarios/fig9_unloaded.toml",
     "scenario_digest": "3f0c...", "written_at": "2026-12-18T19:02:11+0000",
     "complete": true, "files": ["nmcm/summary.json", ...], "folders": ["points"]}

``files`` lists every file msds wrote (relative, ``/`` separated); ``folders`` names
sub-folders whose whole content is msds's (a sweep's ``points/``, written point by
point); a sub-folder with a manifest of its own (a paper study's run) is judged by that
one; ``complete`` is false while a command writes, and stays false if it was stopped.

A folder msds is asked to write (``--out``) that is not empty is used only if every file
in it is msds's (:func:`foreign_files` is empty); anything else (a user's folder, a file
added to a results folder) is refused before anything is written or moved, with one line
naming the folder and a file msds did not write (:class:`ForeignFolderError`). With
``--force`` it is not deleted either: :func:`set_aside` renames it to
``<name>.before-<time>`` beside it, and the command says so.
"""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

__all__ = ["MANIFEST", "ForeignFolderError", "check_replaceable", "check_writable",
           "foreign_files", "listed_files", "set_aside", "write_manifest"]

#: The manifest of a results folder: what wrote it and the files it holds.
MANIFEST = "msds-results.json"

#: Hidden siblings msds makes beside a folder it writes (``.<name>.partial-<pid>``, the
#: ``.old-<pid>`` of a replace and the ``.msds-lock``): msds's by their name.
_OWN_HIDDEN = re.compile(r"^\.[^/]+\.(partial-\d+|old-\d+|msds-lock)(/|$)")


class ForeignFolderError(ValueError):
    """An output folder holds files msds did not write (one line; nothing was touched)."""


def _files(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")
                  if p.is_file() or p.is_symlink())


def _read_manifest(folder: Path) -> dict | None:
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(manifest, dict) or manifest.get("written_by") != "msds" \
            or not isinstance(manifest.get("files"), list):
        return None
    return manifest


def listed_files(folder: Path) -> list[Path]:
    """Every file the manifest of ``folder`` lists (paths in ``folder``, as written).

    Raises
    ------
    OSError, ValueError
        No readable manifest in ``folder``.
    """
    manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    return [folder / name for name in manifest["files"]]


def foreign_files(folder: Path) -> list[str]:
    """The files of ``folder`` (relative, sorted) msds did not write: those its manifest
    neither lists nor holds in a listed folder, nor in a sub-folder with a manifest of
    its own that lists them (all of them if it has no readable manifest; [] for an
    empty or missing folder)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    manifest = _read_manifest(folder)
    listed = set(manifest["files"]) | {MANIFEST} if manifest else set()
    owned = tuple(f"{d.rstrip('/')}/" for d in (manifest or {}).get("folders", ()))
    foreign: list[str] = []
    nested: dict[str, list[str]] = {}
    for name in _files(folder):
        if name in listed or name.startswith(owned) or _OWN_HIDDEN.match(name):
            continue
        top = name.split("/", 1)[0]
        if "/" in name and (folder / top / MANIFEST).is_file():
            nested.setdefault(top, [])
            continue
        foreign.append(name)
    for top in nested:
        foreign += [f"{top}/{name}" for name in foreign_files(folder / top)]
    return sorted(foreign)


def check_writable(path: Path, option: str = "--out", named: Path | str | None = None) -> None:
    """Refuse in one line (``ValueError``) a folder ``path`` that cannot be created or
    written (read-only file system, no permission), by making and removing a probe
    file in it or in its nearest existing parent; nothing else is touched. The line
    names ``option`` and ``named`` (default ``path``)."""
    path = Path(path)
    shown = path if named is None else named
    probe_dir = path
    while not probe_dir.exists():
        probe_dir = probe_dir.parent
    if not probe_dir.is_dir():
        raise ValueError(f"{option} {shown}: cannot write there: {probe_dir} is a file")
    probe = probe_dir / f".msds-probe-{os.getpid()}"
    try:
        fd = os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
    except OSError as exc:
        raise ValueError(f"{option} {shown}: cannot write in {probe_dir}: "
                         f"{exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)


def check_replaceable(final: Path, force: bool = False, option: str = "--out") -> None:
    """Refuse an output folder ``final`` msds may not write, in one line naming it.

    Raises
    ------
    ForeignFolderError
        ``final`` holds files msds did not write (:func:`foreign_files`), unless
        ``force``.
    ValueError
        ``final`` is a file, is the current folder or one that holds it (a command
        that replaces its folder would move the folder you work in), or cannot be
        written (:func:`check_writable`).
    """
    final = Path(final)
    if final.exists() and not final.is_dir():
        raise ValueError(f"{option} {final}: is a file; expected a folder")
    resolved, here = final.resolve(), Path.cwd().resolve()
    if resolved == here or resolved in here.parents:
        raise ValueError(f"{option} {final}: is the current folder or holds it; give a "
                         "sub-folder for the results, e.g. out/run1")
    if final.is_dir() and not force:
        foreign = foreign_files(final)
        if foreign:
            more = f" and {len(foreign) - 1} more" if len(foreign) > 1 else ""
            raise ForeignFolderError(
                f"{option} {final}: holds files msds did not write ({foreign[0]}{more}; not "
                f"listed in its {MANIFEST}): nothing was touched; give a new or empty folder, "
                "or --force to set it aside (kept, renamed) and write a new one")
    check_writable(final, option)


def set_aside(folder: Path) -> Path:
    """Rename ``folder`` to ``<name>.before-<YYYYmmdd-HHMMSS>`` beside it (a number is
    added if that exists) and return the new path; nothing is deleted."""
    folder = Path(folder)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    target = folder.with_name(f"{folder.name}.before-{stamp}")
    n = 1
    while target.exists():
        n += 1
        target = folder.with_name(f"{folder.name}.before-{stamp}-{n}")
    os.replace(folder, target)
    return target


def write_manifest(folder: Path, command: str, *, complete: bool = True,
                   scenario_digest: str | None = None,
                   folders: tuple[str, ...] = ()) -> None:
    """Write ``folder``'s manifest, listing every file now in it (see module docstring).

    The manifest is written to a temporary file and renamed, so a reader sees the old
    manifest or the new one.
    """
    folder = Path(folder)
    manifest = {"written_by": "msds", "command": command,
                "scenario_digest": scenario_digest,
                "written_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                "complete": complete,
                "files": [f for f in _files(folder) if f != MANIFEST
                          and not _OWN_HIDDEN.match(f)],
                "folders": list(folders)}
    partial = folder / f".{MANIFEST}.partial-{os.getpid()}"
    try:
        partial.write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
        os.replace(partial, folder / MANIFEST)
    finally:
        partial.unlink(missing_ok=True)
