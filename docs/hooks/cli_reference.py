"""The ``msds`` command line as Markdown, read from its argparse parser.

:func:`cli_reference` walks the parser of :mod:`scenarios.cli.main` (every command and
sub-command) and writes, per command, its help line, its usage and a table of its
arguments: name, meaning, choices and default. The anchors are ``msds-<command>``
(``msds-fem-check`` for a sub-command).
"""

from __future__ import annotations

import argparse

__all__ = ["cli_reference", "commands"]

#: Width of the usage lines (characters).
USAGE_WIDTH = 88


def _subparsers(parser: argparse.ArgumentParser) -> argparse._SubParsersAction | None:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action
    return None


def commands(parser: argparse.ArgumentParser, help_text: str = ""
             ) -> list[tuple[argparse.ArgumentParser, str]]:
    """(parser, its one-line help) of a parser and every command below it, depth first."""
    found = [(parser, help_text)]
    sub = _subparsers(parser)
    if sub is not None:
        helps = {a.dest: a.help or "" for a in sub._choices_actions}
        for name, child in sub.choices.items():
            found += commands(child, helps.get(name, ""))
    return found


def _usage(parser: argparse.ArgumentParser) -> str:
    formatter = parser.formatter_class(prog=parser.prog, width=USAGE_WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return formatter.format_help().strip()


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _name(action: argparse.Action) -> str:
    if action.option_strings:
        metavar = ""
        if action.nargs != 0:
            metavar = " " + (action.metavar or action.dest.upper())
            metavar += " ..." if action.nargs in ("+", "*") else ""
        return ", ".join(f"`{s}{metavar}`" for s in action.option_strings)
    return f"`{action.metavar or action.dest.upper()}`" + (
        " ..." if action.nargs in ("+", "*") else "")


def _default(action: argparse.Action) -> str:
    if action.nargs == 0 or action.default in (None, argparse.SUPPRESS, [], ()):
        return ""
    return f"`{action.default}`"


def _arguments(parser: argparse.ArgumentParser) -> list[str]:
    formatter = parser._get_formatter()
    rows = []
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction | argparse._SubParsersAction):
            continue
        meaning = formatter._expand_help(action) if action.help else ""
        if action.required and action.option_strings:
            meaning = f"(required) {meaning}"
        choices = ", ".join(f"`{c}`" for c in action.choices) if action.choices else ""
        rows.append(f"| {_name(action)} | {_cell(meaning)} | {choices} | {_default(action)} |")
    if not rows:
        return []
    return ["| Argument | Meaning | Choices | Default |", "|---|---|---|---|", *rows]


def cli_reference(parser: argparse.ArgumentParser) -> str:
    """Markdown of every command of ``parser``: a section each, top level first."""
    out: list[str] = []
    for command, help_text in commands(parser):
        words = command.prog.split()
        level = "#" * min(len(words) + 1, 4)
        anchor = "-".join(words)
        out += ["", f"{level} `{command.prog}` {{#{anchor}}}", ""]
        summary = help_text or command.description or ""
        if summary:
            summary = _cell(summary[0].upper() + summary[1:]).replace("``", "`")
            out += [summary if summary.endswith(".") else summary + ".", ""]
        out += ["```text", _usage(command), "```", ""]
        arguments = _arguments(command)
        out += [*arguments, ""] if arguments else []
        sub = _subparsers(command)
        if sub is not None:
            out += ["Commands: " + ", ".join(
                f"[`{name}`](#{anchor}-{name})" for name in sub.choices) + ".", ""]
    return "\n".join(out) + "\n"
