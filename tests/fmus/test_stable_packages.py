"""The stable package copy of an FMU (:func:`fmus.fmu_bootstrap.stable_packages`), on
hand-made ``resources`` folders: keyed by the content shipped, never by the digest the
FMU declares; a damaged copy is replaced; two processes starting at once agree."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import fmus.fmu_bootstrap as bootstrap
from fmus.fmu_bootstrap import DIGEST_FILE, content_digest, shipped_files, stable_packages


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """The only cache root, in ``tmp_path``; no warning remembered from earlier tests."""
    monkeypatch.setenv("MSDS_FMU_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    monkeypatch.setattr(bootstrap, "_WARNED", set())
    return tmp_path / "cache"


def _resources(fmu: Path, unit_source: str, declared: str | None = None) -> Path:
    """The resources of an FMU extracted to ``fmu`` (no model description: named as the
    folder): a package, a compiled-kernel file, a digest (its content's unless
    ``declared``), and byte code that is not part of the content."""
    folder = fmu / "resources"
    (folder / "fmus" / "__pycache__").mkdir(parents=True)
    (folder / "fmus" / "__init__.py").write_text("")
    (folder / "fmus" / "unit.py").write_text(unit_source)
    (folder / "fmus" / "__pycache__" / "unit.cpython-311.pyc").write_bytes(b"\0")
    (folder / "msds_kernels.json").write_text('{"kernels": {}}')
    (folder / "msds_fmu_bootstrap.py").write_text("# not copied\n")
    key = content_digest(shipped_files(str(folder)))
    (folder / DIGEST_FILE).write_text((declared or key) + "\n")
    return folder


def test_the_content_digest_covers_the_packages_and_kernels_not_byte_code(tmp_path):
    folder = _resources(tmp_path / "r", "x = 1\n")
    assert [rel for rel, _ in shipped_files(str(folder))] == [
        "fmus/__init__.py", "fmus/unit.py", "msds_kernels.json"]
    key = content_digest(shipped_files(str(folder)))
    (folder / "fmus" / "__pycache__" / "unit.cpython-311.pyc").write_bytes(b"\1")
    assert content_digest(shipped_files(str(folder))) == key
    for path, text in ((folder / "msds_kernels.json", "{}"), (folder / "fmus" / "unit.py", "")):
        path.write_text(text)
        assert content_digest(shipped_files(str(folder))) != key
        key = content_digest(shipped_files(str(folder)))


def test_a_genuine_fmu_gets_its_copy_silently(cache, tmp_path, capsys):
    genuine = _resources(tmp_path / "genuine", "x = 1\n")
    copy = Path(stable_packages(str(genuine)))
    assert copy == cache / (genuine / DIGEST_FILE).read_text().strip()
    assert (copy / "fmus" / "unit.py").read_text() == "x = 1\n"
    assert not (copy / "fmus" / "__pycache__").exists()
    assert not (copy / "msds_fmu_bootstrap.py").exists()
    assert stable_packages(str(genuine)) == str(copy)
    assert capsys.readouterr().err == ""


def test_a_modified_fmu_declaring_the_genuine_digest_gets_a_copy_of_its_own(cache, tmp_path,
                                                                            capsys):
    genuine = _resources(tmp_path / "genuine", "x = 1\n")
    declared = (genuine / DIGEST_FILE).read_text().strip()
    for genuine_first in (True, False):
        if genuine_first:
            shared = Path(stable_packages(str(genuine)))
        modified = _resources(tmp_path / f"modified{genuine_first}", "x = 666\n", declared)
        for _ in range(2):  # warned once
            own = Path(stable_packages(str(modified)))
            assert (own / "fmus" / "unit.py").read_text() == "x = 666\n"
        assert own != shared and own.name == content_digest(shipped_files(str(modified)))
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 1
        assert err[0].startswith(f"msds: warning: FMU modified{genuine_first} ({modified}): "
                                 "its files do not match the digest its build declared")
        shared = Path(stable_packages(str(genuine)))
        assert shared == cache / declared
        assert (shared / "fmus" / "unit.py").read_text() == "x = 1\n"
        bootstrap._WARNED.clear()


def test_a_damaged_copy_is_replaced(cache, tmp_path, capsys):
    genuine = _resources(tmp_path / "genuine", "x = 1\n")
    copy = Path(stable_packages(str(genuine)))
    (copy / "fmus" / "unit.py").write_text("x")  # truncated
    assert stable_packages(str(genuine)) == str(copy)
    assert (copy / "fmus" / "unit.py").read_text() == "x = 1\n"
    err = capsys.readouterr().err
    assert f"its cached package copy {copy} is damaged" in err
    assert sorted(p.name for p in cache.iterdir()) == [copy.name]  # nothing left aside


_START = """
import json, sys
sys.path.insert(0, sys.argv[1])
from fmus.fmu_bootstrap import stable_packages
sys.stdin.readline()  # both processes ready
print(json.dumps(stable_packages(sys.argv[2])))
"""


def test_two_processes_starting_at_once_share_one_complete_copy(cache, tmp_path):
    genuine = _resources(tmp_path / "genuine", "x = 1\n" + "# padding\n" * 20000)
    root = str(Path(bootstrap.__file__).resolve().parents[1])
    env = {**os.environ, "MSDS_FMU_CACHE": str(cache)}
    procs = [subprocess.Popen([sys.executable, "-c", _START, root, str(genuine)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                              env=env) for _ in range(2)]
    outs = [p.communicate("go\n", timeout=60)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0]
    copies = {json.loads(out.strip().splitlines()[-1]) for out in outs}
    assert copies == {str(cache / (genuine / DIGEST_FILE).read_text().strip())}
    copy = Path(copies.pop())
    assert (copy / "fmus" / "unit.py").read_bytes() == (genuine / "fmus" / "unit.py").read_bytes()
    assert sorted(p.name for p in cache.iterdir()) == [copy.name]  # no partial folder left
