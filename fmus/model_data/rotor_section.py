"""The ``[rotor]`` and ``[operation]`` sections of a model data file (``rotor_fe`` records)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fmus.model_data.records import ModelFileError, build_record, model_tables
from rotor_fe.parameters import OperatingPoint, RotorModel, Shaft

__all__ = ["load_rotor", "operation_from_table", "rotor_from_table"]


def rotor_from_table(table: dict[str, Any], where: str) -> RotorModel:
    """Build the :class:`~rotor_fe.parameters.RotorModel` of a ``[rotor]`` table.

    ``where`` is the location for messages, e.g. ``"model.toml: rotor"``.
    """
    table = dict(table)
    shafts = {}
    for name in ("inner", "outer"):
        key = f"{name}_shaft"
        if key not in table:
            raise ModelFileError(f"{where}.{key}: missing table")
        shafts[key] = build_record(Shaft, table.pop(key), f"{where}.{key}", name=name)
    return build_record(RotorModel, table, where, **shafts)


def operation_from_table(table: dict[str, Any], where: str) -> OperatingPoint:
    """Build the :class:`~rotor_fe.parameters.OperatingPoint` of an ``[operation]`` table."""
    return build_record(OperatingPoint, table, where)


def load_rotor(path: str | Path | None = None) -> RotorModel:
    """The rotor of a model data file; ``None`` = the shipped reference model.

    Raises
    ------
    ModelFileError
        One line naming the file and the field.
    """
    tables, name = model_tables(path)
    return rotor_from_table(tables["rotor"], f"{name}: rotor")
