"""The distributions ``python -m build`` makes hold every file the packages read.

The source tree (the packages, ``pyproject.toml``, ``MANIFEST.in``, README, examples,
tests) is copied to a temporary folder and built there, as CI and a user build it: the
sdist, then the wheel from the unpacked sdist. The wheel must hold exactly the files of
the packages in the source tree (every module and every data file: model files, the C
sources of the FMU shim, of the standalone FMUs, of the example FMUs and of the
master's exchange, the FEM table, the scenario and system files), so a data file added
to a package but not declared in ``[tool.setuptools.package-data]`` fails here.

About 10 s (the build runs setuptools in subprocesses; in an isolated environment,
pip installs setuptools into it first, from its cache or PyPI): the venv's setuptools
is used as it is (``--no-isolation``) only when it meets the build-system requirement.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from importlib import metadata
from pathlib import Path, PurePosixPath

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
#: The top-level packages the wheel ships (``[tool.setuptools.packages.find] include``).
PACKAGES = tuple(p.rstrip("*") for p in PYPROJECT["tool"]["setuptools"]["packages"]["find"]
                 ["include"])
#: Not part of a distribution: caches of Python and numba, build output, environments.
_NOT_SOURCES = (".git", ".venv", "venv", "build", "dist", "out", "__pycache__", "*.egg-info",
                ".pytest_cache", ".ruff_cache", "*.pyc", "*.nbi", "*.nbc", "site")
#: Data files read at run time, by the module reading them (a check of the list below).
RUNTIME_DATA = (
    "amb_nmcm/fem/force_table.json",                     # amb_nmcm.fem.force_table
    "fmus/model_data/reference_msds.toml",               # fmus.model_data.records
    "fmus/model_data/paper_controller_msds.toml",
    "fmus/model_data/fem_calibrated_msds.toml",
    "fmus/shim/msds_fmi2_shim.c",                        # fmus.fmu_binary
    "fmus/shim/python_runtime.c",
    "fmus/shim/python_runtime.h",
    "fmus/shim/process_lock.c",
    "fmus/examples/pid_board/pid_board.c",               # fmus.example_fmus
    "fmus/examples/pid_board/modelDescription.xml",
    "fmus/examples/operation_signals/operation_signals.c",
    "fmus/examples/operation_signals/modelDescription.xml",
    "fmus/standalone/c/fmi2_standalone.c",               # fmus.standalone.build
    "fmus/standalone/c/instance.h",
    "fmus/standalone/c/exports.map",
    "scenarios/cosim/fmi/exchange.c",                    # scenarios.cosim.fmi.exchange
    "scenarios/fig10_loaded.toml",                       # scenarios.runs.scenario_file
    "scenarios/fig9_unloaded.toml",
    "scenarios/fig10_pid_board.toml",
    "scenarios/fig10_udp_controller.toml",
    "scenarios/fig10_paper_controller.toml",
    "scenarios/systems/conventional_msds.toml",          # scenarios.cosim.system.description
)


def _excluded(path: Path) -> bool:
    return any(path.match(pattern) for pattern in _NOT_SOURCES)


def _package_files() -> set[str]:
    """Every file of the packages in the source tree, caches left out."""
    files = set()
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*"):
            rel = path.relative_to(ROOT)
            if path.is_file() and not any(_excluded(Path(p)) for p in rel.parts):
                files.add(rel.as_posix())
    return files


def _isolation_flags() -> list[str]:
    """``--no-isolation`` if this environment's setuptools meets the build requirement."""
    wanted = PYPROJECT["build-system"]["requires"]
    assert wanted[0].startswith("setuptools>="), wanted
    need = tuple(int(p) for p in wanted[0].removeprefix("setuptools>=").split("."))
    try:
        have = tuple(int(p) for p in metadata.version("setuptools").split(".")[:len(need)])
    except (metadata.PackageNotFoundError, ValueError):
        return []
    return ["--no-isolation"] if len(wanted) == 1 and have >= need else []


@pytest.fixture(scope="module")
def distributions(tmp_path_factory) -> dict[str, Path]:
    """The sdist and the wheel built from a copy of the source tree."""
    pytest.importorskip("build", reason="python -m build: pip install -e '.[test]'")
    work = tmp_path_factory.mktemp("packaging")
    source = work / "source"
    shutil.copytree(ROOT, source, ignore=lambda folder, names: [
        n for n in names if _excluded(Path(n))])
    done = subprocess.run([sys.executable, "-m", "build", *_isolation_flags(), "--outdir",
                           str(work / "dist"), str(source)],
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    (sdist,), (wheel,) = (work / "dist").glob("*.tar.gz"), (work / "dist").glob("*.whl")
    return {"sdist": sdist, "wheel": wheel}


def _wheel_files(wheel: Path) -> set[str]:
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
    return {n for n in names if not PurePosixPath(n).parts[0].endswith(".dist-info")}


def test_the_runtime_data_files_are_in_the_source_tree():
    missing = [f for f in RUNTIME_DATA if not (ROOT / f).is_file()]
    assert missing == []


def test_the_wheel_holds_exactly_the_packages_files(distributions):
    in_wheel = _wheel_files(distributions["wheel"])
    expected = _package_files()
    assert sorted(expected - in_wheel) == []  # undeclared data (package-data) or modules
    assert sorted(in_wheel - expected) == []  # something not in the source tree
    assert set(RUNTIME_DATA) <= in_wheel


def test_the_wheel_declares_the_msds_command_and_the_version(distributions):
    with zipfile.ZipFile(distributions["wheel"]) as archive:
        names = archive.namelist()
        entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
        assert "msds = scenarios.cli.main:main" in archive.read(entry_points).decode()
    assert distributions["wheel"].name == \
        f"msds_cosim-{PYPROJECT['project']['version']}-py3-none-any.whl"


def test_the_sdist_holds_the_examples_tests_and_every_wheel_file(distributions):
    with tarfile.open(distributions["sdist"]) as archive:
        names = {PurePosixPath(n) for n in archive.getnames()}
    top = PurePosixPath(distributions["sdist"].name.removesuffix(".tar.gz"))
    in_sdist = {n.relative_to(top).as_posix() for n in names if n != top}
    for wanted in ("pyproject.toml", "README.md", "CHANGELOG.md", "MANIFEST.in",
                   "examples/run_and_plot_disk1.py", "tests/test_packaging.py",
                   "tests/fmus/c_host/fmi2_cosim_host.c"):
        assert wanted in in_sdist, wanted
    assert sorted(_wheel_files(distributions["wheel"]) - in_sdist) == []
    assert [n for n in in_sdist if "__pycache__" in n or n.endswith((".pyc", ".nbi"))] == []
