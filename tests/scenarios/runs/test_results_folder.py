"""Results folders: only a folder msds wrote is replaced (its manifest lists every file)."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from scenarios.cli.main import main
from scenarios.runs.folder_lock import FolderBusyError, FolderLock
from scenarios.runs.results_folder import (
    MANIFEST,
    ForeignFolderError,
    OpenResultsFolder,
    ResultsFolder,
    ResultsWriteError,
)
from scenarios.runs.results_manifest import foreign_files
from tests.scenarios.scenario_builders import scenario_file_from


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
    folder = ResultsFolder(final, force=True)  # the user's decision: set aside, not deleted
    (folder.work / "summary.json").write_text("{\"run\": 2}")
    folder.commit()
    assert not (final / "my_plot_notes.md").exists()
    assert folder.set_aside is not None and folder.set_aside.name.startswith("out.before-")
    assert (folder.set_aside / "my_plot_notes.md").read_text() == "keep me"
    assert (final / "summary.json").read_text() == "{\"run\": 2}"


def test_msds_run_refuses_the_folder_with_exit_2_and_one_line(tmp_path, capsys):
    user = tmp_path / "data"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    assert main(["run", "--out", str(user), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"msds: error: --out {user}: holds files msds "
                                               "did not write (notes.txt;")
    assert [p.name for p in user.iterdir()] == ["notes.txt"]


def test_an_open_folder_says_while_it_is_written_and_resumes_its_own_points(tmp_path):
    """A sweep's folder: manifest ``complete: false`` while written and after a stop; its
    ``points/`` are msds's though no manifest lists them; a second start accepts it."""
    out = tmp_path / "sweep"
    with pytest.raises(KeyboardInterrupt):
        with OpenResultsFolder(out, "msds sweep x", folders=("points",)):
            assert json.loads((out / MANIFEST).read_text())["complete"] is False
            (out / "points").mkdir()
            (out / "points" / "a.json").write_text("{}")
            raise KeyboardInterrupt
    assert json.loads((out / MANIFEST).read_text())["complete"] is False
    with OpenResultsFolder(out, "msds sweep x", folders=("points",)):
        (out / "points" / "b.json").write_text("{}")  # not listed: a point written later
        assert foreign_files(out) == []
        (out / "results.csv").write_text("x\n")
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["complete"] is True
    assert manifest["files"] == ["points/a.json", "points/b.json", "results.csv"]


def test_a_sub_folder_with_its_own_manifest_is_judged_by_it(tmp_path):
    """The paper's folder holds study runs, each with its own manifest."""
    paper = tmp_path / "paper"
    with OpenResultsFolder(paper, "msds paper"):
        _write_run(paper / "fig9", {"nmcm/summary.json": "{}"})
    assert foreign_files(paper) == []
    (paper / "fig9" / "nmcm" / "mine.txt").write_text("x")
    assert foreign_files(paper) == ["fig9/nmcm/mine.txt"]


@pytest.mark.parametrize("command", [
    ["sweep", "scenarios/fig9_unloaded.toml", "--param", "load.force_n", "--values", "1"],
    ["paper", "fig9"], ["physics"], ["fem", "compare"]])
def test_every_command_with_out_refuses_a_users_folder(tmp_path, capsys, command):
    """O03 for sweep, paper, physics and fem: one line, exit 2, nothing touched."""
    user = tmp_path / "data"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    assert main([*command, "--out", str(user)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"msds: error: --out {user}: holds files msds "
                                               "did not write (notes.txt;")
    assert [p.name for p in user.iterdir()] == ["notes.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data"]


def test_out_dot_is_refused_in_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    """O05: ``--out .`` (the folder one works in) would be replaced whole: refused, even
    with --force, before anything is written (no hidden partial)."""
    here = tmp_path / "work"
    here.mkdir()
    monkeypatch.chdir(here)
    assert main(["run", "--out", ".", "--force", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["msds: error: --out .: is the current folder or holds it; give a "
                   "sub-folder for the results, e.g. out/run1"]
    assert list(tmp_path.rglob("*")) == [here]


_HOLD = """
import sys, time
from pathlib import Path
from scenarios.runs.folder_lock import FolderLock
lock = FolderLock(Path(sys.argv[1])).acquire()
print("held", flush=True)
time.sleep(60)
"""


def _holder(folder: Path) -> subprocess.Popen:
    child = subprocess.Popen([sys.executable, "-c", _HOLD, str(folder)],
                             stdout=subprocess.PIPE, text=True,
                             cwd=Path(__file__).resolve().parents[3])
    assert child.stdout.readline().strip() == "held"
    return child


def test_a_second_command_into_a_busy_folder_is_refused_and_the_lock_dies_with_its_holder(
        tmp_path, capsys):
    """K01: another process writes ``--out`` now: refused at once in one line naming it
    (exit 2, nothing written); after that process is killed (-9) the folder is free."""
    out = tmp_path / "out"
    child = _holder(out)
    try:
        assert main(["run", "--out", str(out), "--no-progress"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"msds: error: --out {out}: another msds command (pid {child.pid}) is "
                       "writing it now; wait for it to end or give another folder"]
        assert not out.exists()
        with pytest.raises(FolderBusyError):
            with OpenResultsFolder(out, "msds sweep"):
                pass
    finally:
        child.kill()
        child.wait(timeout=10)
    with FolderLock(out):  # the kernel released it with the process
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_full_disk_keeps_the_earlier_run_whole(tmp_path, capsys, monkeypatch):
    """D01: the disk fills while a run writes its record: one line, exit 2; the earlier
    run in --out is as it was and no partial folder is left."""
    from scenarios.cosim.master.recorder import TimeSeries

    out = tmp_path / "out"
    _write_run(out, {"summary.json": "{\"earlier\": true}"})
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def full(self, path, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(TimeSeries, "write_csv", full)
    scenario = scenario_file_from(tmp_path, [
        ("stop_time_s = 3.0", "stop_time_s = 0.01"),
        ('amb_models = ["nmcm", "linear"]', 'amb_models = ["linear"]')],
        base=Path(__file__).resolve().parents[3] / "scenarios" / "fig9_unloaded.toml",
        name="short.toml")
    assert main(["run", str(scenario), "--backend", "native", "--out", str(out),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        f"msds: error: --out {out}: cannot write the results: No space left on device")
    assert err[0].endswith("nothing was replaced (an earlier run there is as it was)")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "short.toml"]


def test_a_read_only_target_is_one_line_before_anything_runs(tmp_path, capsys, monkeypatch):
    """X15 and D01's read-only half: a file system that refuses writes (EROFS) is named in
    one line, exit 2, before any run or build."""
    real_open = os.open

    def read_only(path, flags, *args):
        if flags & os.O_CREAT and str(path).startswith(str(tmp_path)):
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
        return real_open(path, flags, *args)

    monkeypatch.setattr(os, "open", read_only)
    for command in (["run", "--out", str(tmp_path / "run"), "--no-progress"],
                    ["export-ssp", "--out", str(tmp_path / "m.ssp")],
                    ["physics", "--out", str(tmp_path / "physics")]):
        assert main(command) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].endswith(
            f"cannot write in {tmp_path}: Read-only file system"), err
    assert list(tmp_path.iterdir()) == []


def test_results_write_error_is_a_value_error():
    assert issubclass(ResultsWriteError, ValueError)
    assert issubclass(FolderBusyError, ValueError)
