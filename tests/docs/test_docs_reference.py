"""The generated reference pages cannot drift from the code.

Every field of the records a scenario or model file fills is a documented key with a
unit and a meaning; a number's unit agrees with the unit its name ends with; every key of
the shipped scenario and model files is documented; every command and option of ``msds``
and every name of the public API is on its page.
"""

from __future__ import annotations

import argparse
import dataclasses
import tomllib
import typing
from pathlib import Path

import pytest

from tests.docs.conftest import ROOT

SCENARIO_FILES = sorted((ROOT / "scenarios").glob("*.toml"))
MODEL_FILES = sorted((ROOT / "fmus" / "model_data").glob("*.toml"))


def _path(table: str) -> str:
    """``[[rotor.disks]]`` -> ``rotor.disks``; ``[units.<name>] (over UDP)`` -> ``units.<name>``."""
    return "" if table.startswith("(") else table.split(" ")[0].strip("[]")


def _written_keys(data: dict, documented_tables: set[tuple[str, str]], path: str = ""
                  ) -> set[tuple[str, str]]:
    """(table path, key) of every key in a parsed TOML file; the tables of free-form
    keys (``variables``, ``parameters``) count as one key."""
    found = set()
    for key, value in data.items():
        if isinstance(value, dict) and (path, key) not in documented_tables:
            sub = "units.<name>" if path == "units" else f"{path}.{key}".strip(".")
            found |= _written_keys(value, documented_tables, sub)
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for entry in value:
                found |= _written_keys(entry, documented_tables, f"{path}.{key}".strip("."))
        elif path != "units":
            found.add((path, key))
    return found


def _fields(cls: type, skip: tuple[str, ...] = ()) -> set[str]:
    """The leaf fields (not nested records) of a record."""
    hints = typing.get_type_hints(cls)
    names = set()
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        args = typing.get_args(tp)
        nested = dataclasses.is_dataclass(tp) or (args and dataclasses.is_dataclass(args[0]))
        if f.init and f.name not in skip and not nested:
            names.add(f.name)
    return names


@pytest.fixture
def scenario_keys(hooks):
    return hooks("file_keys").scenario_keys()


@pytest.fixture
def model_keys(hooks):
    return hooks("file_keys").model_keys()


def test_every_scenario_record_field_is_a_documented_key(scenario_keys):
    from scenarios.cosim.system.description import UnitSpec
    from scenarios.cosim.udp.link_settings import UDPControllerSettings
    from scenarios.runs.scenario_file import _TABLES

    for table, cls in _TABLES.items():
        documented = {k.key for k in scenario_keys if k.table == f"[{table}]"}
        assert documented == _fields(cls), table
    units = {k.key for k in scenario_keys if k.table == "[units.<name>]"}
    assert units == _fields(UnitSpec, skip=("name", "udp"))
    udp = {k.key for k in scenario_keys if "UDP" in k.table}
    assert udp == {"udp"} | {f"udp_{n}" for n in _fields(UDPControllerSettings,
                                                             skip=("host", "port"))}


def test_every_model_record_field_is_a_documented_key(model_keys):
    from amb_nmcm.parameters import AMBParameters, NMCMGeometry, SteelBHCurve
    from controller.parameters import PIDParameters
    from rotor_fe.parameters import (
        InterShaftBearing,
        OperatingPoint,
        RigidDisk,
        RotorModel,
        Shaft,
        ShaftMaterial,
        Unbalance,
    )

    records = {"operation": OperatingPoint, "rotor": RotorModel, "rotor.material": ShaftMaterial,
               "rotor.inner_shaft": Shaft, "rotor.outer_shaft": Shaft,
               "rotor.inter_shaft_bearing": InterShaftBearing, "rotor.disks": RigidDisk,
               "rotor.journals": RigidDisk, "rotor.unbalances": Unbalance, "amb": AMBParameters,
               "amb.geometry": NMCMGeometry, "amb.steel": SteelBHCurve,
               "controller": PIDParameters}
    tables = {_path(k.table) for k in model_keys} - {""}
    assert tables == set(records)
    for table, cls in records.items():
        documented = {k.key for k in model_keys if _path(k.table) == table}
        assert documented == _fields(cls, skip=("name",) if cls is Shaft else ()), table


def test_every_key_has_a_unit_and_a_meaning(scenario_keys, model_keys, hooks):
    record_docs = hooks("record_docs")
    keys = [*scenario_keys, *model_keys]
    assert [k.record for k in keys if not k.meaning.strip()] == []
    assert [k.record for k in keys if not k.unit.strip()] == []
    named = {k.record: record_docs.unit_of_name(k.key) for k in keys}
    assert [(k.record, k.unit, named[k.record]) for k in keys
            if k.quantity and named[k.record] is not None
            and not record_docs.same_unit(k.unit, named[k.record])] == []


def test_a_shaft_name_is_not_a_model_file_key(tmp_path: Path):
    """The generator leaves ``Shaft.name`` out: the loader sets it from the table's name."""
    from fmus.model_data.model import load_model
    from fmus.model_data.records import DEFAULT_MODEL_FILE, ModelFileError

    model = tmp_path / "named.toml"
    model.write_text(f'base = "{DEFAULT_MODEL_FILE}"\n[rotor.inner_shaft]\nname = "inner"\n')
    with pytest.raises(ModelFileError, match="inner_shaft.name: unknown key"):
        load_model(model)


def _undocumented(path: Path, keys) -> tuple[int, set]:
    """(how many keys the file writes, those of them no generated row documents)."""
    documented = {(_path(k.table), k.key) for k in keys}
    written = _written_keys(tomllib.loads(path.read_text()), documented)
    return len(written), written - documented


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=lambda p: p.name)
def test_every_key_of_a_shipped_scenario_file_is_documented(path: Path, scenario_keys):
    n_written, undocumented = _undocumented(path, scenario_keys)
    assert n_written > 0
    assert undocumented == set()


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: p.name)
def test_every_key_of_a_shipped_model_file_is_documented(path: Path, model_keys):
    n_written, undocumented = _undocumented(path, model_keys)
    assert n_written > 0
    assert undocumented == set()


def test_the_reference_values_are_the_reference_models(model_keys):
    by_key = {(k.table, k.key): k.reference for k in model_keys}
    assert by_key[("[amb]", "air_gap_m")] == "0.002"
    assert by_key[("[rotor]", "rayleigh_beta_s")] == "5e-7"
    assert by_key[("[[rotor.disks]]", "name")] == '"disk1", "disk2", "disk3", "disk4"'


def test_unit_in_takes_the_first_parenthesised_unit(hooks):
    unit_in = hooks("record_docs").unit_in
    assert unit_in("Inner rotor speed omega_i (rad/s).") == "rad/s"
    assert unit_in("Amplitude (m, displacement equivalent), > 0.") == "m"
    assert unit_in("Global nodes it joins (one on each rotor).") is None
    assert unit_in("Frequency (Hz), in (0, 1/(2 h)).") == "Hz"
    assert unit_in("Radial viscous damping (N s/m).") == "N s/m"
    assert unit_in("Models (``\"nmcm\"``, ``\"linear\"``).") is None


def test_the_cli_page_names_every_command_and_option(hooks):
    from scenarios.cli.parsers import build_parser

    reference = hooks("cli_reference")
    parser = build_parser()
    page = reference.cli_reference(parser)
    commands = reference.commands(parser)
    assert len(commands) >= 14
    for command, _ in commands:
        assert f"`{command.prog}` {{#{command.prog.replace(' ', '-')}}}" in page
        for action in command._actions:
            if isinstance(action, argparse._HelpAction | argparse._SubParsersAction):
                continue
            for option in action.option_strings:
                assert f"`{option}" in page, (command.prog, option)


def test_the_api_page_documents_every_public_name(hooks):
    import scenarios

    names = hooks("api_reference").public_api(ROOT / "scenarios" / "__init__.py")
    assert sorted(names) == scenarios.__all__
    page = hooks("api_reference").api_reference(ROOT / "scenarios" / "__init__.py")
    for name, module in names.items():
        assert f"::: {module}.{name}\n" in page
