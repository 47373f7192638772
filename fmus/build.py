"""Build the three FMUs (DualRotor, AMB, Controller) with pythonfmu, only when needed.

:func:`build_fmus` stages, in a temporary folder, exactly what each FMU runs: the
import closure of its FMU script over the project packages (found by parsing the
imports, :func:`_runtime_files`) and the data files of the package folders it ships
(the reference model, ``fmus/model_data/reference_msds.toml``, ships with its reader).
So each FMU ships ``kernels`` (the kernels' decorator), the DualRotor ``fmus`` and
``rotor_fe``, the AMB ``fmus`` and ``amb_nmcm``, the Controller ``fmus`` and
``controller``, each only the modules it imports. Each unit's kernels are compiled ahead
of time into its staged packages
(:func:`fmus.kernel_cache.export_unit_kernels`), so the FMU runs without numba. A SHA-256
over the staged files (relative paths and contents), the FMU scripts, the pythonfmu
version and the project version is kept in ``<dest>/manifest.json``; the FMUs are rebuilt when it
changes, when one is missing, or on ``force``. The FMUs are written next to each
other and replaced atomically, the manifest last. After a build, the cache entries no
FMU used for 30 days are removed (:mod:`fmus.cache_pruning`).

Interrupted builds. Everything a build puts in the temporary directory is under one
folder of its own (:func:`fmus.build_scratch.build_scratch`), removed when the build
ends, by an error or a signal too; its child processes end with it, ``kill -9``
included (:mod:`fmus.child_processes`); a build starts by removing the folders of builds
killed before (:func:`fmus.build_scratch.remove_stale_scratch`).

The model description is generated in this process from the imported unit classes
(pythonfmu instantiates each slave): after editing a unit, build in a fresh process.
"""

from __future__ import annotations

import ast
import hashlib
import importlib
import json
import os
import shutil
import sys
import tempfile
import time
import uuid
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from fmus.build_location import build_root
from fmus.build_scratch import build_scratch, remove_stale_scratch
from fmus.built_files import changed_files, damage_notice, file_digests
from fmus.cache_pruning import prune_caches
from fmus.example_fmus import build_operation_signals, build_pid_board
from fmus.fmu_binary import FMUBinaryError, compile_shim, install_binaries, runtime_record
from fmus.fmu_bootstrap import DIGEST_FILE, content_digest, shipped_files
from fmus.gcc import CompileError
from fmus.kernel_cache import UNITS, KernelExportError, export_unit_kernels, warm_kernel_caches
from fmus.model_description import package_version

__all__ = ["EXAMPLE_FMU", "FMU_SCRIPTS", "SIGNALS_FMU", "FMUBuildError", "build_fmus",
           "build_script_fmus", "default_dest", "fmu_paths", "source_digest"]

REPO_ROOT = Path(__file__).resolve().parents[1]
#: Model identifier (= FMU file stem) -> FMU script in ``fmus/``.
FMU_SCRIPTS: dict[str, str] = {
    "DualRotor": "fmu_dual_rotor.py",
    "AMB": "fmu_amb.py",
    "Controller": "fmu_controller.py",
}
#: Project packages an FMU may ship (each FMU ships the import closure of its script).
_PACKAGES = ("kernels", "rotor_fe", "amb_nmcm", "controller", "fmus")
_MANIFEST = "manifest.json"
#: Run before the shipped packages by every FMU script, as top-level ``msds_fmu_bootstrap``.
_BOOTSTRAP, _BOOTSTRAP_MODULE = "fmu_bootstrap.py", "msds_fmu_bootstrap"
#: The example vendor controller (C, :mod:`fmus.example_fmus`), built next to the units.
EXAMPLE_FMU = "PIDBoard.fmu"
#: The operation-signal generator (C, :mod:`fmus.example_fmus`) of an exported SSP.
SIGNALS_FMU = "OperationSignals.fmu"
#: Unit modules imported before building (see :func:`_import_units`).
_UNIT_MODULES = ("fmus.slave", "fmus.dual_rotor_unit", "fmus.amb_unit", "fmus.controller_unit")


class FMUBuildError(RuntimeError):
    """The FMUs cannot be built here (no pythonfmu binary for the platform, bad sources)."""


def default_dest() -> Path:
    """Default output folder: ``build/fmus`` in the checkout (git-ignored), or in the
    user's cache for an installed package (:func:`fmus.build_location.build_root`)."""
    return build_root() / "fmus"


def fmu_paths(dest: Path | None = None) -> dict[str, Path]:
    """Paths of the FMUs by model identifier (whether built or not).

    Parameters
    ----------
    dest : Path, optional
        Output folder; default :func:`default_dest`.
    """
    folder = default_dest() if dest is None else Path(dest)
    return {name: folder / f"{name}.fmu" for name in FMU_SCRIPTS}


def _module_file(root: Path, module: str) -> Path | None:
    """The file of a project module (``pkg/mod.py`` or ``pkg/__init__.py``), if any."""
    if module.split(".")[0] not in _PACKAGES:
        return None
    base = root.joinpath(*module.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _imported_modules(path: Path, module: str) -> set[str]:
    """Every module name an ``import`` in ``path`` may load (function-level ones too).

    ``from a.b import c`` yields ``a``, ``a.b`` and ``a.b.c`` (``c`` may be a
    submodule); relative imports are resolved against ``module``.
    """
    tree = ast.parse(path.read_bytes(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            targets = [base] + [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        for target in targets:
            parts = target.split(".")
            names.update(".".join(parts[: k + 1]) for k in range(len(parts)))
    return names


def _runtime_files(root: Path, script: Path) -> list[Path]:
    """The files one FMU needs, relative to ``root`` (the repository), sorted.

    The import closure of the FMU script over the project packages (every module an
    import in a shipped module may load, parent packages included), plus the data
    files (non-Python) of every shipped package folder, e.g. the reference model.
    """
    for package in _PACKAGES:
        if not (root / package / "__init__.py").is_file():
            raise FMUBuildError(f"package {package}/ not found under {root}")
    pending = sorted(_imported_modules(script, script.stem))
    seen: set[str] = set()
    files: set[Path] = set()
    while pending:
        module = pending.pop()
        if module in seen:
            continue
        seen.add(module)
        path = _module_file(root, module)
        if path is None:
            continue
        files.add(path.relative_to(root))
        pending += sorted(_imported_modules(path, module) - seen)
    for folder in {f.parent for f in files}:
        files.update(p.relative_to(root) for p in (root / folder).iterdir()
                     if p.is_file() and p.suffix not in (".py", ".pyc"))
    return sorted(files)


def _sources(root: Path) -> list[tuple[str, Path]]:
    """(relative path, file) of everything the FMUs may be built from, under ``root``:
    every file of the project packages (a superset of what the FMUs ship, cheap to
    list: the import closure is parsed only when building), the scripts and tools."""
    files = []
    for package in _PACKAGES:
        for path in (root / package).rglob("*"):
            rel = path.relative_to(root)
            if path.is_file() and "__pycache__" not in rel.parts and path.suffix != ".pyc":
                files.append((rel.as_posix(), path))
    return sorted(files)


def _digest(sources: list[tuple[str, Path]]) -> str:
    import pythonfmu

    digest = hashlib.sha256()
    digest.update(f"pythonfmu {pythonfmu.__version__}\nversion {package_version()}\n".encode())
    digest.update(runtime_record().encode())  # the Python the binary will load
    for rel, path in sources:
        data = path.read_bytes()
        digest.update(f"{rel}\0{len(data)}\0".encode())
        digest.update(data)
    return digest.hexdigest()


def source_digest(root: Path | None = None) -> str:
    """SHA-256 (hex) of what the FMUs are built from.

    Covers the relative path and content of every file of the project packages (the
    FMU scripts, the shim and the example FMUs among them), the pythonfmu version, the
    project version and the Python runtime record.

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


def _stage(root: Path, scripts: dict[str, Path], stage: Path
           ) -> tuple[dict[str, list[Path]], dict[str, Path], str]:
    """Stage each FMU's run-time files into ``stage/<model>/project``, its script beside.

    ``scripts``: model identifier -> FMU script. Returns, by model identifier, the
    project folders (pythonfmu's project files) and the staged script, and the digest
    of the staged copies (what the FMUs will hold).
    """
    staged: dict[str, Path] = {}
    projects: dict[str, list[Path]] = {}
    script_paths: dict[str, Path] = {}
    for name, script in scripts.items():
        project, folder = stage / name / "project", stage / name / "scripts"
        for rel in _runtime_files(root, script):
            (project / rel).parent.mkdir(parents=True, exist_ok=True)
            staged[rel.as_posix()] = Path(shutil.copy2(root / rel, project / rel))
        folder.mkdir(parents=True)
        # the bootstrap module goes to the resources root (and next to the script, where
        # pythonfmu's builder imports it first), as a top-level module
        for where in (project, folder):
            shutil.copy2(root / "fmus" / _BOOTSTRAP, where / f"{_BOOTSTRAP_MODULE}.py")
        if name in UNITS:
            _export_kernels(project, name)
        (project / DIGEST_FILE).write_text(_packages_digest(project) + "\n", encoding="ascii")
        script_paths[name] = Path(shutil.copy2(script, folder / script.name))
        staged[f"fmus/{script.name}"] = script_paths[name]
        projects[name] = sorted(project.iterdir())
    for rel, path in _sources(root):  # the bootstrap, the shim, the tools
        staged.setdefault(rel, path)
    return projects, script_paths, _digest(sorted(staged.items()))


def _packages_digest(project: Path) -> str:
    """The :func:`fmus.fmu_bootstrap.content_digest` the FMU of the staged ``project``
    will compute from its resources at every start: the staged packages and compiled
    kernels, and pythonfmu's modules, which its builder adds (every ``*.py`` beside
    ``pythonfmu/builder.py``) to ``resources/pythonfmu``."""
    import pythonfmu

    embedded = sorted(Path(pythonfmu.__file__).parent.glob("*.py"))
    files = shipped_files(str(project)) + [(f"pythonfmu/{p.name}", str(p)) for p in embedded]
    return content_digest(sorted(files))


def _export_kernels(project: Path, name: str) -> None:
    """Compile the unit's kernels ahead of time into its staged packages, if this
    machine can (:func:`fmus.kernel_cache.export_unit_kernels`); otherwise warn: the
    FMU then compiles them with numba at its first run, once per machine."""
    try:
        export_unit_kernels(project, name)
    except KernelExportError as exc:
        warnings.warn(f"{exc}; the {name} FMU will compile its kernels with numba at its "
                      "first run", stacklevel=3)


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


def _build_scripts(root: Path, scripts: dict[str, Path], dest: Path) -> str:
    """Build one FMU per script into ``dest`` (``<model>.fmu``); the sources' digest."""
    from pythonfmu.builder import FmuBuilder

    _import_units()
    dest.mkdir(parents=True, exist_ok=True)
    script_modules = [s.stem for s in scripts.values()] + [_BOOTSTRAP_MODULE]
    with tempfile.TemporaryDirectory(prefix="msds_fmus_") as tmp, \
            _restored_import_state(script_modules):
        projects, staged, digest = _stage(root, scripts, Path(tmp) / "stage")
        out = Path(tmp) / "out"
        out.mkdir()
        try:
            shim = compile_shim(Path(tmp) / "shim.so")
        except FMUBinaryError as exc:
            raise FMUBuildError(str(exc)) from exc
        record = runtime_record()
        built = {}
        for name, script in staged.items():
            fmu = Path(FmuBuilder.build_FMU(script, dest=out, project_files=projects[name]))
            if fmu.name != f"{name}.fmu":
                raise FMUBuildError(f"{script.name} built {fmu.name}, expected {name}.fmu")
            install_binaries(fmu, name, shim, record)
            built[name] = fmu
        for name, fmu in built.items():
            # copy into dest under a unique name, then rename: readers and concurrent
            # builders never see a partial FMU
            partial = dest / f".{name}.{os.getpid()}.{uuid.uuid4().hex}.part"
            shutil.copyfile(fmu, partial)
            os.replace(partial, dest / f"{name}.fmu")
    return digest


def _build_all(root: Path, dest: Path) -> tuple[dict[str, Path], str]:
    """Build the three FMUs into ``dest``; their paths and the digest of their sources."""
    digest = _build_scripts(root, {n: root / "fmus" / s for n, s in FMU_SCRIPTS.items()},
                            dest)
    paths = fmu_paths(dest)
    try:
        build_pid_board(dest)
        build_operation_signals(dest)
    except CompileError as exc:
        raise FMUBuildError(str(exc)) from exc
    try:
        warm_kernel_caches(paths)
    except RuntimeError as exc:
        raise FMUBuildError(str(exc)) from exc
    return paths, digest


def build_script_fmus(scripts: dict[str, Path], dest: Path) -> dict[str, Path]:
    """Build FMUs from FMU scripts of one's own, exactly as the units' FMUs are built.

    For FMUs that wrap a project unit differently (the benchmarks' idle units, which
    measure the FMI boundary alone): each script imports :mod:`fmus.slave` and the
    unit modules it wraps and defines one :class:`fmus.slave.UnitSlave` subclass named
    as its model identifier; it begins like ``fmus/fmu_amb.py`` (the bootstrap). Always
    builds; the kernels are compiled into the cache (the variants of
    :data:`fmus.kernel_cache.VARIANTS` do not apply: one default run each).

    Parameters
    ----------
    scripts : dict of str to Path
        Model identifier (the class name) -> FMU script (any folder).
    dest : Path
        Output folder; the FMUs are ``dest/<model>.fmu``.
    """
    if not FMU_SCRIPTS.keys().isdisjoint(scripts):
        raise FMUBuildError(f"build_script_fmus: the model identifiers {sorted(scripts)} "
                            f"must differ from the units' {sorted(FMU_SCRIPTS)}")
    dest = Path(dest)
    remove_stale_scratch()
    with build_scratch():
        _build_scripts(REPO_ROOT, {n: Path(p).resolve() for n, p in scripts.items()}, dest)
        paths = {name: dest / f"{name}.fmu" for name in scripts}
        try:
            warm_kernel_caches(paths)
        except RuntimeError as exc:
            raise FMUBuildError(str(exc)) from exc
    return paths


def build_fmus(dest: Path | None = None, force: bool = False) -> dict[str, Path]:
    """Build the DualRotor, AMB and Controller FMUs if their sources changed.

    Parameters
    ----------
    dest : Path, optional
        Output folder; default ``<repo>/build/fmus``. Holds ``DualRotor.fmu``,
        ``AMB.fmu``, ``Controller.fmu``, the example vendor controller ``PIDBoard.fmu``
        (C, :mod:`fmus.example_fmus`) and ``manifest.json``.
    force : bool
        Rebuild even if the FMUs are up to date.

    Returns
    -------
    dict of str to Path
        Path of each unit's FMU by model identifier (not the C FMUs').

    Raises
    ------
    FMUBuildError
        If pythonfmu has no FMU binary for this platform, or the sources are incomplete.
    """
    import pythonfmu
    from pythonfmu.builder import FmuBuilder
    from pythonfmu.osutil import get_platform

    dest = default_dest() if dest is None else Path(dest)
    remove_stale_scratch()  # what builds killed before could not remove
    digest = source_digest(REPO_ROOT)
    paths = fmu_paths(dest)
    manifest = _read_manifest(dest)
    files = [*paths.values(), dest / EXAMPLE_FMU, dest / SIGNALS_FMU]
    if not force and manifest.get("sha256") == digest and all(p.is_file() for p in files):
        changed = changed_files(manifest.get("files"), files)
        if not changed:
            return paths
        print(damage_notice(changed[0]), file=sys.stderr)
    if not FmuBuilder.has_binary():
        raise FMUBuildError(f"pythonfmu {pythonfmu.__version__} has no FMU binary for "
                            f"platform {get_platform()!r}; the FMUs cannot run here")
    (dest / _MANIFEST).unlink(missing_ok=True)
    started = time.perf_counter()
    with build_scratch():
        paths, digest = _build_all(REPO_ROOT, dest)
    pruned = prune_caches()  # the caches' entries no FMU used for 30 days
    manifest = {
        "sha256": digest,
        "pythonfmu": pythonfmu.__version__,
        "version": package_version(),
        "fmus": {name: path.name for name, path in paths.items()},
        "example": EXAMPLE_FMU,
        "signals": SIGNALS_FMU,
        "build_time_s": round(time.perf_counter() - started, 3),
        "pruned_cache_folders": len(pruned),
        "files": file_digests(files),  # checked before the FMUs are reused
    }
    (dest / _MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    return paths
