"""The FMUs' package cache checks content (issue 22, T06, T03, T04, T04b).

A copy of Controller.fmu with an edited module, kernel manifest or kernel source runs
its own files, from a copy of its own, with one warning; the genuine FMU run before or
after it runs the genuine code (its currents equal those of a run in a fresh cache, its
compiled kernels load without numba). Each run is a fresh process, as a tool runs FMUs.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract
from numpy.testing import assert_allclose

from fmus.fmu_bootstrap import DIGEST_FILE, content_digest, shipped_files

#: The six control currents (A), the outputs an edit doubles.
CURRENTS = [f"i_{a}_amb{k}" for k in (1, 2, 3) for a in ("x", "y")]

_RUN = """
import json, sys
from fmpy import simulate_fmu
r = simulate_fmu(sys.argv[1], stop_time=5e-4, output_interval=1e-4,
                 start_values={"x_amb1": 1e-5, "y_amb2": -2e-5})
print(json.dumps({"numba": "numba" in sys.modules,
                  "out": {n: r[n].tolist() for n in r.dtype.names if n != "time"}}))
"""

_MARKER_EDIT = b"""
import os as _os
if _os.environ.get("MSDS_TEST_MARKER"):
    with open(_os.environ["MSDS_TEST_MARKER"], "a") as _fh:
        _fh.write("modified code ran\\n")
_genuine_do_step = ControllerUnit.do_step


def _doubled_do_step(self, time_s, step_s):
    _genuine_do_step(self, time_s, step_s)
    self.real[self._out] *= 2.0


ControllerUnit.do_step = _doubled_do_step
"""


def _run(fmu: Path, cache: Path, tmp_path: Path) -> tuple[dict, str]:
    """Run ``fmu`` in a fresh process with the package cache ``cache``: (result, stderr)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["MSDS_FMU_CACHE"] = str(cache)
    env["MSDS_TEST_MARKER"] = str(tmp_path / "marker.txt")
    done = subprocess.run([sys.executable, "-c", _RUN, str(fmu)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1]), done.stderr


def _edited(fmu: Path, dest: Path, member: str, edit: Callable[[bytes], bytes]) -> Path:
    """A copy of ``fmu`` at ``dest`` with ``resources/<member>`` rewritten by ``edit``."""
    name = f"resources/{member}"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
        assert name in src.namelist()
        for item in src.infolist():
            data = src.read(item)
            out.writestr(item, edit(data) if item.filename == name else data)
    return dest


def _currents(result: dict) -> np.ndarray:
    return np.array([result["out"][n] for n in CURRENTS])


@pytest.fixture(scope="module")
def baseline(built_fmus, tmp_path_factory) -> dict:
    """The genuine Controller run alone, in a cache of its own."""
    tmp = tmp_path_factory.mktemp("baseline")
    result, _ = _run(built_fmus["Controller"], tmp / "cache", tmp)
    assert np.abs(_currents(result)).max() > 0.0  # the edits below have something to change
    return result


def _assert_genuine(result: dict, stderr: str, baseline: dict, tmp_path: Path) -> None:
    assert result["out"] == baseline["out"]  # bit for bit: the same compiled code
    assert not result["numba"]  # its compiled kernels loaded
    assert not (tmp_path / "marker.txt").exists()
    assert "warning" not in stderr


def _assert_warned_once(stderr: str) -> None:
    lines = [ln for ln in stderr.splitlines() if "do not match the digest" in ln]
    assert len(lines) == 1
    assert re.match(r"msds: warning: FMU Controller \(.*resources\): its files", lines[0])


def test_each_genuine_fmu_declares_the_digest_of_what_it_ships(built_fmus, tmp_path):
    for name, fmu in built_fmus.items():
        resources = Path(extract(str(fmu), unzipdir=str(tmp_path / name))) / "resources"
        declared = (resources / DIGEST_FILE).read_text(encoding="ascii").strip()
        files = shipped_files(str(resources))
        assert content_digest(files) == declared
        assert any(rel.startswith("pythonfmu/") for rel, _ in files)
        assert any(rel.startswith("msds_kernels") for rel, _ in files)


@pytest.mark.parametrize("genuine_first", [False, True], ids=["T06", "T04"])
def test_an_edited_module_runs_only_in_its_own_copy(built_fmus, baseline, tmp_path,
                                                    genuine_first):
    """T06: the modified copy first, then the genuine FMU; T04: the genuine FMU's cache
    entry present when the modified copy runs."""
    genuine = built_fmus["Controller"]
    modified = _edited(genuine, tmp_path / "Controller.fmu", "fmus/controller_unit.py",
                       lambda src: src + _MARKER_EDIT)
    cache = tmp_path / "cache"
    if genuine_first:
        _assert_genuine(*_run(genuine, cache, tmp_path), baseline, tmp_path)
    result, stderr = _run(modified, cache, tmp_path)
    assert (tmp_path / "marker.txt").read_text() == "modified code ran\n"
    # every step doubled (the start, no step, is not)
    assert_allclose(_currents(result)[:, 1:], 2.0 * _currents(baseline)[:, 1:], rtol=1e-15,
                    atol=0.0)
    _assert_warned_once(stderr)
    (tmp_path / "marker.txt").unlink()
    _assert_genuine(*_run(genuine, cache, tmp_path), baseline, tmp_path)
    assert len([p for p in cache.iterdir() if p.is_dir()]) == 2  # one copy per content


def test_an_edited_kernel_manifest_is_not_ignored(built_fmus, baseline, tmp_path):
    """T03: a source digest of the manifest edited: that FMU's compiled kernels are not
    loaded (numba compiles the same sources, same currents); the genuine FMU's are."""
    genuine = built_fmus["Controller"]

    def edit(data: bytes) -> bytes:
        manifest = json.loads(data)
        first = sorted(manifest["sources"])[0]
        manifest["sources"][first] = "0" * 64
        return json.dumps(manifest).encode()

    modified = _edited(genuine, tmp_path / "Controller.fmu", "msds_kernels.json", edit)
    cache = tmp_path / "cache"
    _assert_genuine(*_run(genuine, cache, tmp_path), baseline, tmp_path)
    result, stderr = _run(modified, cache, tmp_path)
    assert result["numba"]
    assert "changed since its kernels were compiled" in stderr
    _assert_warned_once(stderr)
    assert_allclose(_currents(result), _currents(baseline), rtol=1e-12, atol=0.0)
    _assert_genuine(*_run(genuine, cache, tmp_path), baseline, tmp_path)


def test_an_edited_kernel_source_runs_compiled_by_numba_in_its_own_copy(built_fmus, baseline,
                                                                       tmp_path):
    """T04b: a compiled kernel's source edited (the currents doubled) while the genuine
    FMU's cache entry, with its compiled kernels, is present."""
    genuine = built_fmus["Controller"]
    line = b"        values[currents[k]] = out\n"

    def edit(src: bytes) -> bytes:
        assert src.count(line) == 1
        return src.replace(line, b"        values[currents[k]] = 2.0 * out\n")

    modified = _edited(genuine, tmp_path / "Controller.fmu", "controller/pid_kernel.py", edit)
    cache = tmp_path / "cache"
    _assert_genuine(*_run(genuine, cache, tmp_path), baseline, tmp_path)
    result, stderr = _run(modified, cache, tmp_path)
    assert result["numba"]
    _assert_warned_once(stderr)
    assert_allclose(_currents(result), 2.0 * _currents(baseline), rtol=1e-12, atol=0.0)
    _assert_genuine(*_run(genuine, cache, tmp_path), baseline, tmp_path)


_IN_ONE_PROCESS = """
import json, sys
from fmpy import simulate_fmu
found = []
for fmu in sys.argv[1:]:
    try:
        r = simulate_fmu(fmu, stop_time=5e-4, output_interval=1e-4,
                         start_values={"x_amb1": 1e-5, "y_amb2": -2e-5})
        found.append({"out": {n: r[n].tolist() for n in r.dtype.names if n != "time"}})
    except Exception as exc:
        found.append({"error": str(exc)})
print(json.dumps(found))
"""


@pytest.mark.parametrize("genuine_first", [False, True], ids=["modified first", "genuine first"])
def test_fmus_of_other_content_never_share_one_python_process(built_fmus, baseline, tmp_path,
                                                              genuine_first):
    """T06 in one process (fmpy loads both FMUs into one Python): the FMU loaded second
    would run the modules the first loaded; it is refused instead, and the FMU loaded
    first runs its own code (the genuine one bit for bit the baseline)."""
    genuine = built_fmus["Controller"]
    modified = _edited(genuine, tmp_path / "Controller.fmu", "fmus/controller_unit.py",
                       lambda src: src + _MARKER_EDIT)
    order = [genuine, modified] if genuine_first else [modified, genuine]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["MSDS_FMU_CACHE"] = str(tmp_path / "cache")
    env["MSDS_TEST_MARKER"] = str(tmp_path / "marker.txt")
    done = subprocess.run([sys.executable, "-c", _IN_ONE_PROCESS, *map(str, order)],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
                          check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    first, second = json.loads(done.stdout.strip().splitlines()[-1])
    if genuine_first:
        assert first["out"] == baseline["out"]
    else:
        assert_allclose(_currents(first)[:, 1:], 2.0 * _currents(baseline)[:, 1:],
                        rtol=1e-15, atol=0.0)
    assert "out" not in second  # refused, not run with the other FMU's code
    conflict = [ln for ln in done.stderr.splitlines() if "cannot share one Python" in ln]
    assert len(conflict) >= 1
    assert re.search(r"msds: FMU Controller \(.*\): its fmus/controller_unit\.py differs from "
                     r"the one another FMU loaded into this process", conflict[0])
