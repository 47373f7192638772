"""Build the three FMUs (DualRotor, AMB, Controller) with pythonfmu, only when needed.

:func:`build_fmus` stages, in a temporary folder, exactly what the FMUs run: the
packages ``rotor_fe``, ``amb_nmcm``, ``controller`` and ``fmus`` (without this module
and the FMU scripts) and, from ``scenarios``, ``__init__.py``, ``model_file.py`` and
``models/*.toml`` (the reference model ships in every FMU). A SHA-256 over the staged
files (relative paths and contents), the FMU scripts, the pythonfmu version and the
project version is kept in ``<dest>/manifest.json``; the FMUs are rebuilt when it
changes, when one is missing, or on ``force``. The FMUs are written next to each
other and replaced atomically, the manifest last.

The model description is generated in this process from the imported unit classes
(pythonfmu instantiates each slave): after editing a unit, build in a fresh process.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import shutil
import sys
import tempfile
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from fmus.model_description import package_version

__all__ = ["FMU_SCRIPTS", "FMUBuildError", "build_fmus", "default_dest", "fmu_paths",
           "source_digest"]

REPO_ROOT = Path(__file__).resolve().parents[1]
#: Model identifier (= FMU file stem) -> FMU script in ``fmus/``.
FMU_SCRIPTS: dict[str, str] = {
    "DualRotor": "fmu_dual_rotor.py",
    "AMB": "fmu_amb.py",
    "Controller": "fmu_controller.py",
}
_PACKAGES = ("rotor_fe", "amb_nmcm", "controller", "fmus")
_SCENARIO_FILES = ("__init__.py", "model_file.py")
_MANIFEST = "manifest.json"
#: Run before the shipped packages by every FMU script, as top-level ``msds_fmu_bootstrap``.
_BOOTSTRAP, _BOOTSTRAP_MODULE = "fmu_bootstrap.py", "msds_fmu_bootstrap"
#: Files of ``fmus/`` that are build tools, not run-time code.
_BUILD_ONLY = frozenset({"build.py", *FMU_SCRIPTS.values()})
#: Unit modules imported before building (see :func:`_import_units`).
_UNIT_MODULES = ("fmus.slave", "fmus.dual_rotor_unit", "fmus.amb_unit", "fmus.controller_unit")


class FMUBuildError(RuntimeError):
    """The FMUs cannot be built here (no pythonfmu binary for the platform, bad sources)."""


def default_dest() -> Path:
    """Default output folder: ``<repo>/build/fmus`` (git-ignored)."""
    return REPO_ROOT / "build" / "fmus"


def fmu_paths(dest: Path | None = None) -> dict[str, Path]:
    """Paths of the FMUs by model identifier (whether built or not).

    Parameters
    ----------
    dest : Path, optional
        Output folder; default :func:`default_dest`.
    """
    folder = default_dest() if dest is None else Path(dest)
    return {name: folder / f"{name}.fmu" for name in FMU_SCRIPTS}


def _runtime_files(root: Path) -> list[Path]:
    """Files the FMUs need, relative to ``root`` (the repository), sorted."""
    files: list[Path] = []
    for package in _PACKAGES:
        folder = root / package
        if not (folder / "__init__.py").is_file():
            raise FMUBuildError(f"package {package}/ not found under {root}")
        for path in folder.rglob("*"):
            rel = path.relative_to(root)
            if (path.is_file() and "__pycache__" not in rel.parts and path.suffix != ".pyc"
                    and not (package == "fmus" and rel.name in _BUILD_ONLY
                             and len(rel.parts) == 2)):
                files.append(rel)
    scenarios = root / "scenarios"
    files += [Path("scenarios", name) for name in _SCENARIO_FILES
              if (scenarios / name).is_file()]
    models = sorted(p.relative_to(root) for p in (scenarios / "models").glob("*.toml"))
    if not models:
        raise FMUBuildError(f"no model data file in {scenarios / 'models'}")
    return sorted(files + models)


def _sources(root: Path) -> list[tuple[str, Path]]:
    """(relative path, file) of everything the FMUs are built from, under ``root``."""
    files = [(rel.as_posix(), root / rel) for rel in _runtime_files(root)]
    return files + [(f"fmus/{s}", root / "fmus" / s) for s in FMU_SCRIPTS.values()]


def _digest(sources: list[tuple[str, Path]]) -> str:
    import pythonfmu

    digest = hashlib.sha256()
    digest.update(f"pythonfmu {pythonfmu.__version__}\nversion {package_version()}\n".encode())
    for rel, path in sources:
        data = path.read_bytes()
        digest.update(f"{rel}\0{len(data)}\0".encode())
        digest.update(data)
    return digest.hexdigest()


def source_digest(root: Path | None = None) -> str:
    """SHA-256 (hex) of what the FMUs are built from.

    Covers the relative path and content of each file staged into the FMUs and of
    the FMU scripts, the pythonfmu version and the project version.

    Parameters
    ----------
    root : Path, optional
        Repository root; default the one holding this module.
    """
    return _digest(_sources(REPO_ROOT if root is None else Path(root)))


def _read_manifest(dest: Path) -> dict[str, object]:
    try:
        manifest = json.loads((dest / _MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return manifest if isinstance(manifest, dict) else {}


def _stage(root: Path, stage: Path) -> tuple[list[Path], dict[str, Path], str]:
    """Copy the run-time files to ``stage/project``, the scripts to ``stage/scripts``.

    Returns the project folders (pythonfmu's project files), the staged script by
    model identifier and the digest of the staged copy (what the FMUs will hold).
    """
    project, scripts = stage / "project", stage / "scripts"
    staged: list[tuple[str, Path]] = []  # in the order of _sources
    for rel in _runtime_files(root):
        (project / rel).parent.mkdir(parents=True, exist_ok=True)
        staged.append((rel.as_posix(), Path(shutil.copy2(root / rel, project / rel))))
    scripts.mkdir(parents=True)
    # the bootstrap module goes to the resources root (and next to the scripts, where
    # pythonfmu's builder imports them first), as a top-level module
    for folder in (project, scripts):
        shutil.copy2(root / "fmus" / _BOOTSTRAP, folder / f"{_BOOTSTRAP_MODULE}.py")
    script_paths = {}
    for name, script in FMU_SCRIPTS.items():
        script_paths[name] = Path(shutil.copy2(root / "fmus" / script, scripts / script))
        staged.append((f"fmus/{script}", script_paths[name]))
    return sorted(project.iterdir()), script_paths, _digest(staged)


def _import_units() -> None:
    """Import the unit modules (and so their packages) from their installed location.

    pythonfmu imports the FMU script with its temporary copy of the project first on
    ``sys.path``; a package not imported yet would then be imported from that folder,
    which is deleted after the build.
    """
    for module in _UNIT_MODULES:
        importlib.import_module(module)


@contextmanager
def _restored_import_state(script_modules: list[str]) -> Iterator[None]:
    """Undo pythonfmu's ``sys.path`` insertions and its import of the FMU scripts."""
    saved_path = list(sys.path)
    saved_finders = set(sys.path_importer_cache)
    try:
        yield
    finally:
        sys.path[:] = saved_path
        for entry in set(sys.path_importer_cache) - saved_finders:
            sys.path_importer_cache.pop(entry, None)
        for module in script_modules:
            sys.modules.pop(module, None)
        importlib.invalidate_caches()


def _build_all(root: Path, dest: Path) -> tuple[dict[str, Path], str]:
    """Build the three FMUs into ``dest``; their paths and the digest of their sources."""
    from pythonfmu.builder import FmuBuilder

    _import_units()
    paths = fmu_paths(dest)
    dest.mkdir(parents=True, exist_ok=True)
    script_modules = [Path(s).stem for s in FMU_SCRIPTS.values()] + [_BOOTSTRAP_MODULE]
    with tempfile.TemporaryDirectory(prefix="msds_fmus_") as tmp, \
            _restored_import_state(script_modules):
        project_files, scripts, digest = _stage(root, Path(tmp) / "stage")
        out = Path(tmp) / "out"
        out.mkdir()
        built = {}
        for name, script in scripts.items():
            fmu = Path(FmuBuilder.build_FMU(script, dest=out, project_files=project_files))
            if fmu.name != f"{name}.fmu":
                raise FMUBuildError(f"{script.name} built {fmu.name}, expected {name}.fmu")
            built[name] = fmu
        for name, fmu in built.items():
            # copy into dest under a unique name, then rename: readers and concurrent
            # builders never see a partial FMU
            partial = dest / f".{name}.{os.getpid()}.{uuid.uuid4().hex}.part"
            shutil.copyfile(fmu, partial)
            os.replace(partial, paths[name])
    return paths, digest


def build_fmus(dest: Path | None = None, force: bool = False) -> dict[str, Path]:
    """Build the DualRotor, AMB and Controller FMUs if their sources changed.

    Parameters
    ----------
    dest : Path, optional
        Output folder; default ``<repo>/build/fmus``. Holds ``DualRotor.fmu``,
        ``AMB.fmu``, ``Controller.fmu`` and ``manifest.json``.
    force : bool
        Rebuild even if the FMUs are up to date.

    Returns
    -------
    dict of str to Path
        FMU path by model identifier.

    Raises
    ------
    FMUBuildError
        If pythonfmu has no FMU binary for this platform, or the sources are incomplete.
    """
    import pythonfmu
    from pythonfmu.builder import FmuBuilder
    from pythonfmu.osutil import get_platform

    dest = default_dest() if dest is None else Path(dest)
    digest = source_digest(REPO_ROOT)
    paths = fmu_paths(dest)
    manifest = _read_manifest(dest)
    if (not force and manifest.get("sha256") == digest
            and all(p.is_file() for p in paths.values())):
        return paths
    if not FmuBuilder.has_binary():
        raise FMUBuildError(f"pythonfmu {pythonfmu.__version__} has no FMU binary for "
                            f"platform {get_platform()!r}; the FMUs cannot run here")
    (dest / _MANIFEST).unlink(missing_ok=True)
    started = time.perf_counter()
    paths, digest = _build_all(REPO_ROOT, dest)
    manifest = {
        "sha256": digest,
        "pythonfmu": pythonfmu.__version__,
        "version": package_version(),
        "fmus": {name: path.name for name, path in paths.items()},
        "build_time_s": round(time.perf_counter() - started, 3),
    }
    (dest / _MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    return paths
