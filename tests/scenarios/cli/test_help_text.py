"""Every ``msds`` command's ``--help`` names each option's unit and default.

The rule, for every argument of every (nested) sub-command except ``-h/--help`` and
``--version``: its help ends with one parenthetical clause,

* ``(default: X)`` or ``(UNIT; default: X)``: what happens when it is omitted (a value,
  "the scenario's", ...); a flag (``store_true``) says what it turns on and ends with
  ``(default: off)`` or ``(default: off, what happens then)``;
* ``(required)`` or ``(UNIT; required)`` for an argument that must be given;

the unit is one of :data:`UNITS`, and it is there (and matches) whenever the argument's
name ends in a unit suffix (``--idle-s``, ``--amplitude-m``) or its type is float. A
default given to argparse is the value the help names.
"""

from __future__ import annotations

import argparse
import math
import re

import pytest

from scenarios.cli.main import build_parser, main

#: The units a help may name: SI units, and the countable ones.
UNITS = frozenset({"m", "N", "A", "s", "rad/s", "Hz", "dB", "N/m", "N s/m", "modes",
                   "processes"})
#: name suffix -> the unit it means (longest first: ``_rad_s`` before ``_s``)
SUFFIX_UNITS = (("_rad_s", "rad/s"), ("_hz", "Hz"), ("_db", "dB"), ("_m", "m"),
                ("_n", "N"), ("_a", "A"), ("_s", "s"))
_NOT_OPTIONS = (argparse._HelpAction, argparse._VersionAction, argparse._SubParsersAction)


def _parsers(parser: argparse.ArgumentParser, prog: str = "msds"):
    """(command, parser) for the parser and every sub-parser below it."""
    yield prog, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, child in action.choices.items():
                yield from _parsers(child, f"{prog} {name}")


def _arguments():
    """(command, action) of every argument the rule applies to."""
    for prog, parser in _parsers(build_parser()):
        for action in parser._actions:
            if not isinstance(action, _NOT_OPTIONS):
                yield prog, action


def _name(action: argparse.Action) -> str:
    return max(action.option_strings, key=len) if action.option_strings else action.dest


def _last_clause(text: str) -> str | None:
    """The text of the parenthetical clause that ends ``text`` (nested brackets kept)."""
    if not text.endswith(")"):
        return None
    depth = 0
    for k in range(len(text) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(text[k], 0)
        if depth == 0:
            return text[k + 1:-1]
    return None


def _required(action: argparse.Action) -> bool:
    if action.option_strings:
        return action.required
    return action.nargs in (None, "+")  # argparse calls a bare nargs="*" required too


def _expected_unit(action: argparse.Action) -> str | None:
    """The unit the argument's name or type says it has (None: no unit required)."""
    for suffix, unit in SUFFIX_UNITS:
        if action.dest.endswith(suffix):
            return unit
    return "" if action.type is float else None  # "": some unit of UNITS


def _problems(action: argparse.Action) -> list[str]:
    """What is wrong with one argument's help (empty: nothing)."""
    text = action.help or ""
    if not text.strip() or text == argparse.SUPPRESS:
        return ["no help"]
    clause = _last_clause(text)
    if clause is None or not text[:-len(clause) - 2].strip():
        return [f"does not end with a '(...; default: ...)' clause after the text: {text!r}"]
    unit, _, tail = clause.rpartition("; ")
    problems = []
    if _required(action):
        if tail != "required":
            problems.append(f"is required, its clause must be '(required)': ({clause})")
    elif not tail.startswith("default: ") or tail == "default: ":
        problems.append(f"clause is not 'default: X' or 'UNIT; default: X': ({clause})")
    if isinstance(action, argparse._StoreTrueAction) and not (
            tail == "default: off" or tail.startswith("default: off, ")):
        problems.append(f"a flag's clause must be '(default: off)': ({clause})")
    if unit and unit not in UNITS:
        problems.append(f"unit {unit!r} is not one of {sorted(UNITS)}")
    expected = _expected_unit(action)
    if expected is not None and not unit:
        problems.append(f"names no unit (expected {expected or 'one of UNITS'}): ({clause})")
    elif expected and unit != expected:
        problems.append(f"unit {unit!r}, but the name says {expected!r}")
    given = action.default
    if given not in (None, False, argparse.SUPPRESS) and tail.startswith("default: "):
        said = tail.removeprefix("default: ").split()[0].rstrip(",;")
        if isinstance(given, int | float):
            try:
                agrees = math.isclose(float(said), float(given), rel_tol=1e-12)
            except ValueError:
                agrees = False
        else:
            agrees = said == str(given)
        if not agrees:
            problems.append(f"argparse default {given!r}, the help says {said!r}")
    return problems


def test_the_walk_finds_every_command_and_their_options():
    commands = {prog for prog, _ in _parsers(build_parser())}
    assert {"msds run", "msds sweep", "msds paper", "msds sensitivity", "msds build",
            "msds fem", "msds fem table", "msds fem check", "msds fem compare",
            "msds modes", "msds controller-server"} <= commands
    names = {(prog, _name(a)) for prog, a in _arguments()}
    assert ("msds fem compare", "--write-model") in names
    assert ("msds sensitivity", "--omega-inner-rad-s") in names
    assert ("msds", "--debug") in names and ("msds run", "scenario") in names
    assert len(names) > 60


def test_every_option_names_its_unit_and_default():
    found = [f"{prog} {_name(a)}: {p}" for prog, a in _arguments() for p in _problems(a)]
    assert found == []


def test_every_command_has_a_one_line_help_and_a_description():
    for prog, parser in _parsers(build_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                helps = {c.dest: c.help for c in action._choices_actions}
                assert set(helps) == set(action.choices), prog
                assert all(h and "\n" not in h for h in helps.values()), (prog, helps)
        assert parser.description not in (None, ""), prog


@pytest.mark.parametrize(("help_text", "dest", "kind", "expected"), [
    ("inner speed (rad/s; default: the scenario's)", "omega_inner_rad_s", float, []),
    ("inner speed (default: the scenario's)", "omega_inner_rad_s", float,
     ["names no unit (expected rad/s): (default: the scenario's)"]),
    ("inner speed (s; default: 3)", "omega_inner_rad_s", float,
     ["unit 's', but the name says 'rad/s'"]),
    ("a length (furlongs; default: 3)", "length", float,
     ["unit 'furlongs' is not one of " + str(sorted(UNITS))]),
    ("inner speed, default the scenario's", "omega_inner_rad_s", None,
     ["does not end with a '(...; default: ...)' clause after the text: "
      "\"inner speed, default the scenario's\""]),
    ("(default: 3)", "count", int, ["does not end with a '(...; default: ...)' clause "
                                    "after the text: '(default: 3)'"]),
])
def test_the_rule_catches_a_missing_or_wrong_unit(help_text, dest, kind, expected):
    action = argparse.Action(["--" + dest.replace("_", "-")], dest, type=kind,
                             help=help_text)
    assert _problems(action) == expected


def test_the_rule_catches_a_default_the_help_does_not_name():
    action = argparse.Action(["--idle-s"], "idle_s", type=float, default=10.0,
                             help="silence (s; default: 20)")
    assert _problems(action) == ["argparse default 10.0, the help says '20'"]
    flag = argparse._StoreTrueAction(["--json"], "json", help="print JSON (default: no)")
    assert _problems(flag) == ["a flag's clause must be '(default: off)': (default: no)"]


def test_every_help_renders(capsys):
    """``msds ... --help`` of every command prints (a stray ``%`` would break it) and
    exits 0; what it prints names the defaults."""
    for prog, parser in _parsers(build_parser()):
        with pytest.raises(SystemExit) as done:
            main([*prog.split()[1:], "--help"])
        assert done.value.code == 0
        text = capsys.readouterr().out
        assert text.split("\n", 1)[0][:len(f"usage: {prog}")] == f"usage: {prog}"
        if any(not isinstance(a, _NOT_OPTIONS) for a in parser._actions):
            assert re.search(r"default: |required\)", text) is not None, prog
