"""``from scenarios import sweep``: the sweep of ``msds sweep`` from Python; each point is
the run of the scenario with that value (compared with :func:`scenarios.run`)."""

from __future__ import annotations

import csv

import pytest

from scenarios import run, sweep
from scenarios.runs.scenario_file import load_scenario
from scenarios.sweeps.point import scenario_with
from tests.scenarios.scenario_builders import scenario_file_from


@pytest.fixture(scope="module")
def short_scenario(tmp_path_factory):
    return scenario_file_from(tmp_path_factory.mktemp("sweep"), [
        ("stop_time_s = 3.0", "stop_time_s = 0.6"),
        ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')], name="short.toml")


def test_a_sweep_point_is_the_run_of_the_scenario_with_that_value(short_scenario, tmp_path):
    done = sweep(short_scenario, "load.force_n", [0.0, 150.0], out_dir=tmp_path / "sweep",
                 workers=1)
    assert list(done.records) == ["load.force_n=0__linear", "load.force_n=150__linear"]
    assert done.ran == 2 and done.skipped == 0 and done.failed == []
    with done.table.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2
    point = done.records["load.force_n=150__linear"]["result"]
    alone = run(scenario_with(load_scenario(short_scenario), {"load.force_n": 150.0}),
                tmp_path / "alone", backend="native")["linear"].summary
    assert point["verdict"] == alone["verdict"]
    assert point["probes"] == alone["analysis"]["probes"]  # the same run, reduced
    again = sweep(short_scenario, "load.force_n", [0.0, 150.0], out_dir=tmp_path / "sweep",
                  workers=1)
    assert again.ran == 0 and again.skipped == 2  # resumed from points/


def test_a_bad_field_is_refused_before_any_point(short_scenario, tmp_path):
    with pytest.raises(ValueError, match="load.nothing"):
        sweep(short_scenario, "load.nothing", [1.0], out_dir=tmp_path / "s")
    assert not (tmp_path / "s").exists()
