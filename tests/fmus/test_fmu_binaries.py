"""What the Python FMUs' binaries need of the machine they run on (issue 21, item 5).

Their ELF files (the shim, its process lock, pythonfmu's binary, the compiled kernels)
record no run path (the builder's folders mean nothing elsewhere), and the newest glibc
symbol version they reference is the minimum the user guide states. A fresh process running
each FMU in each of its variants imports numpy but neither numba nor, except for the
AMB's ``fem-map`` law, scipy: what the model descriptions say.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

GUIDE = Path(__file__).resolve().parents[2] / "docs" / "guide" / "fmus-in-other-tools.md"
#: Start values of each run of the import check, per FMU.
RUNS = {"DualRotor": [{}, {"amb_coupling": "force"}],
        "AMB": [{}, {"model": "linear"}, {"model": "fem-map"}],
        "Controller": [{}]}

_IMPORTS = textwrap.dedent("""
    import json, sys
    from fmpy import simulate_fmu
    path, start = sys.argv[1], json.loads(sys.argv[2])
    before = sorted(m for m in ("numpy", "scipy", "numba") if m in sys.modules)
    simulate_fmu(path, stop_time=3e-4, output_interval=1e-4, start_values=start)
    print(json.dumps([before, sorted(m for m in ("numpy", "scipy", "numba")
                                     if m in sys.modules)]))
""")


def _elf_files(fmus: dict[str, Path], folder: Path) -> list[Path]:
    files = []
    for name, fmu in fmus.items():
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder / name)
        files += [p for p in (folder / name).rglob("*.so")]
    assert len(files) >= 4 * len(fmus)  # shim, lock, pythonfmu's, kernels
    return sorted(files)


def test_no_binary_records_a_run_path(built_fmus, tmp_path):
    for path in _elf_files(built_fmus, tmp_path):
        dynamic = subprocess.run(["readelf", "-d", str(path)], capture_output=True, text=True,
                                 check=True).stdout
        assert "RUNPATH" not in dynamic and "RPATH" not in dynamic, (path, dynamic)


def _glibc(path: Path) -> tuple[int, int]:
    symbols = subprocess.run(["objdump", "-T", str(path)], capture_output=True, text=True,
                             check=True).stdout
    versions = [tuple(map(int, v.split("."))) for v in re.findall(r"GLIBC_(\d+\.\d+)", symbols)]
    return max(versions, default=(0, 0))


def test_the_guide_states_the_glibc_the_binaries_need(built_fmus, tmp_path):
    measured = max(_glibc(p) for p in _elf_files(built_fmus, tmp_path))
    stated = re.findall(r"need glibc ≥ (\d+)\.(\d+) \(measured", GUIDE.read_text(encoding="utf-8"))
    assert [tuple(map(int, s)) for s in stated] == [measured]


@pytest.mark.parametrize("name", list(RUNS))
def test_a_fresh_process_imports_numpy_only(built_fmus, tmp_path, name):
    md = read_model_description(str(built_fmus[name]))
    for start in RUNS[name]:
        done = subprocess.run([sys.executable, "-I", "-c", _IMPORTS, str(built_fmus[name]),
                               json.dumps(start)], cwd=tmp_path, capture_output=True,
                              text=True, timeout=300, check=False)
        assert done.returncode == 0, done.stderr
        before, after = json.loads(done.stdout.strip().splitlines()[-1])
        assert before == [] or before == ["numpy"]  # fmpy's own
        fem_map = start.get("model") == "fem-map"
        assert after == (["numpy", "scipy"] if fem_map else ["numpy"]), start
    assert "needs Python 3.11 with numpy at run time" in md.description
    assert ("scipy" in md.description) == (name == "AMB")
