"""Variables of a co-simulation unit: the one table the FMU and the native backend share.

A unit class (:mod:`fmus.dual_rotor_unit`, :mod:`fmus.amb_unit`,
:mod:`fmus.controller_unit`) declares its variables as a tuple of :class:`Port`.
The table's order is the value-reference order: the FMU wrapper registers the
ports in this order, so value reference ``k`` is ``ports[k]`` in the FMU's
``modelDescription.xml`` and in the native backend alike. Real ports hold their
values in one float64 array of the unit (``CoSimUnit.real``), indexed by value
reference; Integer, Boolean and String ports (parameters only) in a dict.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

__all__ = ["SI_UNITS", "CoSimUnit", "Port", "UnitParameterError", "input_", "output", "parameter"]

Causality = Literal["input", "output", "parameter", "calculatedParameter"]
Kind = Literal["Real", "Integer", "Boolean", "String"]

#: SI units used by the ports, with their exponents of the base units
#: (kg, m, s, A, K, mol, cd, rad) for the FMI ``UnitDefinitions``.
SI_UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "m2": {"m": 2},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N/A": {"kg": 1, "m": 1, "s": -2, "A": -1},
    "A": {"A": 1},
    "A/m": {"A": 1, "m": -1},
    "A/V": {"kg": -1, "m": -2, "s": 3, "A": 2},
    "V/m": {"kg": 1, "m": 1, "s": -3, "A": -1},
    "T": {"kg": 1, "s": -2, "A": -1},
    "kg.m": {"kg": 1, "m": 1},
}


class UnitParameterError(ValueError):
    """A parameter value a unit cannot use; the message names the variable."""


@dataclass(frozen=True)
class Port:
    """One variable of a unit.

    Parameters
    ----------
    name : str
        Variable name (FMI structured naming, e.g. ``"x_disk1"``, ``"geometry.pole_height_m"``).
    causality : {"input", "output", "parameter", "calculatedParameter"}
        FMI causality.
    unit : str
        SI unit, a key of :data:`SI_UNITS` (``"1"`` for dimensionless).
    description : str
        What the variable is, for the model description.
    start : float, int, bool or str
        Start value.
    kind : {"Real", "Integer", "Boolean", "String"}
        FMI type.
    variability : str, optional
        FMI variability; default ``continuous`` for Real inputs/outputs, ``fixed``
        for parameters, ``discrete`` for non-Real inputs/outputs.
    """

    name: str
    causality: Causality
    unit: str
    description: str
    start: float | int | bool | str = 0.0
    kind: Kind = "Real"
    variability: str | None = None

    def __post_init__(self) -> None:
        if self.unit not in SI_UNITS:
            raise ValueError(f"Port {self.name}: unit {self.unit!r} not in SI_UNITS")
        if not self.description:
            raise ValueError(f"Port {self.name}: a description is required")

    @property
    def fmi_variability(self) -> str:
        """The variability written to the model description."""
        if self.variability is not None:
            return self.variability
        if self.causality in ("parameter", "calculatedParameter"):
            return "fixed"
        return "continuous" if self.kind == "Real" else "discrete"


def input_(name: str, unit: str, description: str, start: float = 0.0) -> Port:
    """A Real input."""
    return Port(name, "input", unit, description, float(start))


def output(name: str, unit: str, description: str) -> Port:
    """A Real output."""
    return Port(name, "output", unit, description, 0.0)


def parameter(name: str, unit: str, description: str, start: float | int | bool | str,
              kind: Kind = "Real") -> Port:
    """A parameter (fixed during a run)."""
    return Port(name, "parameter", unit, description, start, kind)


class CoSimUnit(ABC):
    """Base of the co-simulation units: values by value reference, two life-cycle calls.

    Subclasses set :attr:`ports` and implement :meth:`initialise` (called once, when
    the parameters and the initial inputs are set: FMI ``exitInitializationMode``)
    and :meth:`do_step`. Real values live in :attr:`real` (one float64 array,
    index = value reference); inputs, outputs and parameters are read and written
    there by the FMU wrapper and the native backend alike.
    """

    ports: ClassVar[tuple[Port, ...]]

    def __init__(self) -> None:
        self.real = np.array([p.start if p.kind == "Real" else math.nan for p in self.ports])
        self.discrete: dict[int, int | bool | str] = {
            vr: p.start for vr, p in enumerate(self.ports) if p.kind != "Real"
        }
        self._vr = {p.name: vr for vr, p in enumerate(self.ports)}

    @classmethod
    def value_reference(cls, name: str) -> int:
        """Value reference of a port by name."""
        for vr, p in enumerate(cls.ports):
            if p.name == name:
                return vr
        raise KeyError(f"{cls.__name__} has no variable {name!r}")

    @classmethod
    def value_references(cls, names: Sequence[str]) -> np.ndarray:
        """Value references of several ports, as an index array."""
        return np.array([cls.value_reference(n) for n in names], dtype=np.intp)

    def get(self, name: str) -> float | int | bool | str:
        """Value of a port by name."""
        vr = self._vr[name]
        return self.discrete[vr] if vr in self.discrete else float(self.real[vr])

    def set(self, name: str, value: float | int | bool | str) -> None:
        """Set a port by name (parameters before :meth:`initialise`, inputs any time)."""
        vr = self._vr[name]
        if vr in self.discrete:
            self.discrete[vr] = value
        else:
            self.real[vr] = value

    def real_parameter(self, name: str, minimum: float | None = None,
                       exclusive: bool = False) -> float:
        """A Real parameter, checked finite (and > or >= ``minimum``)."""
        value = float(self.real[self._vr[name]])
        if not math.isfinite(value) or (minimum is not None and (
                value < minimum or (exclusive and value == minimum))):
            bound = "" if minimum is None else f" {'>' if exclusive else '>='} {minimum:g}"
            raise UnitParameterError(
                f"{type(self).__name__}: parameter {name} must be finite{bound}, got {value!r}")
        return value

    @abstractmethod
    def initialise(self, start_time_s: float, resources_dir: str | None) -> None:
        """Build the model from the parameters and set the outputs at ``start_time_s``."""

    @abstractmethod
    def do_step(self, time_s: float, step_s: float) -> None:
        """Advance from ``time_s`` to ``time_s + step_s`` with the inputs held."""
