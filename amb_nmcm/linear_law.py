r"""The linearised bearing law of the paper (Eq. 3–4), same interface as the NMCM.

.. math::

    f_x = k_s x + k_i i_x, \qquad f_y = k_s y + k_i i_y,
    \qquad
    k_i = \frac{\mu_0 A_p N^2 I_b \cos\alpha}{g_0^2}, \qquad
    k_s = \frac{\mu_0 A_p N^2 I_b^2 \cos\alpha}{g_0^3} > 0 .

Sign convention: the paper writes :math:`k_x = -k_s` (Eq. 4), i.e. its
displacement stiffness is negative ("negative stiffness"); here the force is
written with :math:`+k_s x`, :math:`k_s > 0`, pulling the rotor toward the
displacement, which is the same physics. Eq. 4 takes the displacement ``x`` as
the change of each pole's gap, ignoring its projection ``x cos α`` on the pole
axis; the exact small-signal stiffness of the ideal magnet is ``k_s cos α``
(see :func:`amb_nmcm.force_law.linearize` and the tests).

The law ignores leakage, fringing, iron saturation and the clipping of coil
currents at 0 (Eq. 3 is linear in ``i`` for any ``i``). :meth:`evaluate`
reports the clipped coil currents and the ideal centred gap flux density
:math:`B_k = \mu_0 N I_k / (2 g_0)` for output, for comparison with the NMCM.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from amb_nmcm.force_interface import BearingEvaluation
from amb_nmcm.magnetic_circuit import operating_point_status
from amb_nmcm.operating_point import check_operating_point, check_operating_points
from amb_nmcm.parameters import MU_0, AMBParameters
from kernels.compiled_kernel import kernel

__all__ = ["LinearForceLaw", "linear_coefficients", "linear_outputs"]


def linear_coefficients(params: AMBParameters) -> tuple[float, float]:
    """Current and displacement stiffness of Eq. 4: (k_i in N/A, k_s in N/m, > 0)."""
    base = (MU_0 * params.pole_area_m2 * params.turns_per_pole_pair**2
            * math.cos(params.pole_half_angle_rad))
    g0, ib = params.air_gap_m, params.bias_current_a
    return base * ib / g0**2, base * ib**2 / g0**3


@kernel
def linear_outputs(values: NDArray[np.float64], inputs: NDArray[np.intp],
                   outputs: NDArray[np.intp], ks: float, ki: float, ib: float, scale: float,
                   gap: float) -> int:
    """:meth:`LinearForceLaw.state` and its affine law written into ``values[outputs]``
    (k_s N/m, k_i N/A, I_b A, B per A in T/A, g0 m); returns the operating-point
    status (0 = admissible)."""
    x, y, ix, iy = values[inputs[0]], values[inputs[1]], values[inputs[2]], values[inputs[3]]
    status = operating_point_status(x, y, ix, iy, gap)
    if status != 0:
        return status
    fx, fy = ks * x + ki * ix, ks * y + ki * iy
    i0, i1, i2, i3 = max(ib + ix, 0.0), max(ib - ix, 0.0), max(ib + iy, 0.0), max(ib - iy, 0.0)
    row = (fx, fy, i0, i1, i2, i3, scale * i0, scale * i1, scale * i2, scale * i3,
           fx - ks * x - ki * ix, fy - ks * y - ki * iy, ks, ks, ki, ki)
    for k in range(16):
        values[outputs[k]] = row[k]
    return 0


class LinearForceLaw:
    """Linearised law of Eq. 3–4; implements :class:`~amb_nmcm.ForceLaw`."""

    model = "linear"

    def __init__(self, params: AMBParameters) -> None:
        self.parameters = params
        self.current_stiffness_n_a, self.displacement_stiffness_n_m = linear_coefficients(params)
        self._gap_m = params.air_gap_m

    def __repr__(self) -> str:
        return (f"LinearForceLaw(k_i={self.current_stiffness_n_a:.6g} N/A, "
                f"k_s={self.displacement_stiffness_n_m:.6g} N/m)")

    def forces(self, x_m: float, y_m: float, i_x_a: float, i_y_a: float) -> tuple[float, float]:
        """Force (fx_n, fy_n) in N at one operating point."""
        x, y, ix, iy = check_operating_point(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        ks, ki = self.displacement_stiffness_n_m, self.current_stiffness_n_a
        return ks * x + ki * ix, ks * y + ki * iy

    def state(self, x_m: float, y_m: float, i_x_a: float, i_y_a: float) -> tuple[float, ...]:
        """Forces (N), clipped coil currents (A) and ideal centred gap flux densities (T)."""
        x, y, ix, iy = check_operating_point(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        ks, ki = self.displacement_stiffness_n_m, self.current_stiffness_n_a
        ib = self.parameters.bias_current_a
        scale = MU_0 * self.parameters.turns_per_pole_pair / (2.0 * self._gap_m)
        i0, i1, i2, i3 = max(ib + ix, 0.0), max(ib - ix, 0.0), max(ib + iy, 0.0), max(ib - iy, 0.0)
        return (ks * x + ki * ix, ks * y + ki * iy, i0, i1, i2, i3,
                scale * i0, scale * i1, scale * i2, scale * i3)

    def kernel_constants(self) -> tuple[float, float, float, float, float]:
        """(k_s, k_i, I_b, flux density per coil current, g0): :func:`linear_outputs`'s."""
        scale = MU_0 * self.parameters.turns_per_pole_pair / (2.0 * self._gap_m)
        return (self.displacement_stiffness_n_m, self.current_stiffness_n_a,
                self.parameters.bias_current_a, scale, self._gap_m)

    def outputs_into(self, values: NDArray[np.float64], inputs: NDArray[np.intp],
                     outputs: NDArray[np.intp], tangent_cache: NDArray[np.float64],
                     tolerance_m: float = 0.0, tolerance_a: float = 0.0) -> None:
        """Compiled :meth:`state` and the affine law, in place (see the protocol)."""
        status = linear_outputs(values, inputs, outputs, *self.kernel_constants())
        if status != 0:  # the message of the Python check
            check_operating_point(*(values[k] for k in inputs), self._gap_m)

    def tangent(self, x_m: float, y_m: float, i_x_a: float, i_y_a: float
                ) -> tuple[float, float, float, float]:
        """dfx/dx, dfy/dy (N/m), dfx/di_x, dfy/di_y (N/A): k_s, k_s, k_i, k_i."""
        check_operating_point(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        ks, ki = self.displacement_stiffness_n_m, self.current_stiffness_n_a
        return ks, ks, ki, ki

    def forces_many(self, x_m: ArrayLike, y_m: ArrayLike, i_x_a: ArrayLike,
                    i_y_a: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Forces over broadcast arrays."""
        x, y, ix, iy = check_operating_points(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        ks, ki = self.displacement_stiffness_n_m, self.current_stiffness_n_a
        return ks * x + ki * ix, ks * y + ki * iy

    def evaluate(self, x_m: ArrayLike, y_m: ArrayLike, i_x_a: ArrayLike,
                 i_y_a: ArrayLike) -> BearingEvaluation:
        """Forces, clipped coil currents (A) and ideal centred gap flux densities (T)."""
        x, y, ix, iy = check_operating_points(x_m, y_m, i_x_a, i_y_a, self._gap_m)
        ks, ki = self.displacement_stiffness_n_m, self.current_stiffness_n_a
        ib = self.parameters.bias_current_a
        currents = np.maximum(np.stack([ib + ix, ib - ix, ib + iy, ib - iy], axis=-1), 0.0)
        flux_density = MU_0 * self.parameters.turns_per_pole_pair * currents / (2.0 * self._gap_m)
        return BearingEvaluation(ks * x + ki * ix, ks * y + ki * iy, currents, flux_density)
