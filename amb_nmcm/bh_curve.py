r"""Power-law magnetisation curve of the electrical steel (paper Fig. 4c).

The NMCM of Wang et al. (2017) fits the B–H curve of the lamination steel with a
power function. Here the curve is written as the field strength needed for a
flux density,

.. math::

    H(B) = \frac{B}{\mu_0 \mu_{r,i}} + a\,|B|^{n}\,\operatorname{sign}(B),
    \qquad
    \frac{dH}{dB} = \frac{1}{\mu_0 \mu_{r,i}} + a\,n\,|B|^{n-1},

with :math:`H` in A/m and :math:`B` in T; :math:`\mu_{r,i}` is the initial
relative permeability, :math:`a` (A/m) the power term's field at 1 T and
:math:`n` (-) its exponent. For :math:`\mu_{r,i} > 0`, :math:`a > 0`,
:math:`n > 1` the function is odd, strictly increasing, smooth and convex for
:math:`B \ge 0`, which the Newton solver of :mod:`amb_nmcm.magnetic_circuit`
relies on.

Published data fitted
---------------------
M330-50A (EN 10106 grade 1.0809, 0.50 mm, 3.30 W/kg at 1.5 T/50 Hz), typical
magnetisation at 50 Hz, mean of 0°/90° to the rolling direction, given as
polarisation :math:`J` against :math:`H` "from the manufacturer's datasheet" in
the Modelica Standard Library, record
``Modelica.Magnetic.FluxTubes.Material.SoftMagnetic.RawData.M330_50A``
(github.com/modelica/ModelicaStandardLibrary, file
``Modelica/Magnetic/FluxTubes/Material/SoftMagnetic/RawData/M330_50A.mo``).
The flux density is :math:`B = J + \mu_0 H`. The 50 Hz peak magnetisation
curve is used as the (anhysteretic) DC curve, the usual simplification.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from amb_nmcm.parameters import MU_0, SteelBHCurve
from kernels.compiled_kernel import kernel

__all__ = [
    "M330_50A_FIELD_A_M",
    "M330_50A_POLARISATION_T",
    "M330_50A_SOURCE",
    "PowerLawFit",
    "dh_db",
    "field_strength",
    "field_strength_slope",
    "fit_power_law",
    "flux_density",
    "h_and_slope",
    "h_of_b",
    "m330_50a_flux_density_t",
]

M330_50A_SOURCE = (
    "Modelica Standard Library, Modelica.Magnetic.FluxTubes.Material.SoftMagnetic."
    "RawData.M330_50A: M330-50A at 50 Hz, 0/90 deg, table H(J) from the manufacturer's "
    "datasheet (github.com/modelica/ModelicaStandardLibrary)"
)
#: Magnetic polarisation J (T) of the published M330-50A points.
M330_50A_POLARISATION_T: tuple[float, ...] = (
    0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9,
)
#: Field strength H (A/m) at those polarisations.
M330_50A_FIELD_A_M: tuple[float, ...] = (
    53.0, 60.0, 69.0, 79.0, 93.0, 112.0, 141.0, 192.0, 313.0, 698.0,
    1932.0, 4284.0, 7750.0, 13318.0, 19610.0,
)


def m330_50a_flux_density_t() -> NDArray[np.float64]:
    """Flux density B = J + μ0·H (T) of the published M330-50A points."""
    return np.asarray(M330_50A_POLARISATION_T) + MU_0 * np.asarray(M330_50A_FIELD_A_M)


@kernel
def h_of_b(b: float, inv_mu: float, coefficient: float, exponent: float) -> float:
    """Field strength H(B) (A/m) of the power law; ``inv_mu = 1/(μ0 μ_r,i)``."""
    mag = abs(b)
    h = inv_mu * mag + coefficient * mag**exponent
    return h if b >= 0.0 else -h


@kernel
def dh_db(b: float, inv_mu: float, coefficient: float, exponent: float) -> float:
    """Differential reluctivity dH/dB (A/(m·T)) of the power law."""
    mag = abs(b)
    return inv_mu + coefficient * exponent * mag ** (exponent - 1.0)


@kernel
def h_and_slope(b: float, inv_mu: float, coefficient: float,
                exponent: float) -> tuple[float, float]:
    """H(B) and dH/dB for B >= 0 with a single power evaluation (hot path)."""
    power = coefficient * b ** (exponent - 1.0)
    return inv_mu * b + power * b, inv_mu + exponent * power


def field_strength(b_t: ArrayLike, steel: SteelBHCurve) -> NDArray[np.float64]:
    """Field strength H(B) in A/m for flux densities ``b_t`` in T (vectorised)."""
    b = np.asarray(b_t, dtype=float)
    inv_mu = 1.0 / (MU_0 * steel.initial_relative_permeability)
    mag = np.abs(b)
    return np.sign(b) * (inv_mu * mag + steel.power_term_at_1t_a_m * mag**steel.power_exponent)


def field_strength_slope(b_t: ArrayLike, steel: SteelBHCurve) -> NDArray[np.float64]:
    """Differential reluctivity dH/dB in A/(m·T) (vectorised)."""
    mag = np.abs(np.asarray(b_t, dtype=float))
    inv_mu = 1.0 / (MU_0 * steel.initial_relative_permeability)
    n = steel.power_exponent
    return inv_mu + steel.power_term_at_1t_a_m * n * mag ** (n - 1.0)


def flux_density(h_a_m: ArrayLike, steel: SteelBHCurve) -> NDArray[np.float64]:
    """Inverse curve B(H) in T for field strengths in A/m, by bracketed Newton.

    Used to judge the fit in flux density (the quantity the circuit cares about).
    """
    h = np.asarray(h_a_m, dtype=float)
    out = np.empty(h.shape)
    flat_h, flat_out = h.ravel(), out.ravel()
    inv_mu = 1.0 / (MU_0 * steel.initial_relative_permeability)
    for k, target in enumerate(flat_h):
        sign, target = math.copysign(1.0, target), abs(target)
        lo, hi = 0.0, target / inv_mu  # linear term alone bounds B from above
        b = min(hi, 3.0)
        for _ in range(200):
            r = h_of_b(b, inv_mu, steel.power_term_at_1t_a_m, steel.power_exponent) - target
            if r > 0.0:
                hi = b
            else:
                lo = b
            step = r / dh_db(b, inv_mu, steel.power_term_at_1t_a_m, steel.power_exponent)
            b_new = b - step
            if not lo < b_new < hi:
                b_new = 0.5 * (lo + hi)
            if abs(b_new - b) <= 1e-15 * max(b, 1e-300):
                b = b_new
                break
            b = b_new
        flat_out[k] = sign * b
    return out


@dataclass(frozen=True)
class PowerLawFit:
    """Result of :func:`fit_power_law`.

    Attributes
    ----------
    initial_relative_permeability : float
        μ_r,i (-).
    power_term_at_1t_a_m : float
        a (A/m).
    power_exponent : float
        n (-).
    rms_log_error : float
        Root-mean-square of ln(H_fit/H_data) over the points (-).
    """

    initial_relative_permeability: float
    power_term_at_1t_a_m: float
    power_exponent: float
    rms_log_error: float


def fit_power_law(b_t: ArrayLike, h_a_m: ArrayLike) -> PowerLawFit:
    """Least-squares fit of H(B) = B/(μ0 μ_r,i) + a·B^n to (B, H) points.

    Minimises the sum of squared ln(H_fit/H_data) (relative error in H, so the
    low-field points weigh as much as the saturated ones), over ln μ_r,i, ln a
    and n; deterministic (fixed start, trust-region reflective solver).

    Parameters
    ----------
    b_t, h_a_m : array_like
        Flux densities (T, > 0) and field strengths (A/m, > 0).
    """
    from scipy.optimize import least_squares

    b = np.asarray(b_t, dtype=float)
    h = np.asarray(h_a_m, dtype=float)

    def residual(p: NDArray[np.float64]) -> NDArray[np.float64]:
        model = b / (MU_0 * np.exp(p[0])) + np.exp(p[1]) * b ** p[2]
        return np.log(model) - np.log(h)

    sol = least_squares(residual, x0=np.array([np.log(5000.0), np.log(10.0), 10.0]),
                        x_scale=np.array([1.0, 1.0, 1.0]), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    rms = float(np.sqrt(np.mean(sol.fun**2)))
    return PowerLawFit(float(np.exp(sol.x[0])), float(np.exp(sol.x[1])), float(sol.x[2]), rms)
