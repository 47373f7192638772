"""msds fem: compare (no NGSolve) writes the comparison and the calibrated model file;
table --coarse (NGSolve) recomputes a table the package can read."""

import dataclasses
import json
import os
import re
import shutil

import numpy as np
import pytest
from numpy.testing import assert_allclose

from amb_nmcm.fem.force_table import read_force_table
from amb_nmcm.force_law import linearize, make_force_law
from fmus.model_data.model import load_model
from fmus.model_data.records import DEFAULT_MODEL_FILE, read_toml
from scenarios.cli.main import main
from scenarios.studies import fem_model_file

CALIBRATED_MODEL = DEFAULT_MODEL_FILE.with_name("fem_calibrated_msds.toml")
FITTED = ("fringe_extent_m", "rotor_magnetic_thickness_m")
_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?")


def _header(path):
    return [ln for ln in path.read_text().splitlines() if ln.startswith("#")]


def _numbers(lines):
    return [m.group() for ln in lines for m in _NUMBER.finditer(ln)]


def _within_last_digit(a: str, b: str) -> bool:
    """Two printed numbers equal up to one unit in the last printed digit (a rounding
    flip of a value that moved within the optimiser's resolution)."""
    decimals = len(a.partition(".")[2])
    return abs(float(a) - float(b)) <= 1.0001 * 10.0 ** -decimals


def test_compare_writes_the_comparison_and_the_shipped_calibrated_model(tmp_path, capsys):
    out = tmp_path / "fem"
    model = tmp_path / "models" / "calibrated.toml"
    model.parent.mkdir()
    assert main(["fem", "compare", "--out", str(out), "--write-model", str(model)]) == 0
    result = json.loads((out / "fem_comparison.json").read_text())
    names = [row["name"] for row in result["laws"]]
    assert names[0] == "NMCM (default)" and names[-1] == "linear (Eq. 3-4)"
    assert (out / "fig05_bearing_capacity_fem.png").stat().st_size > 0
    assert "| law | k_i (N/A)" in capsys.readouterr().out
    # a variant of the reference model: base (relative to the file's folder) + the two values
    written, shipped = read_toml(model, "model file"), read_toml(CALIBRATED_MODEL, "model file")
    assert shipped["base"] == DEFAULT_MODEL_FILE.name
    assert not os.path.isabs(written["base"])
    assert (model.parent / written["base"]).resolve() == DEFAULT_MODEL_FILE.resolve()
    for data in (written, shipped):
        assert set(data) == {"base", "amb"} and set(data["amb"]) == {"geometry"}
        assert set(data["amb"]["geometry"]) == set(FITTED)
    # the shipped file is today's fit of today's table: the fitted values agree to the
    # optimiser's resolution (two starts across the box agree within 1e-4, see
    # test_full_fit_is_one_resolved_minimum_that_beats_the_default)
    for name in FITTED:
        assert_allclose(written["amb"]["geometry"][name], shipped["amb"]["geometry"][name],
                        rtol=1e-4)
        assert_allclose(written["amb"]["geometry"][name], result["fit"]["full"]["fitted"][name],
                        rtol=1e-5)  # 6 significant digits in the file
    # and its header says the same in the same words
    fresh, old = _header(model), _header(CALIBRATED_MODEL)
    assert [_NUMBER.sub("#", ln) for ln in fresh] == [_NUMBER.sub("#", ln) for ln in old]
    pairs = list(zip(_numbers(fresh), _numbers(old), strict=True))
    assert all(_within_last_digit(a, b) for a, b in pairs), pairs
    # the default model keeps its judged values (see the README for why)
    assert load_model().amb.geometry.fringe_extent_m == 0.001


def _fields_equal(a, b, where, skip=()):
    """Dataclass records a and b equal field by field (but ``skip``); the differing field
    named in the failure."""
    for f in dataclasses.fields(a):
        if f.name in skip:
            continue
        va, vb = getattr(a, f.name), getattr(b, f.name)
        equal = np.array_equal(va, vb) if isinstance(va, np.ndarray) else va == vb
        assert equal, f"{where}.{f.name}: {va!r} != {vb!r}"


def test_calibrated_model_is_the_reference_but_for_the_fitted_values():
    reference, calibrated = load_model(), load_model(CALIBRATED_MODEL)
    _fields_equal(calibrated, reference, "model", skip=("amb", "source"))
    _fields_equal(calibrated.amb, reference.amb, "amb", skip=("geometry",))
    _fields_equal(calibrated.amb.geometry, reference.amb.geometry, "amb.geometry", skip=FITTED)
    for name in FITTED:
        assert getattr(calibrated.amb.geometry, name) != getattr(reference.amb.geometry, name)


def test_calibrated_model_follows_a_change_of_the_reference(tmp_path):
    """Based on the reference file, the variant takes its damping and controller from it."""
    text = DEFAULT_MODEL_FILE.read_text()
    changed = re.sub(r"(?m)^rayleigh_beta_s\s*=.*$", "rayleigh_beta_s = 2.0e-6", text)
    changed = re.sub(r"(?m)^kp\s*=.*$", "kp = 35.0", changed)
    assert changed.count("2.0e-6") == 1 and changed.count("kp = 35.0") == 1
    (tmp_path / DEFAULT_MODEL_FILE.name).write_text(changed)
    shutil.copy(CALIBRATED_MODEL, tmp_path / CALIBRATED_MODEL.name)
    moved = load_model(tmp_path / CALIBRATED_MODEL.name)
    assert moved.rotor.rayleigh_beta_s == 2.0e-6 and moved.controller.kp == 35.0
    assert moved.amb == load_model(CALIBRATED_MODEL).amb


def test_calibrated_model_header_tells_the_errors_of_the_law_it_runs():
    """The law a scenario naming the file runs (make_force_law of its [amb], as the AMB
    unit builds it) against the FEM table, computed here from the table's rows: smaller
    largest errors than the reference model's NMCM on both curves, and the header's
    numbers (to their printed digits)."""
    table = read_force_table()
    keep = np.abs(table.control_current_a) <= 3.0 + 1e-12
    current = table.control_current_a[keep]

    def errors(params):
        law = make_force_law(params)
        out = []
        for e in (0.0, 0.2):
            fem = table.force_x_n[np.flatnonzero(np.isclose(table.displacement_ratio, e))[0],
                                  keep]
            fx = np.array([law.forces(e * params.air_gap_m, 0.0, i, 0.0)[0] for i in current])
            out.append(100.0 * np.max(np.abs(fx - fem)) / np.max(np.abs(fem)))
        return np.array(out), linearize(law)

    amb = load_model(CALIBRATED_MODEL).amb
    assert make_force_law(amb).plane is False
    (e0, e20), (k_i, k_s) = errors(amb)
    (d0, d20), _ = errors(load_model().amb)
    assert e0 < d0 and e20 < d20
    header = " ".join(ln.lstrip("# ") for ln in _header(CALIBRATED_MODEL))
    said = re.search(r"k_i ([\d.]+) N/A \([-+][\d.]+ %\), k_s ([\d.]+) kN/m .*?largest force "
                     r"error ([\d.]+) % at e = 0, ([\d.]+) % at e = 20 % .*?NMCM: ([\d.]+) %, "
                     r"([\d.]+) %\)", header)
    assert said, header
    for printed, value in zip(said.groups(), (k_i, k_s / 1e3, e0, e20, d0, d20), strict=True):
        decimals = len(printed.partition(".")[2])
        assert abs(float(printed) - value) <= 0.5001 * 10.0 ** -decimals, (printed, value)


@pytest.mark.parametrize("case", ["folder", "reference", "no folder", "parent is a file"])
def test_write_model_refuses_a_file_it_cannot_write(tmp_path, capsys, case):
    """One line, exit 2, before the comparison runs; nothing is changed."""
    (tmp_path / "plain").write_text("x")
    target = {"folder": tmp_path, "reference": DEFAULT_MODEL_FILE,
              "no folder": tmp_path / "missing" / "m.toml",
              "parent is a file": tmp_path / "plain" / "m.toml"}[case]
    before = DEFAULT_MODEL_FILE.read_bytes()
    out = tmp_path / "fem"
    assert main(["fem", "compare", "--out", str(out), "--write-model", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--write-model {target}" in err, err
    assert not out.exists()
    assert DEFAULT_MODEL_FILE.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plain"]


@pytest.mark.skipif(os.name == "posix" and os.geteuid() == 0,
                    reason="root may write a read-only file")
def test_write_model_refuses_a_read_only_file(tmp_path, capsys):
    target = tmp_path / "m.toml"
    target.write_text("kept\n")
    target.chmod(0o444)
    assert main(["fem", "compare", "--out", str(tmp_path / "fem"), "--write-model",
                 str(target)]) == 2
    assert "read-only" in capsys.readouterr().err
    assert target.read_text() == "kept\n"


def test_a_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    """The file is put in place by one rename: if that fails, the old file is intact and
    no temporary file is left."""
    target = tmp_path / "m.toml"
    target.write_text(f"{fem_model_file.WRITTEN_BY}\nkept\n")  # an earlier one of msds's
    params, table = load_model().amb, read_force_table()
    fitted = {name: getattr(load_model(CALIBRATED_MODEL).amb.geometry, name) for name in FITTED}

    def no_rename(src, dst):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(fem_model_file.os, "replace", no_rename)
    with pytest.raises(ValueError, match=r"--write-model .*m\.toml: cannot be written: "
                                         "Permission denied"):
        fem_model_file.write_calibrated_model(fitted, params, table, target)
    assert target.read_text() == f"{fem_model_file.WRITTEN_BY}\nkept\n"
    assert [p.name for p in tmp_path.iterdir()] == ["m.toml"]


@pytest.mark.parametrize("name", ["thesis.toml", "newdir/"])
def test_write_model_never_overwrites_a_users_file_or_makes_a_folder_a_file(tmp_path, capsys,
                                                                          name):
    """X14: a file msds did not write, or a name meant as a folder, is refused in one line
    before anything runs; nothing is created or changed."""
    (tmp_path / "thesis.toml").write_text("[amb]\n# mine\n")
    target = f"{tmp_path}/{name}"
    assert main(["fem", "compare", "--out", str(tmp_path / "fem"), "--write-model",
                 target]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"msds: error: --write-model {target}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis.toml"]
    assert (tmp_path / "thesis.toml").read_text() == "[amb]\n# mine\n"


def test_base_is_absolute_on_another_drive(monkeypatch, tmp_path):
    def other_drive(path, start):
        raise ValueError("path is on mount 'D:', start on mount 'C:'")

    assert fem_model_file.base_reference(DEFAULT_MODEL_FILE) == DEFAULT_MODEL_FILE.name
    monkeypatch.setattr(fem_model_file.os.path, "relpath", other_drive)
    assert fem_model_file.base_reference(tmp_path / "m.toml") == \
        DEFAULT_MODEL_FILE.resolve().as_posix()


def test_table_coarse_recomputes_a_readable_table(tmp_path):
    pytest.importorskip("ngsolve")
    path = tmp_path / "table.json"
    assert main(["fem", "table", "--coarse", "--out", str(path)]) == 0
    coarse, shipped = read_force_table(path), read_force_table()
    assert coarse.force_x_n.shape == (3, 3)
    assert coarse.bearing == shipped.bearing
    # coarse (g0/2 gap elements) against the shipped mesh (g0/4): within 1 %
    assert_allclose(coarse.centre_k_i_n_a, shipped.centre_k_i_n_a, rtol=0.01)
    assert_allclose(coarse.centre_k_s_n_m, shipped.centre_k_s_n_m, rtol=0.01)
    assert np.all(np.isfinite(coarse.force_x_n))
