"""Validation of rotor positions and control currents handed to a force law.

A position is admissible when all inputs are finite and the rotor eccentricity
:math:`e = \\sqrt{x^2 + y^2}` is smaller than the nominal air gap g0 (at
``e >= g0`` the journal touches the stator bore). Messages name the input and
its value; the exception is :class:`~amb_nmcm.errors.OperatingPointError`, a
``ValueError``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from amb_nmcm.errors import OperatingPointError

__all__ = ["check_operating_point", "check_operating_points"]

_NAMES = ("x_m", "y_m", "i_x_a", "i_y_a")


def check_operating_point(x_m: float, y_m: float, i_x_a: float, i_y_a: float,
                          air_gap_m: float) -> tuple[float, float, float, float]:
    """Validate one operating point; return it as Python floats.

    Raises
    ------
    OperatingPointError
        For a non-numeric or non-finite input, or eccentricity >= ``air_gap_m``.
    """
    try:
        values = (float(x_m), float(y_m), float(i_x_a), float(i_y_a))
    except (TypeError, ValueError) as exc:
        raise OperatingPointError(
            f"inputs must be real numbers, got x_m={x_m!r}, y_m={y_m!r}, "
            f"i_x_a={i_x_a!r}, i_y_a={i_y_a!r}") from exc
    for name, value in zip(_NAMES, values, strict=True):
        if not math.isfinite(value):
            raise OperatingPointError(f"{name} must be finite, got {value!r}")
    eccentricity = math.hypot(values[0], values[1])
    if eccentricity >= air_gap_m:
        raise OperatingPointError(
            f"rotor eccentricity hypot(x_m={values[0]!r}, y_m={values[1]!r}) = "
            f"{eccentricity!r} m must be < air_gap_m = {air_gap_m!r} m")
    return values


def check_operating_points(x_m: ArrayLike, y_m: ArrayLike, i_x_a: ArrayLike, i_y_a: ArrayLike,
                           air_gap_m: float) -> tuple[NDArray[np.float64], ...]:
    """Broadcast and validate arrays of operating points.

    Returns
    -------
    tuple of ndarray
        ``(x, y, ix, iy)`` broadcast to a common shape, as new C-contiguous
        float64 arrays.
    """
    try:
        values = (x_m, y_m, i_x_a, i_y_a)
        arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in values))
    except (TypeError, ValueError) as exc:
        raise OperatingPointError(
            f"inputs must be real numbers broadcastable to one shape: {exc}") from exc
    out = tuple(np.array(a, dtype=float, order="C", copy=True) for a in arrays)
    for name, a in zip(_NAMES, out, strict=True):
        bad = ~np.isfinite(a)
        if bad.any():
            raise OperatingPointError(
                f"{name} must be finite, got {float(a[bad].flat[0])!r} at index "
                f"{tuple(int(k) for k in np.unravel_index(int(np.argmax(bad)), a.shape))}")
    eccentricity = np.hypot(out[0], out[1])
    over = eccentricity >= air_gap_m
    if over.any():
        k = int(np.argmax(over))
        raise OperatingPointError(
            f"rotor eccentricity hypot(x_m={float(out[0].flat[k])!r}, "
            f"y_m={float(out[1].flat[k])!r}) = {float(eccentricity.flat[k])!r} m "
            f"must be < air_gap_m = {air_gap_m!r} m")
    return out
