"""``msds build``: argument parsing, the lines it prints, and how a signal stops it.

``msds build [--force] [--dest DIR] [--standalone]``
    Build the DualRotor, AMB and Controller FMUs into ``build/fmus`` (``msds run`` does
    this itself when a source or the model data changed); ``--standalone``: the
    compiled FMUs of :mod:`fmus.standalone.build` into ``build/fmus-standalone``.

SIGTERM or SIGINT during a build raises :class:`BuildStopped` in the main thread: the
running child process is killed and reaped, the build's temporary folder removed
(:mod:`fmus.build_scratch`), and the command prints one line and exits with 128 + the
signal number (143, 130). The FMUs' manifest is written only when every FMU is built,
so the next build builds again.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["BuildStopped", "add_parser", "build_command", "stopping_on_signals"]


class BuildStopped(KeyboardInterrupt):
    """SIGTERM or SIGINT arrived during a build; ``signum`` is the signal."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


@contextmanager
def stopping_on_signals() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`BuildStopped` (once; later ones are ignored, so
    the clean-up runs to its end) in the block; the handlers are restored after it.
    Outside the main thread the block runs with the handlers as they are."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    raised = []

    def stop(signum: int, _frame: Any) -> None:
        if not raised:
            raised.append(signum)
            raise BuildStopped(signum)

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def add_parser(sub: Any) -> None:
    """The ``build`` sub-command.

    Parameters
    ----------
    sub : argparse subparsers
        ``msds``'s sub-commands.
    """
    build = sub.add_parser("build", help="build the FMUs into build/fmus")
    build.add_argument("--force", action="store_true",
                       help="rebuild even if up to date (default: off)")
    build.add_argument("--dest", type=Path,
                       help="output folder (default: build/fmus, with --standalone "
                            "build/fmus-standalone)")
    build.add_argument("--standalone", action="store_true",
                       help="the standalone FMUs: compiled, no Python at run time, binaries "
                       "for linux64 and win64; needs gcc, mingw-w64 for win64 "
                       "(default: off, the pythonfmu FMUs)")


def _build_standalone(args: argparse.Namespace) -> None:
    from fmus.standalone.build import build_standalone_fmus, built_platforms

    paths = build_standalone_fmus(args.dest, force=args.force)
    platforms = built_platforms(next(iter(paths.values())).parent)
    for name, path in paths.items():
        print(f"{name}: {path} ({', '.join(platforms.get(name, []))}; no Python needed)")


def _build(args: argparse.Namespace) -> None:
    from fmus.build import EXAMPLE_FMU, SIGNALS_FMU, build_fmus

    paths = build_fmus(args.dest, force=args.force)
    for name, path in paths.items():
        print(f"{name}: {path}")
    example = next(iter(paths.values())).with_name(EXAMPLE_FMU)
    print(f"{example.stem}: {example} (the example vendor controller, C)")
    signals = example.with_name(SIGNALS_FMU)
    print(f"{signals.stem}: {signals} (the operation signals of an exported SSP, C)")


def build_command(args: argparse.Namespace) -> int:
    """``msds build``; 0, or 128 + the signal number when a signal stopped it.

    Parameters
    ----------
    args : argparse.Namespace
        ``force``, ``dest``, ``standalone`` (:func:`add_parser`).
    """
    t0 = time.perf_counter()
    try:
        with stopping_on_signals():
            (_build_standalone if args.standalone else _build)(args)
    except BuildStopped as stop:
        print(f"msds build: stopped by {signal.Signals(stop.signum).name}; the build is "
              "not complete (the next msds build does it again), its child processes ended "
              "and its temporary files removed", file=sys.stderr, flush=True)
        return 128 + stop.signum
    print(f"({time.perf_counter() - t0:.1f} s)")
    return 0
