"""The msds command: run writes what it says, bad input is one line and exit code 2."""

import json
import zipfile

import pytest

from scenarios.cli.main import main
from tests.scenarios.scenario_builders import scenario_file_from

SUMMARY_KEYS = {"backend", "amb_model", "step_s", "stop_time_s", "omega_inner_rad_s",
                "omega_outer_rad_s", "load", "verdict", "amb_stiffness_at_centre",
                "wall_time_s", "analysis"}
FIGURES = ("disk1_time_history.png", "orbits.png", "disk1_spectrum.png",
           "amb1_vertical_current.png", "force_current.png")


def _scenario(tmp_path, text_changes):
    return scenario_file_from(tmp_path, text_changes)


def test_run_writes_series_summary_and_figures(tmp_path, capsys):
    path = _scenario(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.7"),
                                ('amb_models = ["nmcm", "linear"]', 'amb_models = ["nmcm"]')])
    out = tmp_path / "out"
    assert main(["run", str(path), "--backend", "native", "--out", str(out),
                 "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "nmcm [native]: stable" in printed
    assert str(out) in printed
    folder = out / "nmcm"
    summary = json.loads((folder / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["backend"] == "native" and summary["amb_model"] == "nmcm"
    a = summary["analysis"]
    assert {"x_fi_m", "y_fi_m", "x_fo_m", "y_fo_m"} <= set(a["probes"]["disk4"])
    assert {"amb1_x", "amb3_y"} <= set(a["current_max_run_a"])
    assert all(p["label"] and p["amplitude_m"] >= 0 for p in a["disk1_peaks"]["y"])
    assert set(summary["amb_stiffness_at_centre"]) == {"amb1", "amb2", "amb3"}
    header = (folder / "timeseries.csv").read_text().splitlines()[0]
    assert header.startswith("t (s),operation.omega_inner (rad/s)")
    assert "rotor.y_disk1 (m)" in header and "amb1.fy (N)" in header
    for name in FIGURES:
        assert (folder / name).stat().st_size > 10_000
    assert set(json.loads((out / "summary.json").read_text())) == {"nmcm"}


def test_touchdown_is_printed_written_and_in_the_summary(tmp_path, capsys):
    path = _scenario(tmp_path, [("force_n = 200.0", "force_n = 3000.0"),
                                ("ramp_time_s = 0.2", "ramp_time_s = 0.0"),
                                ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')])
    out = tmp_path / "out"
    assert main(["run", str(path), "--backend", "native", "--out", str(out),
                 "--no-progress"]) == 0
    assert "linear [native]: touchdown - touchdown at t = " in capsys.readouterr().out
    summary = json.loads((out / "linear" / "summary.json").read_text())
    assert summary["verdict"]["status"] == "touchdown"
    assert summary["verdict"]["where"] == "AMB 1"
    rows = (out / "linear" / "timeseries.csv").read_text().splitlines()
    assert 2 < len(rows) < 3000
    assert float(rows[-1].split(",")[0]) == pytest.approx(summary["verdict"]["time_s"])


@pytest.mark.parametrize(("change", "message"), [
    (("stop_time_s = 3.0", "stop_time = 3.0"),
     "case.toml: simulation.stop_time: unknown key; expected one of step_s, stop_time_s, "
     "output_interval_s, coupling, order, rotor_substeps, newmark_gamma, newmark_beta, "
     "touchdown_clearance_ratio, saturation_hold_s, backend"),
    (("kp = 40.0", 'kp = "forty"'), "case.toml: controller.kp: expected a number, got 'forty'"),
    (('coupling = "gauss-seidel"', 'coupling = "newton"'),
     "case.toml: simulation.coupling: expected one of ['gauss-seidel', 'jacobi'], got 'newton'"),
])
def test_bad_scenario_is_one_line_and_exit_code_2(tmp_path, capsys, change, message):
    path = _scenario(tmp_path, [change])
    assert main(["run", str(path), "--backend", "native", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err == f"msds: error: {message}\n"
    assert not (tmp_path / "o").exists()


def test_missing_scenario_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "none.toml")]) == 2
    assert capsys.readouterr().err.endswith("none.toml: scenario file not found\n")


def _bad_fmu(tmp_path, case):
    """An FMU file that ``msds run`` must refuse, by case."""
    path = tmp_path / f"{case}.fmu"
    if case == "not_a_zip":
        path.write_bytes(b"not a zip file")
        return path
    version = "3.0" if case == "fmi3" else "2.0"
    kind = ('<ModelExchange modelIdentifier="Bad"/>' if case == "model_exchange"
            else '<CoSimulation modelIdentifier="Bad"/>')
    xml = (f'<?xml version="1.0" encoding="UTF-8"?><fmiModelDescription fmiVersion="{version}" '
           f'modelName="Bad" guid="{{00000000-0000-0000-0000-000000000001}}" '
           f'instantiationToken="x">{kind}<ModelVariables/><ModelStructure/>'
           '</fmiModelDescription>')
    with zipfile.ZipFile(path, "w") as archive:
        if case != "no_model_description":
            archive.writestr("modelDescription.xml", xml)
        archive.writestr("binaries/win64/Bad.dll", b"\0")
    return path


@pytest.mark.parametrize(("case", "message"), [
    ("not_a_zip", "is not a readable FMU"),
    ("no_model_description", "is not a readable FMU (no valid modelDescription.xml"),
    ("model_exchange", "is not a co-simulation FMU"),
    ("fmi3", "is FMI 3.0; expected FMI 2.0"),
    ("no_linux_binary", "has no binary for this platform (expected binaries/linux64/Bad.so)"),
])
def test_a_bad_fmu_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, case, message):
    fmu = _bad_fmu(tmp_path, case)
    path = _scenario(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.01")])
    path.write_text(path.read_text() + f'\n[units.controller]\nfmu = "{fmu}"\n'
                    'role = "controller"\n')
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err
    assert err.startswith(f"msds: error: case.toml: units.controller.fmu: {fmu.name} ")
    assert message in err
    if "readable" in message:  # what to do (issue 22 L03)
        assert err.endswith("; replace it with a complete copy")
    assert not out.exists()


def test_masters_prints_both_couplings(tmp_path, capsys):
    path = _scenario(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.1"),
                                ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')])
    assert main(["masters", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[1] for line in lines[1:]] == ["gauss-seidel", "jacobi"]
    assert all("stable" in line for line in lines[1:])
