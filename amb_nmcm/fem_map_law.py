r"""The FEM force-map law (``model = "fem-map"``): forces interpolated from the FEM table.

Per axis, the force is a bicubic interpolating spline (scipy
:class:`~scipy.interpolate.RectBivariateSpline`, ``s = 0``: exact at the table points)
of the 2-D FEM force over the displacement along the axis and the axis' control current,
from the cached table :mod:`amb_nmcm.fem.force_table` (regenerate: ``msds fem table``):

.. math::

    f_x = F(x, i_x), \qquad f_y = F(y, i_y),

the same F on both axes (the bearing is symmetric under a quarter turn, which swaps the
axes and flips every pole's polarity, leaving the forces unchanged). **Cross-axis coupling
is neglected**: F is tabulated with the rotor on the axis and the other current 0, so the
effect of y on f_x (the x pairs' gaps change with y sin θ) and of i_y on f_x (shared yoke
and rotor iron) are left out; both vanish at the centre. The force is the 2-D FEM's times
the stack length: the 3-D end effects are not in the map (see
``docs/guide/fem-check.md``).

The face flux densities reported are the FEM's mean over each pair's two pole faces:
pair +x is B(x, i_x) and pair −x, by the bearing's mirror symmetry, B(−x, −i_x).
Outside the table (|x| > 0.6 g0 or |i| > 3 A for the shipped one) the law raises
:class:`~amb_nmcm.errors.OperatingPointError` rather than extrapolate.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from amb_nmcm.errors import OperatingPointError
from amb_nmcm.fem.force_table import FEMForceTable, read_force_table, require_same_bearing
from amb_nmcm.fem_map_kernel import fem_map_outputs
from amb_nmcm.force_interface import BearingEvaluation
from amb_nmcm.operating_point import check_operating_point, check_operating_points
from amb_nmcm.parameters import AMBParameters

__all__ = ["FEMMapForceLaw"]


class FEMMapForceLaw:
    """FEM force-map law; implements :class:`~amb_nmcm.ForceLaw`.

    Parameters
    ----------
    params : AMBParameters
        Bearing parameters; the FEM values (:func:`~amb_nmcm.fem.force_table.fem_inputs`)
        must be those the table was computed for.
    table : FEMForceTable, optional
        Default: the table shipped with the package.

    Raises
    ------
    ParameterError
        If the table belongs to other bearing data.
    """

    model = "fem-map"

    def __init__(self, params: AMBParameters, table: FEMForceTable | None = None) -> None:
        table = read_force_table() if table is None else table
        require_same_bearing(table, params, "fem-map")
        self.parameters = params
        self.table = table
        self._gap_m = params.air_gap_m
        x = table.displacement_ratio * params.air_gap_m
        i = table.control_current_a
        # imported here: scipy.interpolate costs 0.5-1 s to import, which every
        # AMB FMU would pay at its start, whatever its force law
        from scipy.interpolate import RectBivariateSpline

        self._force = RectBivariateSpline(x, i, table.force_x_n, kx=3, ky=3, s=0)
        self._flux = RectBivariateSpline(x, i, table.flux_density_t[:, :, 0], kx=3, ky=3, s=0)
        self._x_max = float(min(-x[0], x[-1]))
        self._i_max = float(min(-i[0], i[-1]))
        self._kernel_arrays: tuple | None = None

    def kernel_arrays(self) -> tuple:
        """The arguments of :func:`amb_nmcm.fem_map_kernel.fem_map_outputs` after the
        inputs and outputs: the splines' knots and coefficients (x in m, i in A), the
        table's range (m, A), the bias current (A), the air gap (m) and a scratch array."""
        tx, ty, force_c = self._force.tck
        flux_tx, flux_ty, flux_c = self._flux.tck
        if not (np.array_equal(tx, flux_tx) and np.array_equal(ty, flux_ty)):
            raise ValueError("fem-map: the force and flux splines have different knots")
        return (np.ascontiguousarray(tx), np.ascontiguousarray(ty),
                np.ascontiguousarray(force_c), np.ascontiguousarray(flux_c), self._x_max,
                self._i_max, float(self.parameters.bias_current_a), self._gap_m, np.zeros(15))

    def __repr__(self) -> str:
        return (f"FEMMapForceLaw(|x| <= {self._x_max:.4g} m, |i| <= {self._i_max:.4g} A, "
                f"{self.table.force_x_n.shape} points)")

    def _check_range(self, d: NDArray[np.float64], i: NDArray[np.float64]) -> None:
        if np.any(np.abs(d) > self._x_max * (1 + 1e-12)):
            raise OperatingPointError(
                f"fem-map: displacement {float(np.max(np.abs(d)))!r} m is outside the FEM "
                f"table (|x|, |y| <= {self._x_max!r} m)")
        if np.any(np.abs(i) > self._i_max * (1 + 1e-12)):
            raise OperatingPointError(
                f"fem-map: control current {float(np.max(np.abs(i)))!r} A is outside the FEM "
                f"table (|i_x|, |i_y| <= {self._i_max!r} A)")

    def _axis(self, d: ArrayLike, i: ArrayLike, dx: int = 0, di: int = 0) -> NDArray[np.float64]:
        d, i = np.broadcast_arrays(np.asarray(d, dtype=float), np.asarray(i, dtype=float))
        self._check_range(d, i)
        return self._force.ev(d, i, dx=dx, dy=di)

    def _coil_currents(self, ix: ArrayLike, iy: ArrayLike) -> NDArray[np.float64]:
        ib = self.parameters.bias_current_a
        ix, iy = np.asarray(ix, dtype=float), np.asarray(iy, dtype=float)
        return np.maximum(np.stack(np.broadcast_arrays(ib + ix, ib - ix, ib + iy, ib - iy),
                                   axis=-1), 0.0)

    def _flux_density(self, x, y, ix, iy) -> NDArray[np.float64]:
        x, y, ix, iy = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, ix, iy)))
        ev = self._flux.ev
        return np.stack([ev(x, ix), ev(-x, -ix), ev(y, iy), ev(-y, -iy)], axis=-1)

    def forces(self, x_m: float, y_m: float, i_x_a: float, i_y_a: float) -> tuple[float, float]:
        """Force (fx_n, fy_n) in N at one operating point (m, A)."""
        x, y, ix, iy = check_operating_point(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        return float(self._axis(x, ix)), float(self._axis(y, iy))

    def state(self, x_m: float, y_m: float, i_x_a: float, i_y_a: float) -> tuple[float, ...]:
        """Forces (N), coil currents (A) and pair face flux densities (T) at one point."""
        fx, fy = self.forces(x_m, y_m, i_x_a, i_y_a)
        coils = self._coil_currents(i_x_a, i_y_a)
        flux = self._flux_density(x_m, y_m, i_x_a, i_y_a)
        return (fx, fy, *(float(c) for c in coils), *(float(b) for b in flux))

    def outputs_into(self, values: NDArray[np.float64], inputs: NDArray[np.intp],
                     outputs: NDArray[np.intp], tangent_cache: NDArray[np.float64],
                     tolerance_m: float = 0.0, tolerance_a: float = 0.0) -> None:
        """:meth:`state` and the affine law written into ``values[outputs]``, compiled
        (:func:`amb_nmcm.fem_map_kernel.fem_map_outputs`, the splines' own B-spline sums;
        the tangent is taken at every call, so ``tangent_cache`` and the tolerances are
        not used). Raises :class:`~amb_nmcm.errors.OperatingPointError` outside the gap
        or the table."""
        if self._kernel_arrays is None:
            self._kernel_arrays = self.kernel_arrays()
        status = fem_map_outputs(values, inputs, outputs, *self._kernel_arrays)
        if status != 0:  # the messages of the Python checks
            x, y, ix, iy = check_operating_point(*(float(values[k]) for k in inputs),
                                                 self._gap_m)
            self._check_range(np.array([x, y]), np.array([ix, iy]))

    def tangent(self, x_m: float, y_m: float, i_x_a: float, i_y_a: float
                ) -> tuple[float, float, float, float]:
        """dfx/dx, dfy/dy (N/m), dfx/di_x, dfy/di_y (N/A): the spline's derivatives."""
        x, y, ix, iy = check_operating_point(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        return (float(self._axis(x, ix, dx=1)), float(self._axis(y, iy, dx=1)),
                float(self._axis(x, ix, di=1)), float(self._axis(y, iy, di=1)))

    def forces_many(self, x_m: ArrayLike, y_m: ArrayLike, i_x_a: ArrayLike,
                    i_y_a: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Forces over broadcast arrays."""
        x, y, ix, iy = check_operating_points(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        return self._axis(x, ix), self._axis(y, iy)

    def evaluate(self, x_m: ArrayLike, y_m: ArrayLike, i_x_a: ArrayLike,
                 i_y_a: ArrayLike) -> BearingEvaluation:
        """Forces, clipped coil currents (A) and pair face flux densities (T)."""
        x, y, ix, iy = check_operating_points(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        fx, fy = self._axis(x, ix), self._axis(y, iy)
        return BearingEvaluation(fx, fy, self._coil_currents(ix, iy),
                                 self._flux_density(x, y, ix, iy))
