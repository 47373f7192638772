"""A results folder that never mixes two runs: written aside, then put in place whole.

:class:`ResultsFolder` writes a run into a temporary sibling of the folder asked for
(``.<name>.partial-<pid>`` next to it) and, when the run has ended (finished,
stopped by a verdict or interrupted by a signal), replaces the folder in two renames:
the old folder (if any) is moved aside, the new one moved in, the old one deleted. A
reader of the folder sees the old run or the new run, never a mix. If the process
dies before that (``kill -9``), the old folder is untouched and the partial sibling
says what it is by its name; the next run into the same folder removes it.

**Only a folder msds wrote is replaced.** Every results folder carries
``msds-results.json`` (:data:`MANIFEST`: the command, when, and every file written). A
folder given as ``--out`` that is not empty is replaced only if its manifest lists every
file in it; anything else (a user's folder, a file added to a results folder) is refused
before anything is written or moved, with one line naming the folder and a file msds did
not write (:class:`ForeignFolderError`), unless ``force``.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

__all__ = ["MANIFEST", "ForeignFolderError", "ResultsFolder", "check_replaceable",
           "foreign_files"]

#: The manifest of a results folder: what wrote it and the files it holds.
MANIFEST = "msds-results.json"


class ForeignFolderError(ValueError):
    """An output folder holds files msds did not write (one line; nothing was touched)."""


def _files(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*")
                  if p.is_file() or p.is_symlink())


def foreign_files(folder: Path) -> list[str]:
    """The files of ``folder`` (relative, sorted) its manifest does not list: all of them
    if it has no readable manifest; [] for an empty folder."""
    present = _files(folder)
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
        listed = set(manifest["files"]) | {MANIFEST}
        if manifest.get("written_by") != "msds":
            listed = set()
    except (OSError, ValueError, KeyError, TypeError):
        listed = set()
    return [f for f in present if f not in listed]


def check_replaceable(final: Path, force: bool = False) -> None:
    """Refuse (:class:`ForeignFolderError`) an existing folder ``final`` that holds files
    msds did not write, unless ``force``; also a file at ``final``."""
    final = Path(final)
    if final.exists() and not final.is_dir():
        raise ValueError(f"--out {final}: is a file; expected a folder (it is created or "
                         "replaced whole)")
    if final.is_dir() and not force:
        foreign = foreign_files(final)
        if foreign:
            more = f" and {len(foreign) - 1} more" if len(foreign) > 1 else ""
            raise ForeignFolderError(
                f"--out {final}: holds files msds did not write ({foreign[0]}{more}; not "
                f"listed in its {MANIFEST}): nothing was touched; give a new or empty folder, "
                "or --force to replace it")


class ResultsFolder:
    """The folder ``final`` (created or replaced whole by :meth:`commit`).

    Raises
    ------
    ValueError
        One line if ``final`` is a file or its parent cannot be written.
    """

    def __init__(self, final: Path, command: str = "msds", force: bool = False) -> None:
        self.final = Path(final)
        self.command = command
        check_replaceable(self.final, force)
        parent = self.final.parent
        self.work = parent / f".{self.final.name}.partial-{os.getpid()}"
        for stale in parent.glob(f".{self.final.name}.partial-*") if parent.is_dir() else ():
            shutil.rmtree(stale, ignore_errors=True)
        try:
            self.work.mkdir(parents=True)
        except OSError as exc:
            raise ValueError(f"--out {self.final}: cannot write there: "
                             f"{exc.strerror or exc}") from None

    def commit(self) -> None:
        """Put the written run in place of ``final`` (see the module docstring), with its
        manifest."""
        manifest = {"written_by": "msds", "command": self.command,
                    "written_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                    "files": [f for f in _files(self.work) if f != MANIFEST]}
        (self.work / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n",
                                          encoding="utf-8")
        old = None
        if self.final.exists():
            old = self.final.parent / f".{self.final.name}.old-{os.getpid()}"
            shutil.rmtree(old, ignore_errors=True)
            os.replace(self.final, old)
        os.replace(self.work, self.final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    def discard(self) -> None:
        """Remove the partial run (the old folder stays)."""
        shutil.rmtree(self.work, ignore_errors=True)
