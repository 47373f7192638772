"""``msds export-ssp``: writes the package and says so; bad input is one line, exit 2."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

import fmus.build
from scenarios.cli.main import main
from scenarios.cosim.ssp.engine_runs import read_ssp_info
from scenarios.cosim.ssp.package import SSD_FILE

FIG9 = Path(__file__).resolve().parents[3] / "scenarios" / "fig9_unloaded.toml"


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory) -> Path:
    dest = tmp_path_factory.mktemp("cli_fmus")
    fmus.build.build_fmus(dest)
    return dest


def test_export_writes_the_package(build_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(fmus.build, "default_dest", lambda: build_dir)
    out = tmp_path / "fig9.ssp"
    assert main(["export-ssp", str(FIG9), "--out", str(out), "--amb-model", "linear"]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith(f"wrote {out}: 6 components (rotor, controller, amb1, amb2, "
                              "amb3, operation), AMB model linear, step 2.5e-05 s, stop 3 s")
    with zipfile.ZipFile(out) as archive:
        assert SSD_FILE in archive.namelist()
        assert "resources/OperationSignals.fmu" in archive.namelist()
    info = read_ssp_info(out)
    assert info.parameters["amb3"]["model"] == ("String", "linear")
    assert info.stop_time_s == 3.0


def _error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("msds: error: ")
    return err.strip()


def test_a_folder_as_output_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["export-ssp", str(FIG9), "--out", str(tmp_path)]) == 2
    assert _error(capsys) == (f"msds: error: --out {tmp_path} is a folder; give the .ssp "
                              "file to write")


def test_a_missing_replacement_fmu_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(fmus.build, "build_fmus", lambda *a, **k: pytest.fail("built"))
    case = tmp_path / "case.toml"
    case.write_text(FIG9.read_text() + '\n[units.controller]\nfmu = "vendor/board.fmu"\n'
                    'role = "controller"\n')
    assert main(["export-ssp", str(case), "--out", str(tmp_path / "x.ssp")]) == 2
    assert _error(capsys) == (f"msds: error: case.toml: units.controller.fmu: FMU file not "
                              f"found: {tmp_path / 'vendor' / 'board.fmu'}")
    assert not (tmp_path / "x.ssp").exists()
