"""The interface every bearing force law offers, and its rich result.

A force law maps the rotor displacement at the bearing ``(x_m, y_m)`` (m, from
the bearing centre) and the control currents ``(i_x_a, i_y_a)`` (A) to the
force on the rotor ``(fx_n, fy_n)`` (N). Positive force points along +x/+y.
Coil currents of the pairs +x, −x, +y, −y are ``max(0, I_b ± i)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from amb_nmcm.parameters import AMBParameters

__all__ = ["BearingEvaluation", "ForceLaw"]


@dataclass(frozen=True)
class BearingEvaluation:
    """Force and magnetic state of a bearing at one or many operating points.

    For scalar inputs the forces are 0-d arrays and the per-pair fields have
    shape (4,); for inputs of shape S they have shapes S and S + (4,).

    Attributes
    ----------
    force_x_n, force_y_n : ndarray
        Force on the rotor (N).
    coil_currents_a : ndarray
        Coil currents of the pole pairs +x, −x, +y, −y (A), clipped at 0.
    gap_flux_density_t : ndarray
        Gap flux density under the pole faces of each pair (T), the mean over
        the pair's two poles of μ0·F_g/g (main flux tube).
    """

    force_x_n: NDArray[np.float64]
    force_y_n: NDArray[np.float64]
    coil_currents_a: NDArray[np.float64]
    gap_flux_density_t: NDArray[np.float64]


@runtime_checkable
class ForceLaw(Protocol):
    """A bearing force law (NMCM or linearised), see module docstring."""

    model: str
    parameters: AMBParameters

    def forces(self, x_m: float, y_m: float, i_x_a: float,
               i_y_a: float) -> tuple[float, float]:
        """Fast scalar path: (fx_n, fy_n)."""
        ...

    def state(self, x_m: float, y_m: float, i_x_a: float, i_y_a: float) -> tuple[float, ...]:
        """Fast scalar path of :meth:`evaluate`: ``(fx_n, fy_n, i_xp, i_xn, i_yp, i_yn,
        b_xp, b_xn, b_yp, b_yn)``, coil currents (A) and gap flux densities (T) of the
        pairs +x, −x, +y, −y."""
        ...

    def outputs_into(self, values: NDArray[np.float64], inputs: NDArray[np.intp],
                     outputs: NDArray[np.intp], tangent_cache: NDArray[np.float64],
                     tolerance_m: float = 0.0, tolerance_a: float = 0.0) -> None:
        """Compiled hot path of a co-simulation unit, in place, no allocation.

        Reads ``x, y, i_x, i_y = values[inputs]`` (4 indices) and writes 16 values to
        ``values[outputs]``: :meth:`state` (10) and the affine law of
        :func:`~amb_nmcm.force_law.local_affine_law` (6). The tangent is taken again
        only when the point moved more than ``tolerance_m`` (m) or ``tolerance_a`` (A)
        from where ``tangent_cache`` (``circuit_tangent.TANGENT_CACHE_SIZE`` values,
        flag 0 = empty, updated in place) last took it (0, 0 = every call). Raises
        :class:`~amb_nmcm.errors.OperatingPointError` like :meth:`state`."""
        ...

    def tangent(self, x_m: float, y_m: float, i_x_a: float, i_y_a: float
                ) -> tuple[float, float, float, float]:
        """Diagonal of the law's Jacobian at one point: dfx/dx, dfy/dy (N/m), dfx/di_x,
        dfy/di_y (N/A). (dfx/di_y = dfy/di_x = 0: each axis' pairs carry their own
        current; dfx/dy is zero at the centre by symmetry and not reported.)"""
        ...

    def forces_many(self, x_m: ArrayLike, y_m: ArrayLike, i_x_a: ArrayLike,
                    i_y_a: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Vectorised path with numpy broadcasting: (fx_n, fy_n) arrays."""
        ...

    def evaluate(self, x_m: ArrayLike, y_m: ArrayLike, i_x_a: ArrayLike,
                 i_y_a: ArrayLike) -> BearingEvaluation:
        """Forces plus coil currents and gap flux densities."""
        ...
