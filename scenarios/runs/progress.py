"""A progress bar for long runs (tqdm on stderr), or nothing when not wanted."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["ProgressBar", "progress_bar"]


class ProgressBar:
    """Wraps a tqdm bar; :meth:`update_to` sets the count done (None = silent)."""

    def __init__(self, bar: object | None) -> None:
        self._bar = bar

    def update_to(self, done: int) -> None:
        """Set the number of items done."""
        if self._bar is not None:
            self._bar.update(done - self._bar.n)


@contextmanager
def progress_bar(total: int | None, label: str, enabled: bool = True, unit: str = "step",
                 initial: int = 0) -> Iterator[ProgressBar]:
    """A bar with done/total, rate and ETA on stderr; silent when ``enabled`` is False.

    ``initial`` items are done already (a resumed sweep): they count in done/total but not
    in the rate and ETA.
    """
    if not enabled:
        yield ProgressBar(None)
        return
    from tqdm import tqdm

    bar = tqdm(total=total, desc=label, unit=unit, unit_scale=unit == "step", leave=True,
               mininterval=0.5, dynamic_ncols=True, initial=initial)
    try:
        yield ProgressBar(bar)
    finally:
        bar.close()
