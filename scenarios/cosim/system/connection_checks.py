"""The system's connections checked before anything runs, one error naming the culprit.

:func:`check_connections` is called by the master once the units are open (their
variables, causalities and declared units known) and the connections resolved:

* **coverage**: every Real input of every unit is connected, the target of an optional
  connection left out (its FMU lacks the other end), or listed in the system file's
  ``[inputs] unconnected`` (left at its start value on purpose);
* **units**: a connection between variables of different declared units is refused
  unless it says ``convert = false`` (connect as they are, no conversion);
* **algebraic loops**: a unit feeding its own input, or a cycle through units without
  memory (the AMBs, whose forces follow their inputs at once), has no solution a
  fixed-step master can give;
* **isolated units**: a unit with no connection at all.

All raise ``ValueError`` (the command line: exit 2) naming the system file.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from scenarios.cosim.handles.unit_handle import UnitHandle
from scenarios.cosim.system.description import OPERATION_SIGNALS, SystemDescription

__all__ = ["MEMORYLESS_ROLES", "check_connections"]

#: Roles of the units whose outputs follow their inputs within the step.
MEMORYLESS_ROLES = ("amb",)

Endpoint = tuple[str, str]


def check_connections(system: SystemDescription, handles: dict[str, UnitHandle],
                      pairs: Sequence[tuple[Endpoint, Endpoint]],
                      skipped: Sequence[str], order: Sequence[str]) -> None:
    """Raise ``ValueError`` for the first problem found (see the module docstring).

    ``skipped``: the endpoints (``unit.variable``) of optional connections left out."""
    where = system.source
    variable = _variables(system, handles)
    convert = {(c.source, t): c.convert for c in system.connections for t in c.targets}
    for src, dst in pairs:
        if src[0] == dst[0]:
            raise ValueError(f"{where}: algebraic loop: {'.'.join(src)} feeds "
                             f"{'.'.join(dst)}, an input of the same unit")
        a, b = _unit_of(src, variable), _unit_of(dst, variable)
        if a != b and convert.get((src, dst), True):
            raise ValueError(
                f"{where}: connection {'.'.join(src)} ({a or '1'}) -> {'.'.join(dst)} "
                f"({b or '1'}): the units differ; connect variables of the same unit, or "
                "set convert = false on the connection to connect them as they are")
    _check_loops(system, pairs, where)
    fed = {dst for _, dst in pairs} | set(system.unconnected)
    left_out = set(skipped)
    for c in system.connections:  # the targets of an optional connection left out
        if c.optional and ".".join(c.source) in left_out:
            fed.update(c.targets)
    for unit in order:
        for info in handles[unit].variables.values():
            if info.causality != "input" or info.kind != "Real":
                continue
            name = _description_name(system, unit, info.name)
            if (unit, name) not in fed:
                raise ValueError(
                    f"{where}: input {unit}.{name} ({info.unit or '1'}) is not connected; "
                    "connect it, or list it under [inputs] unconnected to leave it at its "
                    "start value")
    used = {src[0] for src, _ in pairs} | {dst[0] for _, dst in pairs}
    for unit in order:
        if unit not in used:
            raise ValueError(f"{where}: unit {unit!r} has no connections")


def _variables(system: SystemDescription, handles: dict[str, UnitHandle]
               ) -> Callable[[str, str], str]:
    def unit_of(unit: str, name: str) -> str:
        if unit == "operation":
            return OPERATION_SIGNALS[name]
        info = handles[unit].variables.get(system.units[unit].fmu_name(name))
        return "" if info is None else info.unit
    return unit_of


def _unit_of(end: Endpoint, variable: Callable[[str, str], str]) -> str:
    unit = variable(*end)
    return "" if unit == "1" else unit


def _description_name(system: SystemDescription, unit: str, fmu_name: str) -> str:
    reverse = {v: k for k, v in system.units[unit].variables.items()}
    return reverse.get(fmu_name, fmu_name)


def _check_loops(system: SystemDescription, pairs: Sequence[tuple[Endpoint, Endpoint]],
                 where: str) -> None:
    """A cycle among memoryless units (depth-first search on their unit graph)."""
    memoryless = {n for n, u in system.units.items() if u.role in MEMORYLESS_ROLES}
    graph: dict[str, set[str]] = {n: set() for n in memoryless}
    for src, dst in pairs:
        if src[0] in memoryless and dst[0] in memoryless:
            graph[src[0]].add(dst[0])
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycle = " -> ".join([*path[path.index(nxt):], nxt])
                raise ValueError(f"{where}: algebraic loop through units without memory: "
                                 f"{cycle}")
            if nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
