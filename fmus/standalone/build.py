"""Build the standalone FMUs: ``build/fmus-standalone/{DualRotor,AMB,Controller}.fmu``.

Each FMU holds, for linux64 (gcc) and win64 (mingw-w64's gcc), one shared library: the
FMI layer ``c/fmi2_standalone.c`` with its model-data reader and numba's runtime
stand-ins, linked with the unit's entry kernels compiled to object code by
:mod:`.kernel_objects` (a fresh process per FMU, numba for the generic x86-64 CPU). The
model data (:mod:`.unit_plans`, :mod:`.model_data`) is ``resources/model_data.bin``; the
``modelDescription.xml`` is the pythonfmu FMU's (the same variables, value references,
units and start values) with ``needsExecutionTool="false"``. Nothing at run time needs
Python, numpy or a file outside the FMU.

A platform whose compiler is missing is left out with a warning (``platforms`` lists what
was built); a build is reused while the digest of everything that made it (the project's
sources, the C layer, numba's, llvmlite's and the compilers' versions, the parameters) is
unchanged.

**Parameters.** The model data are computed for the units' default parameters (the
reference model), or for ``parameters`` (model identifier -> name -> value, e.g. a
scenario's model file, PID gains, unbalance): they become the FMU's start values, and
such a build goes to a folder of its own, named by their digest
(:func:`parameters_dest`).

Its child processes (the kernel compiler, gcc) end with it and its temporary files are
in one folder removed at its end, or by the next build if it was killed
(:mod:`fmus.build_scratch`, :mod:`fmus.child_processes`).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from fmus.build_location import build_root
from fmus.build_scratch import build_scratch, remove_stale_scratch
from fmus.built_files import changed_files, damage_notice, file_digests
from fmus.child_processes import run_child
from fmus.gcc import fmi2_headers
from fmus.standalone.model_data import write_model_data
from fmus.standalone.unit_plans import (
    CONFIGURATION_KEYS,
    HONOURED,
    UNITS,
    configurations,
    variables,
)

__all__ = ["COMPILERS", "StandaloneBuildError", "baked_parameters", "build_standalone_fmus",
           "built_platforms", "default_dest", "parameters_dest", "standalone_paths"]

REPO_ROOT = Path(__file__).resolve().parents[2]
_C_DIR = Path(__file__).resolve().parent / "c"
_C_SOURCES = ("fmi2_standalone.c", "configuration.c", "fmi2_variables.c", "model_data.c",
              "numba_runtime.c")
#: FMI platform -> C compiler, library suffix.
COMPILERS = {"linux64": ("gcc", ".so"), "win64": ("x86_64-w64-mingw32-gcc", ".dll")}
_FLAGS = ("-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", "-shared",
          "-fvisibility=hidden", "-static-libgcc")
_MANIFEST = "manifest.json"
_PACKAGES = ("kernels", "rotor_fe", "amb_nmcm", "controller", "fmus")


class StandaloneBuildError(RuntimeError):
    """The standalone FMUs cannot be built here (no numba, no compiler, a failing step)."""


def default_dest() -> Path:
    """``build/fmus-standalone`` in the checkout, or in the user's cache for an installed
    package (:func:`fmus.build_location.build_root`)."""
    return build_root() / "fmus-standalone"


def standalone_paths(dest: Path | None = None) -> dict[str, Path]:
    """Model identifier -> the FMU's path in ``dest``."""
    dest = default_dest() if dest is None else Path(dest)
    return {name: dest / f"{name}.fmu" for name in UNITS}


def _compiler_version(compiler: str) -> str:
    path = shutil.which(compiler)
    if path is None:
        return "missing"
    done = run_child([path, "--version"], capture_output=True, text=True, check=False)
    return done.stdout.splitlines()[0] if done.stdout else "unknown"


def _digest(parameters: dict[str, dict[str, object]] | None = None) -> str:
    """SHA-256 of what the FMUs are made of (sources, model files, tool versions, the
    parameters and the model files they name)."""
    import llvmlite
    import numba

    h = hashlib.sha256()
    for package in _PACKAGES:
        for path in sorted((REPO_ROOT / package).rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix in (
                    ".py", ".toml", ".json", ".c", ".h"):
                h.update(path.relative_to(REPO_ROOT).as_posix().encode() + b"\0")
                h.update(path.read_bytes())
    for version in (numba.__version__, llvmlite.__version__, sys.version,
                    *(_compiler_version(c) for c, _ in COMPILERS.values())):
        h.update(version.encode() + b"\0")
    h.update(_parameters_digest(parameters).encode())
    return h.hexdigest()


def _parameters_digest(parameters: dict[str, dict[str, object]] | None) -> str:
    """SHA-256 of the parameters and of every model file a parameter names (with the
    files it is based on): "" for none."""
    if not parameters:
        return ""
    from fmus.model_data.records import model_files

    h = hashlib.sha256(json.dumps(parameters, sort_keys=True).encode())
    for values in parameters.values():
        path = values.get("model_file")
        if path:
            for file in model_files(Path(str(path))):
                h.update(Path(file).read_bytes())
    return h.hexdigest()


def baked_parameters(parameters: dict[str, dict[str, object]] | None
                     ) -> dict[str, dict[str, object]]:
    """The part of ``parameters`` a build is computed for: without the configuration keys,
    the parameters honoured at run time and the values equal to the unit's defaults."""
    baked: dict[str, dict[str, object]] = {}
    for name, values in (parameters or {}).items():
        unit_class, _ = UNITS[name]
        defaults = {p.name: p.start for p in unit_class.ports}
        skip = set(CONFIGURATION_KEYS[name]) | set(HONOURED[name])
        kept = {k: v for k, v in values.items() if k not in skip and defaults.get(k) != v}
        if kept:
            baked[name] = kept
    return baked


def parameters_dest(parameters: dict[str, dict[str, object]] | None,
                    root: Path | None = None) -> Path:
    """Where the standalone FMUs for ``parameters`` are built: ``root`` (default
    :func:`default_dest`) itself for the defaults, else its sub-folder named by their
    digest."""
    root = default_dest() if root is None else Path(root)
    digest = _parameters_digest(parameters)
    return root / digest[:16] if digest else root


def _model_description(name: str, guid: str, parameters: dict[str, object]) -> bytes:
    """The pythonfmu FMU's model description, made the standalone FMU's (the start values
    of ``parameters`` replaced)."""
    from fmus import slave
    from fmus.build import FMU_SCRIPTS

    unit_class, _ = UNITS[name]
    text = _script_model_text(REPO_ROOT / "fmus" / FMU_SCRIPTS[name])
    cls = type(name, (slave.UnitSlave,), {"unit_class": unit_class, "model_text": text,
                                          "__module__": __name__})
    instance = cls(instance_name=name, resources=None)
    for key, value in parameters.items():
        instance.unit.set(key, value)
    root = instance.to_xml()
    root.set("guid", guid)
    root.set("generationTool", "msds build --standalone (numba kernels, C FMI layer)")
    root.set("description", text.split(" Runs Python code")[0] + " Standalone compiled "
             "binaries for linux64 and win64: needs no Python, numpy or any file outside the "
             "FMU; parameters that change the model data are fixed at build time (one "
             "logged line names one that is changed).")
    cs = root.find("CoSimulation")
    assert cs is not None
    cs.set("needsExecutionTool", "false")
    cs.set("canBeInstantiatedOnlyOncePerProcess", "false")
    cs.set("canNotUseMemoryManagementFunctions", "true")
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def _script_model_text(script: Path) -> str:
    """The ``model_text`` of an FMU script (parsed, not imported: it runs at FMU start)."""
    import ast

    for node in ast.walk(ast.parse(script.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "model_text" for t in node.targets):
            return str(ast.literal_eval(node.value))
    raise StandaloneBuildError(f"{script}: no model_text")


def _kernel_objects(plan: list[dict[str, object]], work: Path) -> dict[str, object]:
    """Compile the entries in a fresh process (numba configured for the generic CPU)."""
    plan_path = work / "plan.json"
    plan_path.write_text(json.dumps(plan), encoding="utf-8")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO_ROOT), env.get("PYTHONPATH", "")])
    done = run_child([sys.executable, "-m", "fmus.standalone.kernel_objects",
                      str(plan_path), str(work)], capture_output=True, text=True,
                     env=env, check=False, cwd=REPO_ROOT)
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-5:]
        raise StandaloneBuildError("compiling the entry kernels failed: " + " | ".join(tail))
    return json.loads((work / "kernels.json").read_text(encoding="utf-8"))


def _kernel_table(plan: list[dict[str, object]], path: Path) -> None:
    lines = ['#include "numba_runtime.h"']
    lines += [f"int64_t {e['symbol']}(void **args, const int64_t *dims);" for e in plan]
    lines.append("const msds_entry_fn msds_entries[] = {"
                 + ", ".join(str(e["symbol"]) for e in plan) + "};")
    lines.append(f"const uint32_t msds_entry_count = {len(plan)};")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _link(platform: str, name: str, work: Path, objects: dict[str, object]) -> Path | None:
    compiler, suffix = COMPILERS[platform]
    path = shutil.which(compiler)
    if path is None:
        import warnings

        warnings.warn(f"standalone {name}.fmu: no {platform} binary ({compiler} not found)",
                      stacklevel=3)
        return None
    out = work / platform / f"{name}{suffix}"
    out.parent.mkdir(exist_ok=True)
    command = [path, *_FLAGS, f"-I{fmi2_headers()}", f"-I{_C_DIR}", "-o", str(out),
               *(str(_C_DIR / s) for s in _C_SOURCES), str(work / "kernel_table.c"),
               str(work / objects["objects"][platform]), "-lm"]
    if platform == "linux64":
        command[1:1] = ["-fPIC"]
        command += ["-Wl,--no-undefined", "-Wl,-z,defs",
                    f"-Wl,--version-script={_C_DIR / 'exports.map'}"]
    else:  # only the functions marked for export (FMI2_Export): the FMI 2.0 ones
        command += ["-Wl,--exclude-all-symbols"]
    done = run_child(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise StandaloneBuildError(f"linking the {platform} binary of {name} failed: "
                                   + done.stderr.strip()[-2000:])
    return out


def _build_one(name: str, dest: Path, digest: str, parameters: dict[str, object]
               ) -> tuple[Path, list[str]]:
    configs, table = configurations(name, parameters)
    keys = CONFIGURATION_KEYS[name]
    parameters = {k: v for k, v in parameters.items() if k not in keys}
    unit_class, _ = UNITS[name]
    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"msds-standalone/{name}/{digest}"))
    with tempfile.TemporaryDirectory(prefix=f"msds_standalone_{name}_") as tmp:
        work = Path(tmp)
        objects = _kernel_objects(table.entries, work)
        _kernel_table(table.entries, work / "kernel_table.c")
        data = work / "model_data.bin"
        write_model_data(data, guid, name, variables(unit_class, parameters), configs)
        binaries = {p: _link(p, name, work, objects) for p in COMPILERS}
        built = [p for p, b in binaries.items() if b is not None]
        if not built:
            raise StandaloneBuildError(f"{name}: no C compiler found for any platform")
        partial = dest / f".{name}.{os.getpid()}.{uuid.uuid4().hex}.part"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as fmu:
            fmu.writestr("modelDescription.xml", _model_description(name, guid, parameters))
            for platform, binary in binaries.items():
                if binary is not None:
                    fmu.write(binary, f"binaries/{platform}/{binary.name}")
            fmu.write(data, "resources/model_data.bin")
            fmu.writestr("documentation/kernels.json", json.dumps(objects, indent=1))
        target = dest / f"{name}.fmu"
        os.replace(partial, target)
    return target, built


def built_platforms(dest: Path | None = None) -> dict[str, list[str]]:
    """Model identifier -> the platforms its FMU in ``dest`` has binaries for."""
    dest = default_dest() if dest is None else Path(dest)
    try:
        return dict(json.loads((dest / _MANIFEST).read_text(encoding="utf-8"))["platforms"])
    except (OSError, ValueError, KeyError):
        return {}


def build_standalone_fmus(dest: Path | None = None, force: bool = False,
                          parameters: dict[str, dict[str, object]] | None = None
                          ) -> dict[str, Path]:
    """Build (or reuse) the three standalone FMUs in ``dest``; their paths by name.

    Parameters
    ----------
    dest : Path, optional
        Output folder (default: :func:`parameters_dest` of ``parameters``:
        ``<repo>/build/fmus-standalone``, or a sub-folder of it named by their digest).
    force : bool
        Rebuild even if a build for the same sources, compilers and parameters is there.
    parameters : dict of str to dict, optional
        Model identifier -> parameter name -> value (SI units, as the FMU's variables)
        the model data are computed for and the FMUs' start values (default: the
        units' defaults, the reference model; see the module docstring).

    Returns
    -------
    dict of str to Path
        Path of each FMU (``DualRotor``, ``AMB``, ``Controller``) by model identifier.

    Raises
    ------
    StandaloneBuildError
        If a step fails (with the compiler's or numba's last lines).
    """
    remove_stale_scratch()  # what builds killed before could not remove
    parameters = baked_parameters(parameters)
    dest = parameters_dest(parameters) if dest is None else Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    digest = _digest(parameters)
    paths = standalone_paths(dest)
    manifest_path = dest / _MANIFEST
    if not force and manifest_path.is_file() and all(p.is_file() for p in paths.values()):
        try:
            manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            manifest = {}
        if isinstance(manifest, dict) and manifest.get("digest") == digest:
            changed = changed_files(manifest.get("files"), list(paths.values()))
            if not changed:
                return paths
            print(damage_notice(changed[0]), file=sys.stderr)
    platforms = {}
    with build_scratch():  # every temporary file, the children's too (fmus.build_scratch)
        for name in UNITS:
            _, built = _build_one(name, dest, digest, dict((parameters or {}).get(name, {})))
            platforms[name] = built
    manifest = {"digest": digest, "platforms": platforms,
                "files": file_digests(list(paths.values()))}
    manifest_path.write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return paths
