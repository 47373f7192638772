"""Fewer points for a figure's trace, its peaks kept: min/max decimation.

A figure of a long record (a 135 s run at 10 kHz is 1.35 million samples per channel)
cannot show more than a few thousand pixel columns, and drawing every sample costs the
renderer seconds and memory for nothing. :func:`minmax_decimate` splits a trace into
consecutive buckets of samples, one or two per pixel column, and keeps the smallest
and the largest sample of each, in time order: the drawn envelope is that of the
record, and the trace's minimum and maximum are exact (they are samples kept).
:func:`tail` keeps the last samples of a parametric curve (an orbit, a force-current
trajectory), which min/max in time would not keep the shape of.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FIGURE_POINTS", "PARAMETRIC_POINTS", "minmax_decimate", "tail"]

#: Points a time trace is drawn with at most (two per bucket; ~2 buckets per pixel column
#: of a 9 in figure at 120 dpi).
FIGURE_POINTS = 4000
#: Samples a parametric curve (orbit, (i, f) trajectory) is drawn with at most: the last
#: ones (2 s at 10 kHz, several beat periods of f_o - f_i at the paper's speeds).
PARAMETRIC_POINTS = 20000


def minmax_decimate(x: np.ndarray, y: np.ndarray, max_points: int | None = FIGURE_POINTS
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The samples of ``y(x)`` to draw: the minimum and maximum of each bucket.

    Parameters
    ----------
    x, y : ndarray (n,)
        Abscissa (e.g. t in s) and ordinate of the trace.
    max_points : int or None
        At most this many points are returned (>= 4); None or n <= max_points returns
        the trace as it is.

    Returns
    -------
    x, y : ndarray
        The kept samples in their original order (views when nothing was dropped); the
        first and last samples are kept, and ``y``'s minimum and maximum equal those of
        the input exactly (NaN included: a NaN sample is kept as a bucket's extreme).
    """
    x, y = np.asarray(x), np.asarray(y)
    n = y.size
    if x.shape != y.shape or y.ndim != 1:
        raise ValueError(f"x and y must be 1-D of one length, got {x.shape} and {y.shape}")
    if max_points is None or n <= max_points:
        return x, y
    if max_points < 4:
        raise ValueError(f"max_points must be >= 4, got {max_points!r}")
    buckets = (max_points - 2) // 2
    size = -(-n // buckets)
    rows = -(-n // size)
    padded = np.empty(rows * size, dtype=y.dtype)
    padded[:n] = y
    padded[n:] = y[-1]  # the padding repeats the last sample: clipped to it below
    blocks = padded.reshape(rows, size)
    base = np.arange(rows) * size
    keep = np.concatenate([[0, n - 1], base + blocks.argmin(axis=1),
                           base + blocks.argmax(axis=1)])
    keep = np.unique(np.minimum(keep, n - 1))
    return x[keep], y[keep]


def tail(n: int, max_points: int | None = PARAMETRIC_POINTS) -> slice:
    """The last ``max_points`` of ``n`` samples (all of them for None)."""
    if max_points is None or n <= max_points:
        return slice(0, n)
    return slice(n - max_points, n)
