"""Percentiles of measured durations (step latencies, round trips), in microseconds."""

from __future__ import annotations

import numpy as np

__all__ = ["percentiles_us"]


def percentiles_us(values_ns: np.ndarray, quantiles: dict[str, float]
                   ) -> dict[str, float | None]:
    """Named quantiles of durations.

    Parameters
    ----------
    values_ns : ndarray
        Durations (ns), any integer or float dtype.
    quantiles : dict of str to float
        Name -> quantile in 0 ... 1 (``{"median": 0.5, "max": 1.0}``).

    Returns
    -------
    dict
        Name -> the quantile (µs, linear interpolation); None for every name when
        ``values_ns`` is empty.
    """
    if values_ns.size == 0:
        return dict.fromkeys(quantiles)
    found = np.quantile(values_ns, list(quantiles.values()))
    return {name: float(v) / 1e3 for name, v in zip(quantiles, found, strict=True)}
