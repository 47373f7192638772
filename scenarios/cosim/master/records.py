"""The records of a master run: its settings, the signal source and step observer it
takes, and what it returns (the verdict, the result).

No logic beyond formatting: :mod:`scenarios.cosim.master.co_simulation` runs; these say
what with and how it ended.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from scenarios.cosim.master.recorder import TimeSeries

__all__ = ["MasterResult", "MasterSettings", "SignalSource", "StepObserver", "Verdict"]

SignalSource = Callable[[float, np.ndarray], None]
"""Fills ``out`` = [omega_inner, omega_outer, load_force] at time t (s)."""


class StepObserver(Protocol):
    """Called around every macro step k = 1 ... n (e.g. a real-time pacer)."""

    def before_step(self, k: int) -> None:
        """Before step k (from t_(k-1)); may block, e.g. until the step's deadline."""

    def after_step(self, k: int) -> None:
        """After step k, its outputs exchanged and supervised."""


@dataclass(frozen=True)
class MasterSettings:
    """Settings of the master algorithm.

    Parameters
    ----------
    step_s : float
        Communication step h (s).
    n_steps : int
        Steps to take.
    record_every : int
        Record every n-th communication point.
    coupling : {"gauss-seidel", "jacobi"}
        Coupling scheme.
    order : tuple of str
        Unit order.
    clearance_m : float
        Touchdown clearance of the journals (m).
    current_limit_a : float
        Control current limit (A).
    saturation_hold_s : float
        Time at the limit that counts as saturation (s).
    start_time_s : float
        t0 (s).
    """

    step_s: float
    n_steps: int
    record_every: int
    coupling: str
    order: tuple[str, ...]
    clearance_m: float
    current_limit_a: float
    saturation_hold_s: float
    start_time_s: float = 0.0


@dataclass(frozen=True)
class Verdict:
    """How a run ended.

    Attributes
    ----------
    status : str
        ``stable``, ``touchdown``, ``current saturated``, ``diverged``, ``failed``,
        ``interrupted`` or the status a unit's error carries (``controller lost``).
    time_s : float or None
        When it was decided (s).
    where : str
        The AMB, unit or variable concerned.
    message : str
        One line for people.
    """

    status: str
    time_s: float | None = None
    where: str = ""
    message: str = ""

    def to_dict(self) -> dict[str, object]:
        """JSON-ready."""
        return {"status": self.status, "time_s": self.time_s, "where": self.where,
                "message": self.message}


@dataclass(frozen=True)
class MasterResult:
    """Recorded series, verdict and cost of a run.

    ``clamped_commands``: an external controller's current commands beyond the limit,
    clipped by the master (:meth:`~scenarios.cosim.master.command_limit.CommandLimit.report`;
    empty if none).
    """

    series: TimeSeries
    verdict: Verdict
    steps: int
    wall_time_s: float
    clamped_commands: dict = field(default_factory=dict)

    @property
    def macro_step_us(self) -> float:
        """Wall time per communication step (µs)."""
        return 1e6 * self.wall_time_s / max(self.steps, 1)
