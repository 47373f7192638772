"""Compile the FMUs' kernels once, at build time, so that no FMU compiles when it runs.

Two steps, both in fresh processes that see only the FMU's packages:

1. :func:`export_unit_kernels`, on each FMU's staged packages before they are zipped:
   :mod:`fmus.kernel_export` runs the unit in every variant of :data:`VARIANTS` and
   compiles the kernels it called ahead of time (``numba.pycc``) into an extension
   module the FMU ships (:mod:`kernels.compiled_kernel`). An FMU then starts without
   importing numba, on any machine with the same Python. The result is kept between
   builds, keyed by every file it is made from (:func:`_export_key`), and reused only
   if its files still have the SHA-256 recorded when it was kept
   (:func:`kept_entry_intact`).
2. :func:`warm_kernel_caches`, on the built FMUs: runs each in every variant through
   fmpy, as a host does. With the compiled kernels this only checks that they load;
   without them (no C compiler at build time, FMUs of one's own scripts) numba compiles
   and caches its machine code next to the FMU's stable package copy
   (:func:`fmus.fmu_bootstrap.stable_packages`), so one compilation serves every later
   instantiation.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from fmus.child_processes import run_child
from fmus.fmu_bootstrap import cache_homes

__all__ = ["ENTRY_LISTING", "UNITS", "VARIANTS", "KernelExportError", "compiled_store",
           "export_unit_kernels", "kept_entry_intact", "warm_kernel_caches",
           "write_entry_listing"]

#: Start values per FMU run by the warm-up (every combination that compiles other kernels).
VARIANTS: dict[str, tuple[dict[str, object], ...]] = {
    "DualRotor": ({"amb_coupling": "jacobian", "omega_inner": 200.0, "omega_outer": 240.0,
                   "load_force": 10.0, "i_limit": 3.0, "x_sampled_x_amb1": 1e-6},
                  {"amb_coupling": "force", "omega_inner": 200.0, "omega_outer": 240.0}),
    "AMB": ({"model": "nmcm", "x": 1e-5, "i_x": 0.5}, {"model": "linear", "x": 1e-5},
            {"model": "fem-map", "x": 1e-5, "i_x": 0.5}),
    "Controller": ({"x_amb1": 1e-5},),
}

#: Unit class (``module:Class``) of each FMU whose kernels are compiled ahead of time.
UNITS: dict[str, str] = {
    "DualRotor": "fmus.dual_rotor_unit:DualRotorUnit",
    "AMB": "fmus.amb_unit:AMBUnit",
    "Controller": "fmus.controller_unit:ControllerUnit",
}


class KernelExportError(RuntimeError):
    """The kernels could not be compiled ahead of time (no C compiler, numba error)."""


def _link_command() -> str:
    """This Python's command linking an extension module, without its run paths.

    A Python built with ``LDFLAGS=-Wl,-rpath,...`` (pyenv) records that run path in every
    extension it links; the kernels' module needs no library of its folder (not even
    libpython), and the path names the builder's folders (issue 21).
    """
    import re
    import sysconfig

    command = str(sysconfig.get_config_var("LDSHARED") or "gcc -shared")
    return " ".join(re.sub(r"\s*-Wl,(-rpath[,=]|-R)\S+", " ", command).split())


def _host_env() -> dict[str, str]:
    """This process's environment without the variables that would let a child
    process import the project from elsewhere than the FMU's packages."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}


def _export_key(packages: Path, name: str, script: Path) -> str:
    """SHA-256 of everything the compiled kernels are made from: the staged files, the
    unit and its variants, the export script, numba's version and the Python."""
    import hashlib
    import importlib.metadata
    import sysconfig

    key = hashlib.sha256()
    key.update(f"{UNITS[name]}\0{VARIANTS.get(name)!r}\0{sys.version}\0"
               f"{sysconfig.get_config_var('EXT_SUFFIX')}\0{_link_command()}\0"
               f"numba {importlib.metadata.version('numba')}\0".encode())
    key.update(script.read_bytes())
    for path in sorted(p for p in packages.rglob("*") if p.is_file()
                       and "__pycache__" not in p.parts):
        data = path.read_bytes()
        key.update(f"{path.relative_to(packages).as_posix()}\0{len(data)}\0".encode())
        key.update(data)
    return key.hexdigest()


#: File of a compiled-kernel store entry: the SHA-256 of each of its other files (JSON).
ENTRY_LISTING = "entry.sha256.json"


def _file_sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_entry_listing(entry: Path) -> None:
    """Record in ``entry`` (a store folder) the SHA-256 of each of its files."""
    import json

    listing = {p.name: _file_sha256(p) for p in sorted(entry.iterdir())
               if p.is_file() and p.name != ENTRY_LISTING}
    (entry / ENTRY_LISTING).write_text(json.dumps(listing, indent=1) + "\n", encoding="utf-8")


def kept_entry_intact(entry: Path) -> bool:
    """True if the store folder ``entry`` holds a manifest and exactly the files its
    listing names, each with its SHA-256: an entry damaged or edited since it was kept
    is not copied into an FMU."""
    import json

    from kernels.compiled_kernel import AOT_MANIFEST

    try:
        listing = json.loads((entry / ENTRY_LISTING).read_text(encoding="utf-8"))
        files = {p.name: p for p in entry.iterdir() if p.name != ENTRY_LISTING}
        return (isinstance(listing, dict) and AOT_MANIFEST in files
                and set(files) == set(listing)
                and all(_file_sha256(files[n]) == listing[n] for n in files))
    except (OSError, ValueError):
        return False


def compiled_store() -> Path:
    """Where compiled kernels are kept between builds, by :func:`_export_key`."""
    return Path(cache_homes()[0]) / "compiled-kernels"


def _compile(packages: Path, name: str, script: Path, timeout_s: float) -> None:
    import json

    variants = json.dumps(list(VARIANTS.get(name, ({},))))
    with tempfile.TemporaryDirectory(prefix="msds_aot_") as cache:
        env = _host_env()
        env["NUMBA_CACHE_DIR"] = cache
        env["LDSHARED"] = _link_command()  # distutils links with it (no run path)
        try:
            done = run_child([sys.executable, "-I", "-B", str(script), str(packages),
                              UNITS[name], variants], cwd=cache, env=env,
                             capture_output=True, text=True, timeout=timeout_s, check=False)
        except subprocess.TimeoutExpired:
            raise KernelExportError(f"compiling the {name} kernels took over {timeout_s:g} s"
                                    ) from None
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
        raise KernelExportError(f"compiling the {name} kernels failed: " + " | ".join(tail))


def export_unit_kernels(packages: Path, name: str, timeout_s: float = 600.0) -> list[str]:
    """Compile the kernels of FMU ``name`` (a key of :data:`UNITS`) into ``packages``.

    ``packages``: the FMU's staged packages (its ``resources`` to be). Runs
    :mod:`fmus.kernel_export` in a fresh, isolated process (numba's cache in a
    temporary folder, no byte code written), unless the same files were compiled
    before by the same numba and Python (:func:`_export_key`): then the kept result is
    copied (``$XDG_CACHE_HOME/msds-cosim/compiled-kernels``), if its files are intact
    (:func:`kept_entry_intact`; else compiled again). Returns the qualified
    names of the kernels compiled. Raises :class:`KernelExportError` with the
    process's last output.
    """
    import json

    from kernels.compiled_kernel import AOT_MANIFEST, AOT_MODULE

    packages = Path(packages)
    script = Path(__file__).with_name("kernel_export.py")
    kept = compiled_store() / _export_key(packages, name, script)
    if kept_entry_intact(kept):
        with contextlib.suppress(OSError):
            os.utime(kept / AOT_MANIFEST)  # its last use (fmus.cache_pruning)
        for path in kept.iterdir():
            if path.name != ENTRY_LISTING:
                shutil.copy2(path, packages / path.name)
    else:
        if kept.exists():  # damaged or incomplete: set aside, compiled again
            aside = kept.with_name(f"{kept.name}.{os.getpid()}.part")
            with contextlib.suppress(OSError):
                os.replace(kept, aside)
            shutil.rmtree(aside, ignore_errors=True)
        _compile(packages, name, script, timeout_s)
        partial = kept.with_name(f"{kept.name}.{os.getpid()}.part")
        try:  # keep it for the next build; a store that cannot be written is no error
            partial.mkdir(parents=True, exist_ok=True)
            for path in packages.iterdir():
                if path.is_file() and path.name.startswith(AOT_MODULE):
                    shutil.copy2(path, partial / path.name)
            write_entry_listing(partial)
            os.replace(partial, kept)
        except OSError:
            shutil.rmtree(partial, ignore_errors=True)
    manifest = json.loads((packages / AOT_MANIFEST).read_text(encoding="utf-8"))
    return sorted(manifest["kernels"])


_SCRIPT = textwrap.dedent("""
    import json, sys
    from fmpy import simulate_fmu
    for path, variants in json.loads(sys.argv[1]):
        for start in variants:
            simulate_fmu(path, stop_time=3e-4, output_interval=1e-4, start_values=start)
""")


def warm_kernel_caches(paths: dict[str, Path], timeout_s: float = 600.0) -> float:
    """Run every FMU of ``paths`` (model identifier -> .fmu) in a fresh process.

    Returns the wall time (s). Raises ``RuntimeError`` with the process's last output
    if it fails.
    """
    import json

    runs = [(str(path), list(VARIANTS.get(name, ({},)))) for name, path in paths.items()]
    env = _host_env()
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="msds_warm_") as cwd:
        done = run_child([sys.executable, "-c", _SCRIPT, json.dumps(runs)], cwd=cwd,
                         env=env, capture_output=True, text=True, timeout=timeout_s,
                         check=False)
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-5:]
        raise RuntimeError("compiling the FMUs' kernels failed: " + " | ".join(tail))
    return time.perf_counter() - started
