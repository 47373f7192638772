"""The public Python API: ``from scenarios import run`` gives what ``msds run`` writes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import scenarios
from scenarios import ModelResult, RunResult, load_scenario, run
from tests.scenarios.scenario_builders import scenario_from

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def result(tmp_path_factory) -> RunResult:
    out = tmp_path_factory.mktemp("api") / "run"
    return run(scenario_from(stop_time_s=0.02), out, backend="native")


def test_run_returns_what_the_folder_holds(result):
    model = result["linear"]
    assert isinstance(model, ModelResult) and list(result.models) == ["linear"]
    on_disk = json.loads((result.out_dir / "linear" / "summary.json").read_text())
    assert model.summary == on_disk
    assert result.summary == json.loads((result.out_dir / "summary.json").read_text())
    # the arrays are the record the CSV holds (repr: exact)
    table = np.loadtxt(result.out_dir / "linear" / "timeseries.csv", delimiter=",",
                       skiprows=1)
    header = (result.out_dir / "linear" / "timeseries.csv").read_text().splitlines()[0]
    columns = [c.rsplit(" (", 1)[0] for c in header.split(",")]
    assert_array_equal(table[:, 0], model.t_s)
    k = columns.index("rotor.x_disk1")
    assert_array_equal(table[:, k], model.channel("rotor.x_disk1"))
    assert model.unit("rotor.x_disk1") == "m"
    assert model.t_s.size == 801 and model.summary["steps"] == 800
    assert not result.interrupted


def test_files_are_the_manifests_and_exist(result):
    files = result.files
    assert result.out_dir / "linear" / "timeseries.csv" in files
    assert all(p.is_file() for p in files)
    assert sorted(p.relative_to(result.out_dir).as_posix() for p in files) == sorted(
        json.loads((result.out_dir / "msds-results.json").read_text())["files"])


def test_unknown_names_are_one_line_naming_what_there_is(result):
    with pytest.raises(KeyError, match="no run of AMB model 'nmcm'; ran: linear"):
        result["nmcm"]
    with pytest.raises(KeyError, match="no channel 'rotor.nothing'; recorded: "):
        result["linear"].channel("rotor.nothing")
    with pytest.raises(AttributeError, match="the public API is: .*load_scenario.*run"):
        scenarios.simulate  # noqa: B018


def test_to_pandas_says_pandas_is_not_installed(result, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # absent, whatever this machine has
    with pytest.raises(ImportError, match="needs pandas, which msds does not install"):
        result["linear"].to_pandas()


def test_to_pandas_holds_every_channel_when_pandas_is_there(result):
    pd = pytest.importorskip("pandas")
    frame = result["linear"].to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert_array_equal(frame["rotor.x_disk1"].to_numpy(), result["linear"].channel(
        "rotor.x_disk1"))
    assert frame.attrs["units"]["rotor.x_disk1"] == "m"


def test_run_takes_a_file_and_load_scenario_reads_the_default():
    assert load_scenario(None).info.name == load_scenario(
        ROOT / "scenarios" / "fig10_loaded.toml").info.name


def test_importing_scenarios_loads_nothing_heavy():
    code = ("import sys, scenarios; print(sorted(m for m in sys.modules if m.startswith("
            "('scenarios.', 'fmus', 'numpy'))))")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=60, check=True)
    assert done.stdout.strip() == "[]"
