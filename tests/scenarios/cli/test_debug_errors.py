"""Errors keep their cause (issue 22, item 7): one line for people, the traceback for
developers (``msds --debug``, a sweep point's record).

A unit whose step raises ends the run ``failed`` with one line naming the unit, the call
and the exception; with ``--debug`` the traceback of the exception the unit raised (its
function's name) is printed too. A sweep point whose task raised keeps, besides its
one-line ``error``, the whole traceback chain in its record.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from fmus.controller_unit import ControllerUnit
from scenarios.cli.main import main
from scenarios.cosim.handles.unit_handle import NativeHandle, UnitCallError, cause_line
from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE
from scenarios.sweeps.engine import PointSpec, run_points
from tests.scenarios.scenario_builders import scenario_file_from


def _short_case(tmp_path: Path) -> Path:
    return scenario_file_from(tmp_path, [
        ("stop_time_s = 3.0", "stop_time_s = 0.01"),
        ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')])


def _broken_controller_step(self, time_s: float, step_s: float) -> None:
    raise ZeroDivisionError("the controller divided by zero")


def test_a_unit_error_is_one_line_and_keeps_its_cause():
    unit = ControllerUnit()
    handle = NativeHandle("controller", unit)
    handle.start(0.0)
    handle.exit_initialization()
    unit.do_step = lambda t, h: _broken_controller_step(unit, t, h)
    with pytest.raises(UnitCallError) as caught:
        handle.do_step(0.0, 2.5e-5)
    assert str(caught.value) == ("unit 'controller': doStep returned error at t = 0 s: "
                                 "ZeroDivisionError: the controller divided by zero")
    assert isinstance(caught.value.__cause__, ZeroDivisionError)
    assert caught.value.__cause__.__traceback__.tb_next is not None


def test_cause_line_names_builtin_types_and_folds_lines():
    assert cause_line(KeyError("x")) == "KeyError: 'x'"
    assert cause_line(ValueError("a\n  b")) == "ValueError: a | b"
    assert cause_line(RuntimeError()) == "RuntimeError"
    assert cause_line(UnitCallError("amb1", "doStep", "error", 0.5, "bad")) == (
        "unit 'amb1': doStep returned error at t = 0.5 s: bad")


@pytest.mark.parametrize("debug", [False, True])
def test_a_unit_that_raises_fails_the_run_in_one_line_and_debug_shows_the_cause(
        tmp_path, capsys, monkeypatch, debug):
    monkeypatch.setattr(ControllerUnit, "do_step", _broken_controller_step)
    path = _short_case(tmp_path)
    argv = ["run", str(path), "--backend", "native", "--out", str(tmp_path / "out"),
            "--no-progress"]
    status = main(["--debug", *argv] if debug else argv)
    out, err = capsys.readouterr()
    assert status == 1
    verdict = [line for line in out.splitlines() if "[native]" in line]
    assert len(verdict) == 1
    assert re.search(r"linear \[native\]: failed - unit 'controller': doStep returned error "
                     r"at t = 0 s: ZeroDivisionError: the controller divided by zero;",
                     verdict[0]), verdict[0]
    summary = json.loads((tmp_path / "out" / "linear" / "summary.json").read_text())
    assert "_broken_controller_step" not in json.dumps(summary)
    if debug:
        assert "Traceback (most recent call last)" in err
        assert "_broken_controller_step" in err
        assert "The above exception was the direct cause" in err
    else:
        assert "_broken_controller_step" not in out + err
        assert "Traceback" not in err


@pytest.mark.parametrize("debug", [False, True])
def test_a_bad_input_error_is_one_line_or_its_traceback_with_debug(tmp_path, capsys, debug):
    path = tmp_path / "case.toml"
    path.write_text(DEFAULT_SCENARIO_FILE.read_text().replace("stop_time_s = 3.0",
                                                              "stop_time_s = -1.0"))
    argv = ["run", str(path), "--backend", "native", "--out", str(tmp_path / "out")]
    status = main(["--debug", *argv] if debug else argv)
    err = capsys.readouterr().err
    assert status == 2
    lines = err.strip().splitlines()
    if debug:
        assert lines[0] == "Traceback (most recent call last):"
        assert "stop_time_s" in lines[-1]
    else:
        assert len(lines) == 1 and lines[0].startswith("msds: error: ") and \
            "stop_time_s" in lines[0]


def _original_failure(x: float) -> float:
    return x / 0.0


def wrapped_failure(payload: dict) -> dict:
    """A sweep task whose error is raised ``from`` the original one (a picklable task)."""
    try:
        return {"y": _original_failure(payload["x"])}
    except ZeroDivisionError as exc:
        raise ValueError(f"point {payload['x']}: cannot divide") from exc


@pytest.mark.parametrize("in_process", [True, False])
def test_a_failed_point_keeps_the_traceback_of_the_original_error(tmp_path, in_process):
    outcome = run_points([PointSpec("p1", {"x": 1.0})], wrapped_failure, tmp_path,
                         workers=1, retries=0, progress=False, in_process=in_process)
    record = json.loads((tmp_path / "points" / "p1.json").read_text())
    assert record == outcome.records["p1"]
    assert record["status"] == "failed"
    assert record["error"] == "ValueError: point 1.0: cannot divide"
    text = record["traceback"]
    assert "in _original_failure" in text and "ZeroDivisionError: float division by zero" in text
    assert "The above exception was the direct cause" in text
    assert text.rstrip().endswith("ValueError: point 1.0: cannot divide")
