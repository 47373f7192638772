"""The README: short, no development log, every link resolves, and it agrees with the code.

What it promises is checked against what it describes: the sub-commands in its table are
those of the ``msds`` parser, the public API it lists is :data:`scenarios.__all__`, and its
test command installs the extras ``.ci/run`` installs.
"""

from __future__ import annotations

import re
from pathlib import Path

import scenarios
from scenarios.cli.parsers import build_parser

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _subcommands() -> set[str]:
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return set(sub.choices)


def test_the_readme_is_at_most_200_lines():
    assert len(README.splitlines()) <= 200


def test_the_readme_names_no_issue_numbers():
    assert re.findall(r"(?i)\bissues?\s*#?\d+", README) == []


def test_every_relative_link_of_the_readme_resolves():
    missing = [target for target in LINK.findall(README)
               if "://" not in target and not target.startswith("#")
               and not (ROOT / target.split("#")[0]).exists()]
    assert missing == []


def test_the_commands_table_lists_every_subcommand_and_no_other():
    table = set(re.findall(r"^\| `msds ([a-z-]+)", README, flags=re.MULTILINE))
    assert table == _subcommands()


def test_the_readme_lists_the_public_api():
    paragraph = README.split("is the public API:")[1].split("(")[0]
    assert set(re.findall(r"`(\w+)`", paragraph)) == set(scenarios.__all__)


def test_the_test_command_installs_what_ci_installs():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    ci_extras = re.search(r'pip install --quiet -e "\.\[([a-z,]+)\]"', ci).group(1)
    readme_extras = re.search(r'pip install -q -e "\.\[([a-z,]+)\]" && '
                              r"\.venv/bin/python -m pytest", README).group(1)
    assert readme_extras == ci_extras


def test_the_docs_give_the_same_set_up_commands():
    getting_started = (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8")
    block = README[README.index("```bash\n# 1."):README.index("```\n\nCommand 1")]
    assert block in getting_started
