"""Results folders: only a folder msds wrote is replaced (its manifest lists every file)."""

from __future__ import annotations

import json

import pytest

from scenarios.cli.main import main
from scenarios.runs.results_folder import MANIFEST, ForeignFolderError, ResultsFolder


def _write_run(final, files):
    folder = ResultsFolder(final, "msds test")
    for name, text in files.items():
        path = folder.work / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    folder.commit()


def test_a_folder_of_the_users_is_refused_and_left_as_it_was(tmp_path):
    user = tmp_path / "thesis"
    (user / "mydata").mkdir(parents=True)
    (user / "notes.txt").write_text("mine")
    (user / "mydata" / "thesis.tex").write_text("\\section{}")
    before = sorted(p.relative_to(user) for p in user.rglob("*"))
    with pytest.raises(ForeignFolderError, match=r"^--out .*thesis: holds files msds did not "
                       r"write \(mydata/thesis\.tex and 1 more; .*nothing was touched"):
        ResultsFolder(user)
    assert sorted(p.relative_to(user) for p in user.rglob("*")) == before
    assert (user / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]  # no partial sibling


def test_a_folder_msds_wrote_is_replaced_and_carries_its_manifest(tmp_path):
    final = tmp_path / "out"
    _write_run(final, {"summary.json": "{}", "nmcm/timeseries.csv": "t\n"})
    manifest = json.loads((final / MANIFEST).read_text())
    assert manifest["written_by"] == "msds" and manifest["command"] == "msds test"
    assert manifest["files"] == ["nmcm/timeseries.csv", "summary.json"]
    _write_run(final, {"summary.json": "{\"run\": 2}"})  # ours: replaced whole
    assert sorted(p.name for p in final.iterdir()) == [MANIFEST, "summary.json"]


def test_a_file_added_to_a_results_folder_protects_it(tmp_path):
    final = tmp_path / "out"
    _write_run(final, {"summary.json": "{}"})
    (final / "my_plot_notes.md").write_text("keep me")
    with pytest.raises(ForeignFolderError, match=r"my_plot_notes\.md"):
        ResultsFolder(final)
    folder = ResultsFolder(final, force=True)  # the user's decision
    folder.commit()
    assert not (final / "my_plot_notes.md").exists()


def test_msds_run_refuses_the_folder_with_exit_2_and_one_line(tmp_path, capsys):
    user = tmp_path / "data"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    assert main(["run", "--out", str(user), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"msds: error: --out {user}: holds files msds "
                                               "did not write (notes.txt;")
    assert [p.name for p in user.iterdir()] == ["notes.txt"]
