"""The public Python API's reference page: one mkdocstrings block per public name.

The names and their modules are read from ``scenarios/__init__.py``'s ``_PUBLIC`` map
(parsed, not imported), so a name added to the API is documented on the next build.
"""

from __future__ import annotations

import ast
from pathlib import Path

__all__ = ["api_reference", "public_api"]


def public_api(init_file: Path) -> dict[str, str]:
    """Public name -> defining module, from the ``_PUBLIC`` dict of ``init_file``."""
    tree = ast.parse(init_file.read_text(encoding="utf-8"), filename=str(init_file))
    for node in tree.body:
        target = node.target if isinstance(node, ast.AnnAssign) else (
            node.targets[0] if isinstance(node, ast.Assign) and len(node.targets) == 1 else None)
        if isinstance(target, ast.Name) and target.id == "_PUBLIC":
            return ast.literal_eval(node.value)
    raise ValueError(f"{init_file}: no _PUBLIC = {{name: module}} map")


def api_reference(init_file: Path) -> str:
    """Markdown: per defining module, ``from scenarios import ...`` and its names."""
    names = public_api(init_file)
    out: list[str] = []
    for module in dict.fromkeys(names.values()):
        here = [n for n, m in names.items() if m == module]
        out += ["", f"## `{module}`", "",
                f"`from scenarios import {', '.join(here)}`", ""]
        for name in here:
            out += [f"::: {module}.{name}", ""]
    return "\n".join(out) + "\n"
