"""Results folders that never mix two runs, never hold a user's files, never lie.

Two kinds, both locked for the command's duration (:class:`~scenarios.runs.folder_lock.FolderLock`:
a second command into the same folder is refused) and both carrying the manifest of
:mod:`scenarios.runs.results_manifest` (only a folder msds wrote is written again):

- :class:`ResultsFolder` (``msds run``, ``msds sensitivity``): the run is written into a
  temporary sibling ``.<name>.partial-<pid>`` and, when it has ended (finished, stopped
  by a verdict or interrupted by a signal), replaces the folder in two renames: the old
  folder (if any) is moved aside, the new one moved in, the old one deleted. A reader
  sees the old run or the new run, never a mix. If the process dies before that
  (``kill -9``), the old folder is untouched and the partial sibling says what it is by
  its name; the next run into the same folder removes it. A write that fails (disk
  full, read-only file system) discards the partial run: the old folder stays as it was
  (:class:`ResultsWriteError`).
- :class:`OpenResultsFolder` (``msds sweep``, ``paper``, ``fem``, ``physics``): written
  into in place, file by file (a sweep resumes from its ``points/``); its manifest says
  ``complete: false`` until the command has ended.

With ``force`` a folder holding files msds did not write is not deleted: it is renamed
aside (:func:`~scenarios.runs.results_manifest.set_aside`), and :attr:`set_aside` says
where.
"""

from __future__ import annotations

import errno
import os
import shutil
from pathlib import Path
from types import TracebackType

from scenarios.runs.folder_lock import FolderLock
from scenarios.runs.results_manifest import (
    MANIFEST,
    ForeignFolderError,
    check_replaceable,
    foreign_files,
    set_aside,
    write_manifest,
)

__all__ = ["MANIFEST", "WRITE_ERRNOS", "ForeignFolderError", "OpenResultsFolder",
           "ResultsFolder", "ResultsWriteError", "check_replaceable", "foreign_files",
           "set_aside_note", "write_failure"]

#: The errors of a write the user can fix by freeing space or choosing another target.
WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EFBIG})


def set_aside_note(folder: Path, aside: Path | None) -> str | None:
    """The line saying where ``--force`` kept a folder that held foreign files."""
    if aside is None:
        return None
    return (f"--force: the earlier {folder} (with files msds did not write) was kept as "
            f"{aside}")


class ResultsWriteError(ValueError):
    """Results could not be written (disk full, read-only): one line; nothing earlier lost."""


def write_failure(folder: Path, exc: OSError, kept: str) -> ResultsWriteError:
    """The one-line error of a failed write into ``folder``; ``kept`` says what stayed."""
    where = f" ({exc.filename})" if exc.filename else ""
    return ResultsWriteError(f"--out {folder}: cannot write the results: "
                             f"{exc.strerror or exc}{where}; {kept}")


class ResultsFolder:
    """The folder ``final``, created or replaced whole by :meth:`commit`.

    Parameters
    ----------
    final : Path
        The folder asked for (``--out``).
    command : str
        The command line recorded in the manifest.
    force : bool
        Write even if ``final`` holds files msds did not write; they are set aside.
    scenario_digest : str, optional
        Recorded in the manifest.

    Raises
    ------
    ValueError
        One line: ``final`` is busy (another command), foreign (unless ``force``), a
        file, the current folder, or cannot be written.
    """

    def __init__(self, final: Path, command: str = "msds", force: bool = False,
                 scenario_digest: str | None = None) -> None:
        self.final = Path(final)
        self.command = command
        self.scenario_digest = scenario_digest
        self.set_aside: Path | None = None
        check_replaceable(self.final, force)
        self._lock = FolderLock(self.final).acquire()
        try:
            self._foreign = force and bool(foreign_files(self.final))
            parent = self.final.parent
            self.work = parent / f".{self.final.name}.partial-{os.getpid()}"
            for stale in parent.glob(f".{self.final.name}.partial-*"):
                shutil.rmtree(stale, ignore_errors=True)  # ours; their writer is gone
            try:
                self.work.mkdir(parents=True)
            except OSError as exc:
                raise ValueError(f"--out {self.final}: cannot write there: "
                                 f"{exc.strerror or exc}") from None
        except BaseException:
            self._lock.release()
            raise

    def commit(self) -> None:
        """Put the written run in place of ``final`` (see the module docstring), with its
        manifest; a folder that held foreign files is set aside, not deleted.

        Raises
        ------
        ResultsWriteError
            The manifest could not be written; the partial run is discarded.
        """
        try:
            try:
                write_manifest(self.work, self.command, scenario_digest=self.scenario_digest)
            except OSError as exc:
                if exc.errno not in WRITE_ERRNOS:
                    raise
                shutil.rmtree(self.work, ignore_errors=True)
                raise write_failure(self.final, exc, "nothing was replaced") from exc
            old = None
            if self.final.exists() and self._foreign:
                self.set_aside = set_aside(self.final)
            elif self.final.exists():
                old = self.final.parent / f".{self.final.name}.old-{os.getpid()}"
                shutil.rmtree(old, ignore_errors=True)
                os.replace(self.final, old)
            os.replace(self.work, self.final)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        finally:
            self._lock.release()

    def discard(self) -> None:
        """Remove the partial run (the old folder stays)."""
        try:
            shutil.rmtree(self.work, ignore_errors=True)
        finally:
            self._lock.release()


class OpenResultsFolder:
    """The folder ``folder``, written into in place for one command (a context manager).

    On entry: refused as :class:`ResultsFolder` is (busy, foreign unless ``force``,
    not writable); with ``force`` a foreign folder is set aside and a new one begun;
    the folder is created and its manifest written with ``complete: false``. On exit
    (however the command ended) the manifest lists every file now in it; ``complete``
    is true only if the block ended without an exception.

    Parameters
    ----------
    folder : Path
        The folder (``--out``).
    command : str
        The command line recorded in the manifest.
    force : bool
        Set a folder holding files msds did not write aside instead of refusing it.
    folders : tuple of str
        Sub-folders written file by file whose content is msds's (``("points",)``).
    scenario_digest : str, optional
        Recorded in the manifest.
    """

    def __init__(self, folder: Path, command: str, force: bool = False,
                 folders: tuple[str, ...] = (), scenario_digest: str | None = None) -> None:
        self.folder = Path(folder)
        self.command = command
        self.force = force
        self.folders = folders
        self.scenario_digest = scenario_digest
        self.set_aside: Path | None = None
        self._lock = FolderLock(self.folder)

    def __enter__(self) -> OpenResultsFolder:
        check_replaceable(self.folder, self.force)
        self._lock.acquire()
        try:
            if self.force and foreign_files(self.folder):
                self.set_aside = set_aside(self.folder)
            self.folder.mkdir(parents=True, exist_ok=True)
            self._write(complete=False)
        except BaseException:
            self._lock.release()
            raise
        return self

    def _write(self, complete: bool) -> None:
        write_manifest(self.folder, self.command, complete=complete, folders=self.folders,
                       scenario_digest=self.scenario_digest)

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        try:
            self._write(complete=exc_type is None)
        except OSError as failure:
            if exc is None and failure.errno in WRITE_ERRNOS:
                raise write_failure(self.folder, failure,
                                    "the files written before are kept") from failure
            if exc is None:
                raise
            # else the block's own exception is the one to report
        finally:
            self._lock.release()
        if isinstance(exc, OSError) and exc.errno in WRITE_ERRNOS:
            raise write_failure(self.folder, exc, "the files written before are kept") \
                from exc
