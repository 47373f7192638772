"""msds sensitivity: the zone table, the files, bad input in one line with exit 2."""

import json

import pytest

from scenarios.cli.main import main
from scenarios.cli.sensitivity_command import parse_frequencies


def test_parse_frequencies_numbers_and_log_ranges():
    assert parse_frequencies(["50", "10:1000:3"]) == (50.0, 10.0, 100.0, 1000.0)
    with pytest.raises(ValueError, match="--frequencies: '0:10:3' is not a frequency"):
        parse_frequencies(["0:10:3"])


def test_model_only_prints_the_zone_table_and_writes_the_files(tmp_path, capsys):
    out = tmp_path / "sens"
    assert main(["sensitivity", "--model-only", "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert text.count("closed-loop spectral radius") == 3
    assert "machine + 1 sample delay" in text
    for axis in ("x_amb1", "y_amb1", "x_amb2", "y_amb2", "x_amb3", "y_amb3"):
        assert axis in text
    summary = json.loads((out / "sensitivity.json").read_text())
    assert [r["axis"] for r in summary["table"]] == ["x_amb1", "y_amb1", "x_amb2", "y_amb2",
                                                     "x_amb3", "y_amb3"]
    for row in summary["table"]:
        assert row["zone"] == row["machine_zone"]
        for name in ("machine", "machine_delay", "cosim_model"):
            assert f"{name}_peak_db" in row and row[f"{name}_stable"] is True
    assert set(summary["linear"]) == {"machine", "machine_delay", "cosim_model"}
    assert summary["measured"] == []
    assert (out / "sensitivity.png").is_file()


@pytest.mark.parametrize(("argv", "message"), [
    (["--axes", "z_amb1"], "--axes: unknown axis 'z_amb1'; expected one or more of x_amb1"),
    (["--frequencies", "20000"], "--frequencies: 20000 Hz is outside (0, 20000) Hz"),
    (["--frequencies", "-3"], "--frequencies: -3 Hz is outside (0, 20000) Hz"),
    (["--amplitude-m", "1e-4"], "--amplitude-m: 0.0001 m saturates the control current: the "
                                "linear model gives"),
    (["--amplitude-m", "0"], "--amplitude-m: expected a number > 0"),
    # X07: the option, the unit and the range named
    *[([f"--omega-inner-rad-s={v}"], f"--omega-inner-rad-s: {w} rad/s is outside the range "
       "the model is meant for; expected a finite speed from -2000 to 2000 rad/s")
      for v, w in (("inf", "inf"), ("nan", "nan"), ("-1e9", "-1000000000.0"))],
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "sens"
    assert main(["sensitivity", *argv, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert err.count("\n") == 1
    assert not out.exists()


@pytest.mark.parametrize(("table", "message"), [
    ('[injection]\naxis = "z_amb1"\n', "injection: axis: unknown axis 'z_amb1'"),
    ('[injection]\naxis = "x_amb1"\nfrequency_hz = 25000.0\n',
     "injection.frequency_hz: 25000 Hz is outside (0, 20000) Hz"),
])
def test_a_bad_injection_table_is_one_line_and_exit_2(tmp_path, capsys, table, message):
    from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE

    scenario = tmp_path / "bad.toml"
    scenario.write_text(DEFAULT_SCENARIO_FILE.read_text() + "\n" + table)
    assert main(["run", str(scenario), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert err.count("\n") == 1


def test_a_measured_point_runs_in_a_worker_process(tmp_path, capsys):
    """One axis, one frequency, one spawned worker: the task pickles and the point is
    recorded (the agreement itself is tested in tests/scenarios/studies)."""
    out = tmp_path / "sens"
    argv = ["sensitivity", "scenarios/fig9_unloaded.toml", "--axes", "y_amb2",
            "--frequencies", "300", "--workers", "1", "--out", str(out), "--no-progress"]
    assert main(argv) == 0
    summary = json.loads((out / "sensitivity.json").read_text())
    assert {m["frequency_hz"] for m in summary["measured"]} >= {300.0}
    assert summary["failed_points"] == {}
    assert summary["table"][0]["max_difference_db_below_1khz"] < 0.5
