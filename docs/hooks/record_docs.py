"""What a frozen record's docstring says of each field: its meaning and its unit.

The records a TOML file maps onto (:func:`fmus.model_data.records.build_record`) document
their fields in a numpydoc ``Parameters`` or ``Attributes`` section::

    omega_inner_rad_s : float
        Inner rotor speed omega_i (rad/s).

The *meaning* of a field is its description; its *unit* is the first parenthesised
group of the description (up to a comma or semicolon inside it) that is a unit: SI
symbols such as ``m``, ``rad/s``, ``N s/m``, ``kg/m^3``, ``1/s``, ``V/V``, or ``-`` for a
dimensionless number. A field whose value is a number must name its unit so; the other
fields (integers, strings, switches, arrays of them) are not quantities. Nothing here
imports the project: it reads the docstrings it is given.
"""

from __future__ import annotations

import inspect
import re

__all__ = ["UNIT_SYMBOLS", "field_descriptions", "plain_text", "same_unit", "unit_in",
           "unit_of_name"]

#: Unit symbols a unit may be built from (``-`` alone: dimensionless).
UNIT_SYMBOLS = frozenset({"m", "mm", "µm", "s", "ms", "µs", "kg", "N", "kN", "A", "V", "T", "Pa",
                          "rad", "Hz", "kHz", "H", "Wb", "W", "J", "dB", "%", "deg", "1"})
_SECTIONS = ("Parameters", "Attributes")
_ENTRY = re.compile(r"^(?P<names>[A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)*)"
                    r"\s*(?::\s*(?P<type>.*))?$")
_TOKEN = re.compile(r"^(?:[A-Za-zµ%]+[²³]?(?:\^-?\d+)?|\d+)$")


def field_descriptions(doc: str | None) -> dict[str, tuple[str, str]]:
    """Field name -> (type text, description) from a numpydoc Parameters/Attributes section.

    Entries naming several fields (``start_s, stop_s : float``) give each the same
    description; the description's lines are joined by spaces.
    """
    lines = inspect.cleandoc(doc or "").splitlines()
    found: dict[str, tuple[str, str]] = {}
    k = 0
    while k < len(lines) - 1:
        if lines[k].strip() in _SECTIONS and set(lines[k + 1].strip()) == {"-"}:
            k = _read_section(lines, k + 2, found)
        else:
            k += 1
    return found


def _is_header(lines: list[str], k: int) -> bool:
    return (k + 1 < len(lines) and bool(lines[k].strip()) and not lines[k].startswith(" ")
            and set(lines[k + 1].strip()) == {"-"} and len(lines[k + 1].strip()) >= 3)


def _read_section(lines: list[str], k: int, found: dict[str, tuple[str, str]]) -> int:
    names: list[str] = []
    type_text, text = "", []

    def flush() -> None:
        for name in names:
            found[name] = (type_text, " ".join(text).strip())

    while k < len(lines) and not _is_header(lines, k):
        line = lines[k]
        entry = _ENTRY.match(line) if line and not line.startswith(" ") else None
        if entry:
            flush()
            names = [n.strip() for n in entry["names"].split(",")]
            type_text, text = (entry["type"] or "").strip(), []
        elif line.startswith(" ") and names:
            text.append(line.strip())
        k += 1
    flush()
    return k


def _is_unit(text: str) -> bool:
    if text == "-":
        return True
    tokens = [t for t in re.split(r"[\s/·*]+", text) if t]
    return bool(tokens) and all(
        _TOKEN.match(t) and (t.isdigit() or re.sub(r"[²³]|\^-?\d+$", "", t) in UNIT_SYMBOLS)
        for t in tokens)


def unit_in(description: str) -> str | None:
    """The first parenthesised unit of a description, e.g. ``"rad/s"``; None without one."""
    for group in re.findall(r"\(([^()]*)\)", description):
        head = re.split(r"[,;]", group, maxsplit=1)[0].strip()
        if _is_unit(head):
            return head
    return None


#: Unit symbols of a key name's ending (``_rad_s`` -> rad/s), lower case.
_NAME_UNITS = {"m": "m", "s": "s", "hz": "Hz", "n": "N", "a": "A", "v": "V", "t": "T",
               "rad": "rad", "pa": "Pa", "kg": "kg", "m2": "m^2", "m3": "m^3", "ns": "N s",
               "1": "1"}


def unit_of_name(name: str) -> str | None:
    """The unit a key's name ends with, by the project's naming (``omega_inner_rad_s`` ->
    ``rad/s``, ``density_kg_m3`` -> ``kg/m^3``, ``air_gap_m`` -> ``m``); None without one."""
    parts = name.lower().split("_")
    if len(parts) >= 3 and parts[-2] in _NAME_UNITS and parts[-1] in _NAME_UNITS:
        return f"{_NAME_UNITS[parts[-2]]}/{_NAME_UNITS[parts[-1]]}"
    if len(parts) >= 2 and parts[-1] in _NAME_UNITS and parts[-1] != "1":
        return _NAME_UNITS[parts[-1]]
    return None


def same_unit(a: str, b: str) -> bool:
    """Whether two unit texts are the same unit (``m^3`` = ``m³``, ``N s`` = ``N·s``)."""
    def norm(text: str) -> str:
        return re.sub(r"[\s·*^]", "", text.replace("²", "2").replace("³", "3")).lower()
    return norm(a) == norm(b)


def plain_text(text: str) -> str:
    """A docstring fragment as Markdown: reST roles and double backticks as code spans."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", lambda m: f"`{m[1].rsplit('.', 1)[-1]}`"
                  if m[0].count("~") else f"`{m[1]}`", text)
    return text.replace("``", "`")
