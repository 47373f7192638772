"""Issue 22 item 5 before the run: A01 (a window too short), N05 (an absurd unbalance), and
after it N09 (a limit cycle judged ``stable``), reproduced as a user would: ``msds run``."""

import json
import re
from pathlib import Path

import pytest

from fmus.model_data.model import load_model
from fmus.model_data.records import DEFAULT_MODEL_FILE, ModelFileError
from scenarios.analysis.steady_state import RESOLUTION_PERIODS
from scenarios.cli.main import main
from scenarios.runs.plausibility import (
    check_analysis_window,
    check_before_run,
    plausibility_warnings,
)
from scenarios.runs.scenario_file import load_scenario
from tests.scenarios.scenario_builders import scenario_file_from

ONE_MODEL = ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')
SPACING_HZ = 40.0 / (2 * 3.141592653589793)  # f_o - f_i at 200 rad/s, r_s = 1.2


def _case(tmp_path: Path, changes: list[tuple[str, str]], model: Path = DEFAULT_MODEL_FILE,
          extra: str = "") -> Path:
    return scenario_file_from(tmp_path, [ONE_MODEL, *changes], model=model, extra=extra)


def _run(path: Path, out: Path) -> int:
    return main(["run", str(path), "--backend", "native", "--out", str(out), "--no-progress"])


def test_a01_a_window_too_short_is_refused_before_the_run_with_the_shortest_window(
        tmp_path, capsys):
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.05"),
                            ("window_s = 0.3", "window_s = 0.02")])
    out = tmp_path / "out"
    assert _run(path, out) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    shortest = RESOLUTION_PERIODS / SPACING_HZ  # 0.2356 s
    assert err == (f"msds: error: case.toml: analysis.window_s = 0.02 s is too short to "
                   f"separate f_i = 31.83 Hz, f_o = 38.2 Hz and their combinations: f_o-f_i "
                   f"and the mean are 6.366 Hz apart; expected window_s >= {shortest:.4g} s "
                   f"(1.5 periods of 6.366 Hz)")
    assert not out.exists()


def test_a_window_just_above_the_bound_passes(tmp_path):
    shortest = RESOLUTION_PERIODS / SPACING_HZ
    above = _case(tmp_path, [("window_s = 0.3", f"window_s = {shortest * 1.001!r}")])
    scenario = load_scenario(above)
    check_analysis_window(scenario, load_model(scenario.model_path()))  # no error
    below = _case(tmp_path, [("window_s = 0.3", f"window_s = {shortest * 0.999!r}")])
    scenario = load_scenario(below)
    with pytest.raises(ModelFileError, match=r"expected window_s >= 0\.2356 s"):
        check_analysis_window(scenario, load_model(scenario.model_path()))


def test_a_scenario_without_rotation_has_no_window_to_check(tmp_path):
    scenario = load_scenario(_case(tmp_path, [("omega_inner_rad_s = 200.0",
                                               "omega_inner_rad_s = 0.0"),
                                              ("window_s = 0.3", "window_s = 0.001")]))
    check_analysis_window(scenario, load_model(scenario.model_path()))


def test_n05_an_unbalance_beyond_the_air_gap_is_named_with_its_number(tmp_path, capsys):
    model = tmp_path / "model.toml"
    text = DEFAULT_MODEL_FILE.read_text()
    assert "eccentricity_m = 6.0e-5" in text
    model.write_text(text.replace("eccentricity_m = 6.0e-5", "eccentricity_m = 1.0"))
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.001")], model,
                 "\n[units.rotor]\nfmu = \"DualRotor\"\nrole = \"rotor\"\n"
                 "parameters = { unbalance_outer_eccentricity = 0.5 }\n")
    scenario = load_scenario(path)
    found = plausibility_warnings(scenario, load_model(scenario.model_path()))
    assert found == [
        "model.toml: rotor.unbalances[0].eccentricity_m (disk2) = 1 m is beyond the air gap "
        "g0 = 2 mm, no rotor of this machine is that unbalanced; expect a touchdown",
        "case.toml: units.rotor.parameters.unbalance_outer_eccentricity = 0.5 m is beyond the "
        "air gap g0 = 2 mm, no rotor of this machine is that unbalanced; expect a touchdown"]
    _run(path, tmp_path / "out")
    err = capsys.readouterr().err
    assert re.search(r"msds run: warning: model\.toml: rotor\.unbalances\[0\]\.eccentricity_m "
                     r"\(disk2\) = 1 m is beyond the air gap", err)
    # the reference model's 60 and 50 um: nothing to say
    reference = load_scenario(_case(tmp_path, []))
    assert plausibility_warnings(reference, load_model(reference.model_path())) == []


def test_n09_currents_from_limit_to_limit_are_not_stable(tmp_path, capsys):
    """ki = 1e7: the sampled machine is unstable, the currents swing between +-3 A."""
    path = _case(tmp_path, [("stop_time_s = 3.0", "stop_time_s = 0.05"),
                            ("ki_1_s = 100.0", "ki_1_s = 1e7"),
                            ("force_n = 200.0", "force_n = 0.0")])
    out = tmp_path / "out"
    assert _run(path, out) == 0
    summary = json.loads((out / "linear" / "summary.json").read_text())
    verdict = summary["verdict"]
    assert verdict["status"] == "limit cycle at the current limit"
    assert verdict["where"].startswith("AMB ")
    assert summary["analysis"]["fraction_any_near_limit"] > 0.5
    assert "limit cycle at the current limit - a control current within 1 % of its limit 3 A" \
        in capsys.readouterr().out


def test_u_big_a_second_current_limit_on_the_controller_is_refused(tmp_path, capsys):
    """The limit lives in [controller] current_limit_a: a 50 A parameter beside 3 A."""
    path = _case(tmp_path, [], extra='\n[units.controller]\nfmu = "Controller"\n'
                 'role = "controller"\nparameters = { current_limit = 50.0 }\n')
    out = tmp_path / "out"
    assert _run(path, out) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("msds: error: case.toml: units.controller.parameters.current_limit = 50.0 A "
                   "differs from controller.current_limit_a = 3 A, the limit the master "
                   "supervises and clamps by; set the limit once, in [controller] "
                   "current_limit_a")
    assert not out.exists()
    same = load_scenario(_case(tmp_path, [], extra='\n[units.controller]\nfmu = "Controller"\n'
                               'role = "controller"\nparameters = { current_limit = 3.0 }\n'))
    check_before_run(same, load_model(same.model_path()))  # the same limit twice: fine
