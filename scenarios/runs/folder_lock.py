"""One msds command at a time writes a results folder: an advisory lock beside it.

:class:`FolderLock` holds an exclusive ``flock`` on ``.<name>.msds-lock`` next to the
folder for as long as a command writes it. A second command asked to write the same
folder meanwhile is refused at once in one line naming the folder and the process that
holds it (:class:`FolderBusyError`); it never waits and never overwrites. The lock is a
kernel lock on an open file: it ends with the process, however it ends (``kill -9``
too), so a stale lock file never blocks a later command. On systems without ``fcntl``
(Windows) the folder is not locked.
"""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["FolderBusyError", "FolderLock"]


class FolderBusyError(ValueError):
    """Another msds command is writing the folder (one line; nothing was touched)."""


class FolderLock:
    """An exclusive lock on the results folder ``folder`` (a context manager).

    Parameters
    ----------
    folder : Path
        The folder the command writes (it need not exist; its parent must).
    option : str
        The option that named it, for the message (default ``--out``).
    """

    def __init__(self, folder: Path, option: str = "--out") -> None:
        self.folder = Path(folder)
        self.option = option
        self.path = self.folder.parent / f".{self.folder.name}.msds-lock"
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Take the lock, or raise :class:`FolderBusyError` at once.

        The lock file is opened, locked and then checked to be still the file at
        :attr:`path` (a command that released and removed it meanwhile would leave a
        lock on a file no one else sees); if it is not, the lock is taken again.
        """
        if fcntl is None or self._fd is not None:
            return self
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
                os.close(fd)
                raise FolderBusyError(
                    f"{self.option} {self.folder}: another msds command (pid {holder}) is "
                    "writing it now; wait for it to end or give another folder") from None
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        """Remove the lock file and release the lock (idempotent)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.release()
