"""Issue 12's reproductions: bad values refused at read, true results folders, interrupts.

Each test is one row of the issue's table (or one of its poor cases), reproduced as a
user would: through ``msds run``.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fmus.model_data.records import DEFAULT_MODEL_FILE
from scenarios.analysis import run_figures
from scenarios.cli.main import main
from tests.scenarios.scenario_builders import scenario_file_from

ROOT = Path(__file__).resolve().parents[3]
ONE_MODEL = ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')


def _case(tmp_path: Path, changes: list[tuple[str, str]], name: str = "case.toml") -> Path:
    return scenario_file_from(tmp_path, changes, name=name)


def _run(path: Path, out: Path) -> int:
    return main(["run", str(path), "--backend", "native", "--out", str(out), "--no-progress"])


@pytest.mark.parametrize(("change", "message"), [
    (("ramp_time_s = 0.2", "ramp_time_s = nan"), "load.ramp_time_s: expected a finite number"),
    (("start_time_s = 0.0", "start_time_s = nan"), "load.start_time_s: expected a finite number"),
    (("omega_inner_rad_s = 200.0", "omega_inner_rad_s = inf"),
     "operation.omega_inner_rad_s: expected a finite number"),
    (("speed_ratio = 1.2", "speed_ratio = nan"), "operation.speed_ratio: expected a finite"),
    (("step_s = 2.5e-5", "step_s = 2.5e-5\nnewmark_gamma = 0.4"),
     "newmark_gamma must be >= 0.5"),
    (("stop_time_s = 3.0", "stop_time_s = 1.5e-4"),
     "output_interval_s = 0.0002 is longer than stop_time_s = 0.00015"),
])
def test_a_bad_value_is_refused_when_the_file_is_read(tmp_path, capsys, change, message):
    changes = [change, ONE_MODEL]
    if "1.5e-4" in change[1]:
        changes.append(("output_interval_s = 1.0e-4", "output_interval_s = 2.0e-4"))
    path = _case(tmp_path, changes)
    out = tmp_path / "out"
    assert _run(path, out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err and "case.toml" in err
    assert not out.exists()


@pytest.mark.parametrize(("change", "message"), [
    (("sample_time_s = 2.5e-5", "sample_time_s = 3.0e-5"),
     "case.toml: controller.sample_time_s: T_s = 3e-05 s is not a whole multiple of "
     "simulation.step_s = 2.5e-05 s; expected T_s = n h"),
    (("derivative_filter_time_constant_s = 5.3e-5",
      "derivative_filter_time_constant_s = 5.0e-6"),
     "case.toml: controller: derivative_filter_time_constant_s = 5e-06 s puts the "
     "derivative's cut-off 1/(2 pi tau) = 3.183e+04 Hz at or above the Nyquist frequency"),
])
def test_a_board_it_cannot_run_is_refused_in_one_line(tmp_path, capsys, change, message):
    """A sample time the master cannot step, a derivative cut-off above Nyquist."""
    out = tmp_path / "out"
    assert _run(_case(tmp_path, [change, ONE_MODEL]), out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not out.exists()


@pytest.mark.parametrize(("value", "message"), [
    ("-1.0e-7", "damped.toml: rotor: rayleigh_beta_s must be >= 0, got -1e-07"),
    ("nan", "damped.toml: rotor: rayleigh_beta_s must be a finite number, got nan"),
])
def test_a_bad_rotor_damping_is_refused_in_one_line(tmp_path, capsys, value, message):
    model = tmp_path / "damped.toml"
    text = DEFAULT_MODEL_FILE.read_text()
    assert "rayleigh_beta_s = 5.0e-7" in text
    model.write_text(text.replace("rayleigh_beta_s = 5.0e-7", f"rayleigh_beta_s = {value}"))
    path = _case(tmp_path, [ONE_MODEL])
    path.write_text(path.read_text().replace(f'model = "{DEFAULT_MODEL_FILE}"',
                                             f'model = "{model}"'))
    out = tmp_path / "out"
    assert _run(path, out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not out.exists()


def test_a_step_longer_than_the_stop_time_is_refused(tmp_path, capsys):
    text = [("step_s = 2.5e-5", "step_s = 1.0"), ("stop_time_s = 3.0", "stop_time_s = 0.3"),
            ("output_interval_s = 1.0e-4", "output_interval_s = 1.0"), ONE_MODEL]
    assert _run(_case(tmp_path, text), tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert "simulation: step_s = 1.0 is longer than stop_time_s = 0.3" in err


@pytest.mark.parametrize("change", [("force_n = 200.0", "force_n = 1e30"),
                                    ("omega_inner_rad_s = 200.0", "omega_inner_rad_s = 1e9")])
def test_an_absurd_load_or_speed_ends_in_touchdown_not_failed(tmp_path, capsys, change):
    path = _case(tmp_path, [change, ("stop_time_s = 3.0", "stop_time_s = 0.02"),
                            ("ramp_time_s = 0.2", "ramp_time_s = 0.0"), ONE_MODEL])
    out = tmp_path / "out"
    assert _run(path, out) == 0
    summary = json.loads((out / "linear" / "summary.json").read_text())
    assert summary["verdict"]["status"] == "touchdown"
    captured = capsys.readouterr()
    assert "touchdown at t = " in captured.out
    warning = (r"msds run: warning: case\.toml: load\.force_n = 1e\+30 N is beyond what the "
               r"three bearings carry at the current limit, about \d+ N" if "force" in change[1]
               else r"msds run: warning: case\.toml: operation\.omega_inner_rad_s = 1e\+09 "
                    r"rad/s is beyond 2000 rad/s")
    assert re.search(warning, captured.err) is not None, captured.err


def test_a_run_replaces_an_earlier_run_whole(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "nmcm").mkdir(parents=True)  # an earlier run of another scenario
    (out / "nmcm" / "summary.json").write_text('{"verdict": {"status": "stable"}}')
    (out / "summary.json").write_text('{"nmcm": {}}')
    (out / "msds-results.json").write_text(json.dumps(  # written by msds: its manifest
        {"written_by": "msds", "files": ["nmcm/summary.json", "summary.json"]}))
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.05"), ONE_MODEL])
    assert _run(path, out) == 0
    assert sorted(p.name for p in out.iterdir()) == ["linear", "msds-results.json",
                                                     "summary.json"]
    assert set(json.loads((out / "summary.json").read_text())) == {"linear"}
    assert not list(tmp_path.glob(".out.*"))  # no partial or old folder left
    printed = capsys.readouterr().out
    written = json.loads((out / "linear" / "summary.json").read_text())["figures"]
    assert f"wrote {out}/linear/: timeseries.csv, summary.json, {', '.join(written)}" in printed
    assert all((out / "linear" / name).is_file() for name in written)


def test_an_out_path_that_is_a_file_is_one_line_and_exit_2(tmp_path, capsys):
    out = tmp_path / "out"
    out.write_text("not a folder")
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.01"), ONE_MODEL])
    assert _run(path, out) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"msds: error: --out {out}: is a file; expected a folder"
    assert out.read_text() == "not a folder"


def test_a_directory_or_undecodable_file_as_scenario_is_one_line(tmp_path, capsys):
    assert main(["run", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"msds: error: {tmp_path}: is a directory; expected a scenario file (.toml)"
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b'[scenario]\nname = "x\xff"\n')
    assert main(["run", str(bad), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"{bad}: not UTF-8 text at byte 20" in err


def test_a_figure_that_cannot_be_drawn_is_skipped_and_named(tmp_path, capsys, monkeypatch):
    def broken(*args, **kwargs):
        raise ValueError("Axis limits cannot be NaN or Inf")

    monkeypatch.setattr(run_figures, "plot_orbits", broken)
    out = tmp_path / "out"
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.4"), ONE_MODEL])
    assert _run(path, out) == 0
    summary = json.loads((out / "linear" / "summary.json").read_text())
    assert summary["figures_skipped"] == {
        "orbits.png": "ValueError: Axis limits cannot be NaN or Inf"}
    assert "orbits.png" not in summary["figures"] and "disk1_spectrum.png" in summary["figures"]
    assert not (out / "linear" / "orbits.png").exists()
    assert "warning: orbits.png not drawn (ValueError: Axis limits" in capsys.readouterr().out


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_keeps_what_it_computed(tmp_path, sig, status):
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 300.0"),
                            ("output_interval_s = 1.0e-4", "output_interval_s = 1.0e-3")])
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "scenarios.cli.main", "run", str(path),
                             "--backend", "native", "--out", str(out), "--no-progress"],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        deadline = time.monotonic() + 120.0
        while not list(tmp_path.glob(".out.partial-*")) and time.monotonic() < deadline:
            time.sleep(0.2)  # the run has started writing aside
        time.sleep(3.0)  # let it compute a little
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == status
    summary = json.loads((out / "nmcm" / "summary.json").read_text())
    assert summary["verdict"]["status"] == "interrupted"
    assert 0.0 < summary["simulated_time_s"] < 300.0
    assert set(json.loads((out / "summary.json").read_text())) == {"nmcm"}  # linear not run
    rows = (out / "nmcm" / "timeseries.csv").read_text().splitlines()
    assert len(rows) - 1 == round(summary["simulated_time_s"] / 1e-3) + 1
    name = signal.Signals(sig).name
    assert f"msds run: {name}: stopped at t = " in stderr
    assert "points/" not in stderr
    assert "nmcm [native]: interrupted" in stdout


def test_a_run_whose_record_cannot_fit_is_refused_with_the_memory_it_needs(tmp_path, capsys):
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 1.0e6"), ONE_MODEL])
    out = tmp_path / "out"
    assert _run(path, out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "the record of 10000000001 points x 59 channels needs 4470.3 GiB" in err
    assert "more than the 4 GiB limit" in err
    assert not out.exists() and not list(tmp_path.glob(".out.*"))


def test_modes_refuses_a_count_below_one(capsys):
    assert main(["modes", "--count", "-3"]) == 2
    assert capsys.readouterr().err.strip() == (
        "msds: error: --count -3: expected a number of modes >= 1")


SYSTEM_FILE = ROOT / "scenarios" / "systems" / "conventional_msds.toml"


def _system_case(tmp_path: Path, changes: list[tuple[str, str]]) -> Path:
    """A scenario (20 ms, linear law) on an edited copy of the shipped system file."""
    text = SYSTEM_FILE.read_text()
    for old, new in changes:
        assert old in text
        text = text.replace(old, new)
    system = tmp_path / "system.toml"
    system.write_text(text)
    return _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.02"), ONE_MODEL,
                            ('system = ""', f'system = "{system}"')])


@pytest.mark.parametrize(("changes", "message"), [
    ([('[[connections]]\nfrom = "amb3.fx"\nto = ["rotor.fx_amb3"]\n', ""),
      ('[[connections]]\nfrom = "amb3.fy"\nto = ["rotor.fy_amb3"]\n', "")],
     "system.toml: input rotor.fx_amb3 (N) is not connected; connect it, or list it under "
     "[inputs] unconnected to leave it at its start value"),
    ([('from = "rotor.x_amb1"\nto = ["controller.x_amb1", "amb1.x"]',
       'from = "rotor.x_amb1"\nto = ["controller.x_amb1", "amb1.x", "amb2.i_x"]'),
      ('to = ["amb2.i_x", "rotor.i_x_amb2"]', 'to = ["rotor.i_x_amb2"]')],
     "system.toml: connection rotor.x_amb1 (m) -> amb2.i_x (A): the units differ"),
    ([('to = ["amb1.i_x", "rotor.i_x_amb1"]', 'to = ["rotor.i_x_amb1"]'),
      ('from = "amb1.fx"\nto = ["rotor.fx_amb1"]', 'from = "amb1.fx"\nto = ["rotor.fx_amb1", '
                                                   '"amb1.i_x"]')],
     "system.toml: algebraic loop: amb1.fx feeds amb1.i_x, an input of the same unit"),
])
def test_a_bad_system_description_is_refused_before_the_run(tmp_path, capsys, changes, message):
    out = tmp_path / "out"
    assert _run(_system_case(tmp_path, changes), out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not out.exists()


def test_an_input_left_unconnected_on_purpose_runs(tmp_path):
    changes = [('[[connections]]\nfrom = "amb3.fx"\nto = ["rotor.fx_amb3"]\n', ""),
               ('[recording]', '[inputs]\nunconnected = ["rotor.fx_amb3"]\n\n[recording]')]
    out = tmp_path / "out"
    assert _run(_system_case(tmp_path, changes), out) == 0
    assert (out / "linear" / "summary.json").is_file()


def test_a_sweep_of_an_edited_scenario_runs_its_points_again(tmp_path, capsys):
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.1"), ONE_MODEL])
    out = tmp_path / "sweep"
    argv = ["sweep", str(path), "--param", "load.force_n", "--values", "0", "100",
            "--workers", "1", "--out", str(out), "--no-progress"]
    assert main(argv) == 0
    assert "2 points: 2 run, 0 found on disk" in capsys.readouterr().out
    first = json.loads((out / "results.json").read_text())
    text = path.read_text()
    path.write_text(text.replace("omega_inner_rad_s = 200.0", "omega_inner_rad_s = 350.0")
                    .replace("kp = 40.0", "kp = 55.0"))
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "2 points: 2 run, 0 found on disk, 0 failed" in printed
    assert "2 points of an earlier version of the scenario, model, system or code ignored" \
        in printed
    assert len(list((out / "points" / "earlier").glob("*.json"))) == 2
    second = json.loads((out / "results.json").read_text())
    assert {r["result"]["omega_inner_rad_s"] for r in first.values()} == {200.0}
    assert {r["result"]["omega_inner_rad_s"] for r in second.values()} == {350.0}
    assert main(argv) == 0  # unchanged now: both found
    assert "2 points: 0 run, 2 found on disk" in capsys.readouterr().out


def test_a_sweep_into_a_file_is_refused_before_any_point_runs(tmp_path, capsys):
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.1"), ONE_MODEL])
    out = tmp_path / "taken"
    out.write_text("a file")
    argv = ["sweep", str(path), "--param", "load.force_n", "--values", "0", "--out", str(out),
            "--no-progress"]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.err.strip() == f"msds: error: --out {out}: is a file; expected a folder"
    assert "points" not in captured.out and out.read_text() == "a file"  # nothing ran


def test_a_string_for_a_numeric_fmu_parameter_names_it_and_the_file(tmp_path, capsys):
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.01"), ONE_MODEL])
    path.write_text(path.read_text() + '\n[units.controller]\nfmu = "Controller"\n'
                    'role = "controller"\nparameters = { kp = "forty" }\n')
    for backend in ("native", "fmu"):
        assert main(["run", str(path), "--backend", backend, "--out", str(tmp_path / "o"),
                     "--no-progress"]) == 2
        err = capsys.readouterr().err.strip()
        assert err == ("msds: error: case.toml: units.controller.parameters.kp: the FMU's "
                       "Real parameter 'kp' needs a number, got 'forty'")


def test_close_values_get_different_point_keys():
    from scenarios.sweeps.point import point_key

    assert point_key({"load.force_n": 200.0}, "nmcm") == "load.force_n=200__nmcm"
    a = point_key({"controller.kd_s": 0.05000001}, "nmcm")
    b = point_key({"controller.kd_s": 0.05000002}, "nmcm")
    assert a != b and a == "controller.kd_s=0.05000001__nmcm"


def test_sweep_workers_end_when_the_parent_is_killed(tmp_path):
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 300.0"), ONE_MODEL])
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    parent = subprocess.Popen([sys.executable, "-m", "scenarios.cli.main", "sweep", str(path),
                               "--param", "load.force_n", "--values", "0", "100",
                               "--workers", "2", "--out", str(tmp_path / "s"), "--no-progress"],
                              cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)

    def children() -> list[int]:
        found = []
        for task in Path(f"/proc/{parent.pid}/task").glob("*"):
            text = (task / "children").read_text() if (task / "children").exists() else ""
            found += [int(p) for p in text.split()]
        return found

    try:
        deadline = time.monotonic() + 120.0
        workers: list[int] = []
        while len(workers) < 2 and time.monotonic() < deadline:
            time.sleep(0.5)
            workers = [p for p in children()
                       if "spawn_main" in Path(f"/proc/{p}/cmdline").read_text()]
        assert len(workers) >= 2, "the sweep did not start its workers"
        parent.kill()  # kill -9: no cleanup in the parent
        parent.wait(timeout=30)
        deadline = time.monotonic() + 30.0
        while any(Path(f"/proc/{p}").exists() and "spawn_main" in Path(
                f"/proc/{p}/cmdline").read_text() for p in workers) \
                and time.monotonic() < deadline:
            time.sleep(0.5)
        alive = [p for p in workers if Path(f"/proc/{p}").exists()
                 and "spawn_main" in Path(f"/proc/{p}/cmdline").read_text()]
        assert alive == []
    finally:
        parent.kill()
