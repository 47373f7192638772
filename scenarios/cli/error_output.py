"""How ``msds`` reports an error: one line for people, or with ``--debug`` its cause.

:func:`report_error` prints the line, or the error's whole traceback chain (``raise ...
from`` keeps the cause, down to the unit's or the library's own code);
:func:`debug_logging` sends the project's DEBUG log records to stderr for the command
(a run that ends on a unit's error logs that error there, with its traceback).
"""

from __future__ import annotations

import contextlib
import logging
import sys
import traceback
from collections.abc import Iterator

__all__ = ["debug_logging", "report_error"]


def report_error(line: str, exc: BaseException, debug: bool) -> None:
    """The error's one line on stderr, or with ``--debug`` its whole traceback chain.

    Parameters
    ----------
    line : str
        The line for people (``msds: error: ...``).
    exc : BaseException
        The error; its ``__cause__`` / ``__context__`` chain is printed with it.
    debug : bool
        ``msds --debug``.
    """
    if debug:
        traceback.print_exception(exc, file=sys.stderr)
    else:
        print(line, file=sys.stderr)


@contextlib.contextmanager
def debug_logging(debug: bool) -> Iterator[None]:
    """With ``--debug``, the project's DEBUG log records (a unit's error that ends a run,
    with its traceback) go to stderr for the command; nothing otherwise.

    Parameters
    ----------
    debug : bool
        ``msds --debug``; the loggers ``scenarios`` and ``fmus`` are restored after it.
    """
    if not debug:
        yield
        return
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("msds debug: %(name)s: %(message)s"))
    loggers = [logging.getLogger(name) for name in ("scenarios", "fmus")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.addHandler(handler)
        logger.setLevel(logging.DEBUG)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.removeHandler(handler)
            logger.setLevel(level)
