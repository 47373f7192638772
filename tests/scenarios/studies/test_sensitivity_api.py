"""``from scenarios import sensitivity``: the study of ``msds sensitivity`` from Python.

The linear models only (``model_only``): the API's peaks and zones are the CLI's
``sensitivity.json`` for the same scenario, its arrays are the functions the table was
taken from, and S behaves as a sensitivity function must. About 10 s: two studies (the
API's and the CLI's), each three linear models on a grid of about 1250 frequencies.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios import SensitivityResult, SensitivitySettings, sensitivity
from scenarios.cli.main import main

SCENARIO = Path(__file__).resolve().parents[3] / "scenarios" / "fig9_unloaded.toml"
LINEAR_MODELS = ("machine", "machine_delay", "cosim_model")


@pytest.fixture(scope="module")
def studies(tmp_path_factory) -> tuple[SensitivityResult, dict]:
    root = tmp_path_factory.mktemp("sensitivity")
    found = sensitivity(SCENARIO, root / "api", model_only=True)
    assert main(["sensitivity", str(SCENARIO), "--model-only", "--out", str(root / "cli"),
                 "--no-progress"]) == 0
    return found, json.loads((root / "cli" / "sensitivity.json").read_text())


def test_the_peaks_and_zones_are_the_clis(studies):
    found, cli = studies
    assert found.axes == ("x_amb1", "y_amb1", "x_amb2", "y_amb2", "x_amb3", "y_amb3")
    for model in LINEAR_MODELS:
        peaks = found.peaks_db(model)
        assert list(peaks) == [row["axis"] for row in cli["table"]]
        # the same computation in the same process: equal but for the order of BLAS sums
        assert_allclose(list(peaks.values()), [row[f"{model}_peak_db"] for row in cli["table"]],
                        rtol=1e-12)
        assert_allclose(list(found.peak_frequencies_hz(model).values()),
                        [row[f"{model}_peak_hz"] for row in cli["table"]], rtol=1e-12)
        assert found.zones(model) == {row["axis"]: row[f"{model}_zone"] for row in cli["table"]}
    assert found.zones() == {row["axis"]: row["zone"] for row in cli["table"]}
    assert found.peaks_db("measured") == {}  # model_only: nothing measured


def test_the_arrays_are_what_the_table_and_the_json_were_taken_from(studies):
    found, _ = studies
    for model in LINEAR_MODELS:
        f = found.frequency_hz(model)
        assert f.ndim == 1 and f.size > 600 and np.all(np.diff(f) > 0.0)
        for axis in found.axes:
            db = found.magnitude_db(axis, model)
            assert db.shape == f.shape
            assert float(np.max(db)) == found.peaks_db(model)[axis]
            assert float(f[np.argmax(db)]) == found.peak_frequencies_hz(model)[axis]
            assert_allclose(db, found.summary["linear"][model][axis]["magnitude_db"],
                            rtol=0.0, atol=1e-12)  # dB; JSON floats round-trip exactly


def test_s_is_a_sensitivity_function(studies):
    """|S| -> 1 far above the loop's bandwidth (at 0.98 Nyquist the rotor's mass line
    leaves no loop gain), |S| << 1 at 1 Hz (the PID's integral action), and a peak above
    0 dB (Bode's sensitivity integral: a loop of relative degree >= 2 must amplify
    somewhere)."""
    found, _ = studies
    for model in LINEAR_MODELS:
        nyquist = 0.5 / found.summary["sample_time_s"]
        assert found.frequency_hz(model)[-1] == pytest.approx(0.98 * nyquist, rel=1e-12)
        for axis in found.axes:
            s = found.magnitude(axis, model)
            assert s[-1] == pytest.approx(1.0, abs=1e-3)
            assert s[0] < 0.1
            assert found.peaks_db(model)[axis] > 0.0


def test_the_files_written_are_listed(studies):
    found, _ = studies
    names = sorted(p.name for p in found.files)
    assert names == ["sensitivity.json", "sensitivity.png"]
    assert all(p.is_file() and p.parent == found.out_dir for p in found.files)


def test_wrong_input_is_one_line(studies, tmp_path):
    found, _ = studies
    with pytest.raises(ValueError, match="^model: expected one of machine, machine_delay, "
                                         "cosim_model, measured, got 'zoh'$"):
        found.peaks_db("zoh")
    with pytest.raises(ValueError, match="^model: expected one of machine, machine_delay, "
                                         "cosim_model, got 'measured'$"):
        found.magnitude("x_amb1", "measured")
    with pytest.raises(TypeError, match="^settings: expected a SensitivitySettings, got dict$"):
        sensitivity(SCENARIO, tmp_path / "s", {"axes": ("x_amb1",)}, model_only=True)
    with pytest.raises(ValueError, match="--frequencies: 30000 Hz is outside"):
        sensitivity(SCENARIO, tmp_path / "s", SensitivitySettings(frequencies_hz=(30000.0,)),
                    model_only=True)
    assert not (tmp_path / "s").exists()
