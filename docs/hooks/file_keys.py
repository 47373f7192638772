"""Every key of a scenario file and of a model file, read from the records they fill.

A scenario file's tables map onto the records of :mod:`scenarios.runs.scenario_file`
(``[scenario]`` onto ``ScenarioInfo``, ``[simulation]`` onto ``SimulationSettings`` ...),
a model file's onto those of the physics packages (``[rotor]`` onto
``rotor_fe.parameters.RotorModel``, ``[amb]`` onto ``amb_nmcm.parameters.AMBParameters``
...). :func:`scenario_keys` and :func:`model_keys` walk those records field by field
(nested records are sub-tables, tuples of records arrays of tables) and take each key's
unit and meaning from the record's docstring (:mod:`record_docs`), its default from the
dataclass; :func:`key_table` writes them as Markdown. A field without a description, or
a number without a unit, is a :class:`KeyDocError`: the documentation does not build.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import types
import typing
from dataclasses import dataclass
from typing import Any

from record_docs import field_descriptions, plain_text, unit_in

__all__ = ["KeyDoc", "KeyDocError", "key_table", "model_keys", "scenario_keys"]


class KeyDocError(ValueError):
    """A record field the reference cannot document (no description, no unit)."""


@dataclass(frozen=True)
class KeyDoc:
    """One key of a file.

    Attributes
    ----------
    table : str
        Its table as written in the file, e.g. ``[simulation]`` or ``[[rotor.disks]]``.
    key : str
        The key as written in the table.
    kind : str
        What its value is: number, integer, string, true/false, array of ..., table.
    unit : str
        Its unit (``-``: dimensionless; ``—``: not a quantity).
    default : str
        The value when the key is left out, as TOML; ``required`` without one.
    meaning : str
        The record's description of the field (Markdown).
    quantity : bool
        Whether the value is a number (or numbers) with a unit.
    record : str
        The record and field it fills, e.g. ``SimulationSettings.step_s``.
    reference : str
        Its value in the reference model file (model keys), else ``""``.
    table_doc : str
        What the table is: the first paragraph of its record's docstring (Markdown).
    """

    table: str
    key: str
    kind: str
    unit: str
    default: str
    meaning: str
    quantity: bool
    record: str
    reference: str = ""
    table_doc: str = ""


def _args(tp: Any) -> tuple[Any, ...]:
    return typing.get_args(tp)


def _without_none(tp: Any) -> Any:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        rest = [a for a in _args(tp) if a is not type(None)]
        return rest[0] if len(rest) == 1 else tp
    return tp


def _kind(tp: Any) -> tuple[str, bool]:
    """(what the value is, whether it is a quantity) of an annotation."""
    tp = _without_none(tp)
    origin = typing.get_origin(tp)
    if tp is float:
        return "number", True
    if tp is int:
        return "integer", False
    if tp is bool:
        return "true/false", False
    if tp is str or getattr(tp, "__name__", "") == "Path":
        return "string", False
    if origin is typing.Literal:
        return "string: " + ", ".join(f'`"{v}"`' for v in _args(tp)), False
    if origin is tuple:
        inner, quantity = _kind(_args(tp)[0])
        return f"array of {inner.split(':')[0]}s", quantity
    if origin is dict or tp is dict:
        return "table", False
    raise KeyDocError(f"no TOML kind for the annotation {tp!r}")


def toml_value(value: Any) -> str:
    """A Python value as it is written in TOML (numbers in their shortest form)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        text = repr(value)
        if "e" not in text and abs(value) >= 1e6:
            text = f"{value:.15e}"
        if "e" in text:
            mantissa, exponent = text.split("e")
            if "." in mantissa:
                mantissa = mantissa.rstrip("0").removesuffix(".") or "0"
            text = f"{mantissa}e{int(exponent)}"
        return text
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, tuple | list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{}" if not value else "{" + ", ".join(
            f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    return str(value)


def _default(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        return "not set" if f.default is None else toml_value(f.default)
    if f.default_factory is not dataclasses.MISSING:
        return toml_value(f.default_factory())
    return "required"


def _record(cls: type) -> bool:
    return dataclasses.is_dataclass(cls) and isinstance(cls, type)


def record_keys(cls: type, table: str, *, skip: tuple[str, ...] = (),
                rename: dict[str, str] | None = None,
                fixed: dict[type, tuple[str, ...]] | None = None) -> list[KeyDoc]:
    """The keys of the table ``table`` filled by record ``cls``, sub-tables after it.

    ``skip`` are fields the file does not give (the loader does), ``rename`` maps a field
    onto the key written for it, ``fixed`` the skipped fields of nested records.
    """
    fixed = fixed or {}
    rename = rename or {}
    hints = typing.get_type_hints(cls)
    docs = field_descriptions(cls.__doc__)
    summary = plain_text(" ".join(inspect.cleandoc(cls.__doc__ or "").split("\n\n")[0].split()))
    keys, nested = [], []
    for f in dataclasses.fields(cls):
        if not f.init or f.name in skip:
            continue
        tp = _without_none(hints[f.name])
        inner = _args(tp)[0] if typing.get_origin(tp) is tuple and _args(tp) else None
        sub = table.strip("[]")
        if _record(tp):
            nested += record_keys(tp, f"[{sub}.{f.name}]", skip=fixed.get(tp, ()), fixed=fixed)
            continue
        if inner is not None and _record(inner):
            nested += record_keys(inner, f"[[{sub}.{f.name}]]", skip=fixed.get(inner, ()),
                                  fixed=fixed)
            continue
        if f.name not in docs or not docs[f.name][1]:
            raise KeyDocError(f"{cls.__name__}.{f.name}: no description in the docstring's "
                              "Parameters or Attributes section")
        meaning = plain_text(docs[f.name][1])
        kind, quantity = _kind(tp)
        unit = unit_in(docs[f.name][1])
        if quantity and unit is None:
            raise KeyDocError(f"{cls.__name__}.{f.name}: a number without a unit: its "
                              "description names none in parentheses, e.g. (m) or (-)")
        keys.append(KeyDoc(table, rename.get(f.name, f.name), kind, unit or "—", _default(f),
                           meaning, quantity, f"{cls.__name__}.{f.name}", table_doc=summary))
    return keys + nested


def scenario_keys() -> list[KeyDoc]:
    """Every key of a scenario file, table by table."""
    from scenarios.cosim.system import description
    from scenarios.cosim.system.description import UnitSpec
    from scenarios.cosim.udp.link_settings import UDPControllerSettings
    from scenarios.runs import scenario_file

    keys = []
    for table, cls in scenario_file._TABLES.items():
        keys += record_keys(cls, f"[{table}]")
    keys += record_keys(UnitSpec, "[units.<name>]", skip=("name", "udp"))
    udp_keys = {field: key for key, field in description._UDP_KEYS.items() if field}
    udp = record_keys(UDPControllerSettings, "[units.<name>] (over UDP)",
                      skip=("host", "port"), rename=udp_keys)
    docs = field_descriptions(UDPControllerSettings.__doc__)
    address = KeyDoc("[units.<name>] (over UDP)", "udp", "string", "—", "required",
                     "`\"host:port\"` of the external controller: host: "
                     f"{plain_text(docs['host'][1])} port: {plain_text(docs['port'][1])}",
                     False, "UDPControllerSettings.host, port", table_doc=udp[0].table_doc)
    return keys + [address, *udp]


def _model_records() -> dict[str, type]:
    from amb_nmcm.parameters import AMBParameters
    from controller.parameters import PIDParameters
    from fmus.model_data.records import MODEL_SECTIONS
    from rotor_fe.parameters import OperatingPoint, RotorModel

    records = {"operation": OperatingPoint, "rotor": RotorModel, "amb": AMBParameters,
               "controller": PIDParameters}
    if set(records) != set(MODEL_SECTIONS):
        raise KeyDocError(f"model file sections {MODEL_SECTIONS} differ from the documented "
                          f"{tuple(records)}")
    return records


def _reference_value(tables: dict[str, Any], table: str, key: str) -> str:
    path = table.strip("[]").split(".")
    node: Any = tables
    for part in path:
        node = node.get(part, {}) if isinstance(node, dict) else {}
    if isinstance(node, list):
        values = [toml_value(entry[key]) for entry in node if key in entry]
        return ", ".join(dict.fromkeys(values)) if values else ""
    return toml_value(node[key]) if isinstance(node, dict) and key in node else ""


def model_keys() -> list[KeyDoc]:
    """Every key of a model file, with its value in the reference model."""
    from fmus.model_data.records import BASE_KEY, DEFAULT_MODEL_FILE, model_tables
    from rotor_fe.parameters import Shaft

    tables, _ = model_tables(DEFAULT_MODEL_FILE)
    keys = [KeyDoc("(top level)", BASE_KEY, "string", "—", "not set",
                   "The model file this one changes, relative to it: its tables are merged "
                   "key by key into that file's (arrays of tables are replaced whole).",
                   False, "fmus.model_data.records.BASE_KEY")]
    for section, cls in _model_records().items():
        # a shaft's name is its table's ([rotor.inner_shaft] is the inner one)
        keys += record_keys(cls, f"[{section}]", fixed={Shaft: ("name",)})
    return [dataclasses.replace(k, reference=_reference_value(tables, k.table, k.key))
            for k in keys]


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def key_table(keys: list[KeyDoc], reference: bool = False) -> str:
    """Markdown: one section per table, one row per key."""
    out: list[str] = []
    for table in dict.fromkeys(k.table for k in keys):
        name = table.split(" ")[0].strip("[]").replace(".<name>", "")
        anchor = "top-level" if table.startswith("(") else name.replace(".", "-")
        anchor += "-udp" if "UDP" in table else ""
        out += ["", f"## `{table}` {{#{anchor}}}", ""]
        doc = next(k.table_doc for k in keys if k.table == table)
        out += [doc, ""] if doc else []
        head = "| Key | Value | Unit | Default |" + (" Reference model |" if reference else "")
        out += [head + " Meaning |", "|" + "---|" * (head.count("|"))]
        for k in keys:
            if k.table != table:
                continue
            row = [f"`{k.key}`", k.kind, k.unit, f"`{k.default}`" if k.default not in
                   ("required", "not set") else k.default]
            if reference:
                row.append(f"`{k.reference}`" if k.reference else "")
            out.append("| " + " | ".join(_cell(c) for c in [*row, k.meaning]) + " |")
    return "\n".join(out) + "\n"
