r"""The FEM force-map law (:mod:`amb_nmcm.fem_map_law`) as one compiled call.

:func:`fem_map_outputs` evaluates the law's two bicubic interpolating splines (force and
face flux density over the displacement along an axis and that axis' control current)
from their B-spline representation, the knots :math:`t_x, t_y` and coefficients
:math:`c` of scipy's :class:`~scipy.interpolate.RectBivariateSpline` (``tck``):

.. math::

    s(x, i) = \sum_{p, q} c_{p q}\, B_p(x)\, B_q(i), \qquad
    \partial_x s = \sum_{p, q} c_{p q}\, B_p'(x)\, B_q(i),

with the cubic B-splines :math:`B` of de Boor's recursion (four non-zero at a point). The
outputs are those of :meth:`~amb_nmcm.fem_map_law.FEMMapForceLaw.outputs_into`: forces,
coil currents and pair flux densities, then the affine law (the spline's own derivatives).
The same sums as FITPACK's ``bispev``/``parder`` in another order: equal to round-off
(tests: 1e-12 of the range).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from amb_nmcm.magnetic_circuit import operating_point_status
from kernels.compiled_kernel import kernel

__all__ = ["OUTSIDE_TABLE", "fem_map_outputs", "spline_value"]

#: Status of an operating point outside the FEM table (after the statuses of
#: :func:`~amb_nmcm.magnetic_circuit.operating_point_status`).
OUTSIDE_TABLE = 3


@kernel
def _basis(t: NDArray[np.float64], x: float, n_coefficients: int, out: NDArray[np.float64],
           derivative: bool, h: NDArray[np.float64], hh: NDArray[np.float64]) -> int:
    """The four cubic B-splines non-zero at x (or their derivatives) into ``out``;
    returns the index of the first. The knot interval is the last one with
    ``t[span] <= x`` among the interior ones (x at the upper end: the last interval).
    ``h`` (4,) and ``hh`` (3,): scratch."""
    k = 3
    span = k
    while span < n_coefficients - 1 and x >= t[span + 1]:
        span += 1
    # de Boor's recursion (FITPACK fpbspl) to order 3 for a derivative, else order 4
    h[0] = 1.0
    order = k if derivative else k + 1
    for j in range(1, order):
        for i in range(j):
            hh[i] = h[i]
        h[0] = 0.0
        for i in range(j):
            li, lj = span + i + 1, span + i + 1 - j
            f = hh[i] / (t[li] - t[lj])
            h[i] += f * (t[li] - x)
            h[i + 1] = f * (x - t[lj])
    if derivative:  # B'_{p,4} = 3 (B_{p,3} / (t_{p+3} - t_p) - B_{p+1,3} / (t_{p+4} - t_{p+1}))
        for i in range(4):
            out[i] = 0.0
        for i in range(3):  # h[i] is B_{span-2+i,3}
            p = span - 2 + i
            w = 3.0 * h[i] / (t[p + 3] - t[p])
            out[i + 1] += w
            out[i] -= w
    else:
        for i in range(4):
            out[i] = h[i]
    return span - k


@kernel
def spline_value(tx: NDArray[np.float64], ty: NDArray[np.float64], c: NDArray[np.float64],
                 x: float, y: float, dx: bool, dy: bool, work: NDArray[np.float64]) -> float:
    """The bicubic spline (``tck`` of RectBivariateSpline, kx = ky = 3) or one of its
    first partial derivatives at (x, y); ``work`` (15,) scratch. No allocation."""
    nx, ny = tx.size - 4, ty.size - 4
    bx, by, h, hh = work[0:4], work[4:8], work[8:12], work[12:15]
    px = _basis(tx, x, nx, bx, dx, h, hh)
    py = _basis(ty, y, ny, by, dy, h, hh)
    s = 0.0
    for a in range(4):
        row = 0.0
        for b in range(4):
            row += c[(px + a) * ny + py + b] * by[b]
        s += bx[a] * row
    return s


@kernel
def fem_map_outputs(values: NDArray[np.float64], inputs: NDArray[np.intp],
                    outputs: NDArray[np.intp], tx: NDArray[np.float64],
                    ty: NDArray[np.float64], force_c: NDArray[np.float64],
                    flux_c: NDArray[np.float64], x_max: float, i_max: float,
                    bias_current: float, gap: float, work: NDArray[np.float64]) -> int:
    """One bearing evaluation in place (see the module doc): reads ``x, y, ix, iy =
    values[inputs]`` (m, A), writes ``values[outputs]`` (16 values); ``work`` (15,)
    scratch. No allocation. Returns 0, the
    status of :func:`~amb_nmcm.magnetic_circuit.operating_point_status` or
    :data:`OUTSIDE_TABLE` (nothing written then)."""
    x, y, ix, iy = values[inputs[0]], values[inputs[1]], values[inputs[2]], values[inputs[3]]
    status = operating_point_status(x, y, ix, iy, gap)
    if status != 0:
        return status
    if (max(abs(x), abs(y)) > x_max * (1.0 + 1e-12)
            or max(abs(ix), abs(iy)) > i_max * (1.0 + 1e-12)):
        return OUTSIDE_TABLE
    fx = spline_value(tx, ty, force_c, x, ix, False, False, work)
    fy = spline_value(tx, ty, force_c, y, iy, False, False, work)
    kxx = spline_value(tx, ty, force_c, x, ix, True, False, work)
    kyy = spline_value(tx, ty, force_c, y, iy, True, False, work)
    kix = spline_value(tx, ty, force_c, x, ix, False, True, work)
    kiy = spline_value(tx, ty, force_c, y, iy, False, True, work)
    row = (fx, fy, max(bias_current + ix, 0.0), max(bias_current - ix, 0.0),
           max(bias_current + iy, 0.0), max(bias_current - iy, 0.0),
           spline_value(tx, ty, flux_c, x, ix, False, False, work),
           spline_value(tx, ty, flux_c, -x, -ix, False, False, work),
           spline_value(tx, ty, flux_c, y, iy, False, False, work),
           spline_value(tx, ty, flux_c, -y, -iy, False, False, work),
           fx - kxx * x - kix * ix, fy - kyy * y - kiy * iy, kxx, kyy, kix, kiy)
    for k in range(16):
        values[outputs[k]] = row[k]
    return 0

