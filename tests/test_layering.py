"""The layering of the project, read from the source: imports run downward only.

Compile tooling (``kernels``) <- physics (``rotor_fe``, ``amb_nmcm``, ``controller``)
<- units (``fmus``) <- ``scenarios``,
and inside ``scenarios`` the sub-packages in the order cosim <- analysis <- runs <-
sweeps <- studies <- cli; inside ``cosim`` its role sub-packages in the order realtime <-
handles <- fmi <- udp <- system <- master <- ssp. Every ``import`` counts, also inside
functions and under ``TYPE_CHECKING``: a lazy import is still a dependency. The imports
are parsed with :mod:`ast` (nothing is imported), so this test cannot be fooled by import
order.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the compile tooling, below every physics package
TOOLING = "kernels"
PHYSICS = ("rotor_fe", "amb_nmcm", "controller")
PACKAGES = (TOOLING, *PHYSICS, "fmus", "scenarios")
#: scenarios' sub-packages, lowest first: each may import only those before it.
SCENARIO_LAYERS = ("cosim", "analysis", "runs", "sweeps", "studies", "cli")
#: cosim's role sub-packages, lowest first: each may import only those before it.
COSIM_LAYERS = ("realtime", "handles", "fmi", "udp", "system", "master", "ssp")


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            found[_module_name(path)] = path
    return found


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The project modules ``name`` imports (resolved to modules that exist)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: set[str] = set()
    for node in ast.walk(ast.parse(path.read_bytes(), filename=str(path))):
        if isinstance(node, ast.Import):
            candidates = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                head = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*head, base] if base else head)
            candidates = [f"{base}.{a.name}" for a in node.names] + [base]
        else:
            continue
        for candidate in candidates:
            # the longest prefix that is a project module
            parts = candidate.split(".")
            for k in range(len(parts), 0, -1):
                prefix = ".".join(parts[:k])
                if prefix in MODULES:
                    targets.add(prefix)
                    break
    targets.discard(name)
    return targets


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _layer(module: str) -> tuple[int, int, int]:
    """(package rank, scenario sub-package rank, cosim sub-package rank) of a module."""
    parts = module.split(".")
    top = parts[0]
    if top == TOOLING:
        return -1, 0, 0
    if top in PHYSICS:
        return 0, 0, 0
    if top == "fmus":
        return 1, 0, 0
    sub = parts[1] if len(parts) > 1 else ""
    rank = SCENARIO_LAYERS.index(sub) + 1 if sub in SCENARIO_LAYERS else 0
    role = parts[2] if sub == "cosim" and len(parts) > 2 else ""
    return 2, rank, COSIM_LAYERS.index(role) + 1 if role in COSIM_LAYERS else 0


def test_the_parser_sees_the_project():
    assert len(MODULES) > 70
    assert "scenarios.cosim.master.co_simulation" in GRAPH["scenarios.runs.run"]
    assert "fmus.ports" in GRAPH["fmus.slave"]


@pytest.mark.parametrize("package", PHYSICS)
def test_physics_imports_neither_units_nor_scenarios(package):
    bad = sorted(f"{m} -> {t}" for m, ts in GRAPH.items() if m.split(".")[0] == package
                 for t in ts if t.split(".")[0] in ("fmus", "scenarios"))
    assert bad == []


def test_the_kernel_tooling_imports_no_other_project_package():
    bad = sorted(f"{m} -> {t}" for m, ts in GRAPH.items() if m.split(".")[0] == TOOLING
                 for t in ts if t.split(".")[0] != TOOLING)
    assert bad == []


def test_the_magnetic_bearing_does_not_import_the_rotor():
    bad = sorted(f"{m} -> {t}" for m, ts in GRAPH.items() if m.split(".")[0] == "amb_nmcm"
                 for t in ts if t.split(".")[0] == "rotor_fe")
    assert bad == []


def test_units_do_not_import_scenarios():
    bad = sorted(f"{m} -> {t}" for m, ts in GRAPH.items() if m.split(".")[0] == "fmus"
                 for t in ts if t.split(".")[0] == "scenarios")
    assert bad == []


def test_every_scenarios_module_is_in_a_role_sub_package():
    loose = [m for m in MODULES if m.startswith("scenarios.")
             and m.split(".")[1] not in SCENARIO_LAYERS]
    assert loose == []


def test_every_cosim_module_is_in_a_role_sub_package():
    loose = [m for m in MODULES if m.startswith("scenarios.cosim.")
             and m.split(".")[2] not in COSIM_LAYERS]
    assert loose == []


def test_the_layer_ranks_order_cosim_roles_inside_cosim():
    assert _layer("scenarios.cosim.udp.link") < _layer("scenarios.cosim.master.co_simulation")
    assert _layer("scenarios.cosim.ssp.package") < _layer("scenarios.analysis.run_analysis")
    assert _layer("scenarios.cosim") < _layer("scenarios.cosim.realtime.pacer")


def test_scenario_sub_packages_import_downward_only():
    bad = sorted(f"{m} -> {t}" for m, ts in GRAPH.items() if m.startswith("scenarios.")
                 for t in ts if _layer(t) > _layer(m))
    assert bad == []


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles_between_modules():
    assert _cycles(GRAPH) == []
