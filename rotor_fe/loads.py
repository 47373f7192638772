"""Static disk loads applied through a smooth ramp.

A :class:`DiskLoad` is a constant force of ``force_n`` newtons on one model node, in
the x-y plane at ``direction_rad`` from +x towards +y, switched on with a half-cosine
ramp::

    s(t) = 0                                   t <= t_start
    s(t) = (1 - cos(pi (t - t_start) / T)) / 2  t_start < t < t_start + T
    s(t) = 1                                   t >= t_start + T

(``T = ramp_time_s``; ``T = 0`` is a step). The load is ramped from the unloaded,
centred state the transient starts in -- the simulation does not start from the
loaded static equilibrium, so the response includes the (damped) transient of the
load application; a slow ramp (T much longer than the first natural period) keeps
that transient small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rotor_fe.assembly import RotorSystem

__all__ = ["DiskLoad", "half_cosine_ramp"]


def half_cosine_ramp(t_s: float, start_s: float, ramp_time_s: float) -> float:
    """Ramp factor s(t) in [0, 1] (see module docstring); ``ramp_time_s = 0`` is a step."""
    if t_s < start_s:
        return 0.0
    if ramp_time_s == 0.0 or t_s >= start_s + ramp_time_s:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * (t_s - start_s) / ramp_time_s))


@dataclass(frozen=True)
class DiskLoad:
    """Constant force on one model node, switched on by a half-cosine ramp.

    Parameters
    ----------
    node : int
        Model node (1-based) the force acts on.
    force_n : float
        Magnitude (N), >= 0.
    direction_rad : float
        Direction in the x-y plane, from +x towards +y (rad); -pi/2 is -y.
    ramp_time_s : float
        Ramp duration T (s), >= 0; 0 = step.
    start_time_s : float
        Ramp start (s).
    """

    node: int
    force_n: float
    direction_rad: float = 0.0
    ramp_time_s: float = 0.0
    start_time_s: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.node, int) or self.node < 1:
            raise ValueError(f"DiskLoad.node must be an integer >= 1, got {self.node!r}")
        for name in ("force_n", "direction_rad", "ramp_time_s", "start_time_s"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise ValueError(f"DiskLoad.{name} must be a finite number, got {value!r}")
        if self.force_n < 0.0:
            raise ValueError(f"DiskLoad.force_n must be >= 0, got {self.force_n!r}")
        if self.ramp_time_s < 0.0:
            raise ValueError(f"DiskLoad.ramp_time_s must be >= 0, got {self.ramp_time_s!r}")

    def ramp_factor(self, t_s: float) -> float:
        """s(t) in [0, 1]."""
        return half_cosine_ramp(t_s, self.start_time_s, self.ramp_time_s)

    def force_components_n(self, t_s: float) -> tuple[float, float]:
        """(f_x, f_y) at time t (N)."""
        f = self.force_n * self.ramp_factor(t_s)
        return f * math.cos(self.direction_rad), f * math.sin(self.direction_rad)

    def force_vector(
        self, system: RotorSystem, t_s: float, out: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """Generalised force (n_dof,) at time t (N); ``out`` is filled in place."""
        dx, dy = system.translation_dofs(self.node)
        if out is None:
            out = np.zeros(system.n_dof)
        else:
            out.fill(0.0)
        out[dx], out[dy] = self.force_components_n(t_s)
        return out
