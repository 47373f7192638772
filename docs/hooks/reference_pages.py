"""MkDocs hook: the generated parts of the reference pages, made at build time.

A page holding a marker line gets the generated Markdown in its place:

* ``<!-- msds:scenario-keys -->``, ``<!-- msds:model-keys -->``: every key of a scenario
  file and of a model file, from the records they fill (:mod:`file_keys`);
* ``<!-- msds:cli -->``: every ``msds`` command and option, from its argparse parser
  (:mod:`cli_reference`);
* ``<!-- msds:api -->``: a mkdocstrings block per name of the public API
  (:mod:`api_reference`).

The project's code is imported from the folder that holds ``mkdocs.yml`` (put first on
``sys.path`` for the build), so a work tree documents its own code.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

HOOKS = Path(__file__).resolve().parent
ROOT = HOOKS.parents[1]


def _project_first() -> None:
    """This tree's code and the hooks' modules first on ``sys.path`` (MkDocs restores
    ``sys.path`` after loading a hook, so this runs at each event that imports)."""
    for folder in (str(HOOKS), str(ROOT)):
        if sys.path[:2].count(folder) == 0:
            if folder in sys.path:
                sys.path.remove(folder)
            sys.path.insert(0, folder)


_project_first()
from api_reference import api_reference  # noqa: E402
from cli_reference import cli_reference  # noqa: E402
from file_keys import key_table, model_keys, scenario_keys  # noqa: E402


def _cli() -> str:
    from scenarios.cli.parsers import build_parser

    return cli_reference(build_parser())


#: marker -> what replaces it
GENERATORS = {
    "<!-- msds:scenario-keys -->": lambda: key_table(scenario_keys()),
    "<!-- msds:model-keys -->": lambda: key_table(model_keys(), reference=True),
    "<!-- msds:cli -->": _cli,
    "<!-- msds:api -->": lambda: api_reference(ROOT / "scenarios" / "__init__.py"),
}


def on_config(config: Any, **_: Any) -> Any:
    """Put this tree's code first for the build (mkdocstrings reads it from ``paths``)."""
    _project_first()
    return config


def on_page_markdown(markdown: str, page: Any, **_: Any) -> str:
    """Replace every marker line of a page by its generated Markdown."""
    _project_first()
    for marker, generate in GENERATORS.items():
        if marker in markdown:
            markdown = markdown.replace(marker, generate())
    return markdown
