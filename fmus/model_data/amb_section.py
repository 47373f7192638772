"""The ``[amb]`` section of a model data file (an ``amb_nmcm`` record)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from amb_nmcm.parameters import AMBParameters
from fmus.model_data.records import build_record, model_tables

__all__ = ["amb_from_table", "load_amb"]


def amb_from_table(table: dict[str, Any], where: str) -> AMBParameters:
    """Build the :class:`~amb_nmcm.parameters.AMBParameters` of an ``[amb]`` table."""
    return build_record(AMBParameters, table, where)


def load_amb(path: str | Path | None = None) -> AMBParameters:
    """The AMB data of a model data file; ``None`` = the shipped reference model.

    Raises
    ------
    ModelFileError
        One line naming the file and the field.
    """
    tables, name = model_tables(path)
    return amb_from_table(tables["amb"], f"{name}: amb")
