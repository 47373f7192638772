"""Exceptions of the magnetic-bearing package.

Both subclass :class:`ValueError`, so a caller may catch either the specific
class or ``ValueError``. Every message names the offending parameter (or input)
and its value.
"""

from __future__ import annotations

__all__ = ["OperatingPointError", "ParameterError"]


class ParameterError(ValueError):
    """An AMB parameter (geometry, material, winding, switch) is invalid."""


class OperatingPointError(ValueError):
    """A rotor position or control current handed to a force law is invalid.

    Raised for non-finite inputs and for a rotor eccentricity that reaches the
    nominal air gap (the rotor would touch the stator bore).
    """
