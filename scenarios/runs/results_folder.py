"""A results folder that never mixes two runs: written aside, then put in place whole.

:class:`ResultsFolder` writes a run into a temporary sibling of the folder asked for
(``.<name>.partial-<pid>`` next to it) and, when the run has ended (finished,
stopped by a verdict or interrupted by a signal), replaces the folder in two renames:
the old folder (if any) is moved aside, the new one moved in, the old one deleted. A
reader of the folder sees the old run or the new run, never a mix. If the process
dies before that (``kill -9``), the old folder is untouched and the partial sibling
says what it is by its name; the next run into the same folder removes it.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

__all__ = ["ResultsFolder"]


class ResultsFolder:
    """The folder ``final`` (created or replaced whole by :meth:`commit`).

    Raises
    ------
    ValueError
        One line if ``final`` is a file or its parent cannot be written.
    """

    def __init__(self, final: Path) -> None:
        self.final = Path(final)
        if self.final.exists() and not self.final.is_dir():
            raise ValueError(f"--out {self.final}: is a file; expected a folder (it is "
                             "created or replaced whole)")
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
        """Put the written run in place of ``final`` (see the module docstring)."""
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
