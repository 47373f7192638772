"""The FMU build: each FMU ships exactly its unit's import closure; rebuilt only when needed.

What an FMU holds is read from the ``.fmu`` file itself (its zip listing and the
imports of the modules in it, parsed with :mod:`ast`), not from the build code.
"""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile

import pytest
from fmpy import read_model_description

import fmus.build
from fmus.amb_unit import AMBUnit
from fmus.build import FMUBuildError, build_fmus, fmu_paths
from fmus.controller_unit import ControllerUnit
from fmus.dual_rotor_unit import DualRotorUnit

PROJECT = ("kernels", "rotor_fe", "amb_nmcm", "controller", "fmus", "scenarios")
#: The project packages each FMU must ship, and no other.
UNITS = {"DualRotor": DualRotorUnit, "AMB": AMBUnit, "Controller": ControllerUnit}
#: (every kernel module imports kernels.compiled_kernel, the ahead-of-time switch)
SHIPS = {"DualRotor": {"fmus", "rotor_fe", "kernels"}, "AMB": {"fmus", "amb_nmcm", "kernels"},
         "Controller": {"fmus", "controller", "kernels"}}


def _shipped_modules(path) -> dict[str, str]:
    """Module name -> source of every project module in an FMU's resources."""
    found = {}
    with zipfile.ZipFile(path) as archive:
        for name in archive.namelist():
            parts = name.split("/")
            if parts[0] != "resources" or len(parts) < 3 or parts[1] not in PROJECT \
                    or not name.endswith(".py"):
                continue
            module = parts[1:-1] + ([] if parts[-1] == "__init__.py" else [parts[-1][:-3]])
            found[".".join(module)] = archive.read(name).decode()
    return found


def _project_imports(source: str) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return {n for n in names if n.split(".")[0] in PROJECT}


@pytest.mark.parametrize("name", list(SHIPS))
def test_each_fmu_ships_only_the_packages_its_unit_imports(built_fmus, name):
    modules = _shipped_modules(built_fmus[name])
    assert {m.split(".")[0] for m in modules} == SHIPS[name]
    if name != "DualRotor":  # the rotor's physics only in the rotor's FMU
        assert not any(m.startswith("rotor_fe") for m in modules)
    assert not any(m.startswith("scenarios") for m in modules)
    assert "fmus.build" not in modules
    # self-contained: every project import of a shipped module is shipped (as a
    # module, or as a name of a shipped module, e.g. ``from fmus import slave``)
    missing = {imp for source in modules.values() for imp in _project_imports(source)
               if imp not in modules and imp.rpartition(".")[0] not in modules}
    assert missing == set()


def test_the_reference_model_ships_with_its_reader(built_fmus):
    for name in ("DualRotor", "AMB"):
        with zipfile.ZipFile(built_fmus[name]) as archive:
            assert "resources/fmus/model_data/reference_msds.toml" in archive.namelist()
    with zipfile.ZipFile(built_fmus["Controller"]) as archive:
        assert not any("model_data" in n for n in archive.namelist())


_ALL_IN_ONE = textwrap.dedent("""
    import json, shutil, sys
    from fmpy import extract, read_model_description
    from fmpy.simulation import instantiate_fmu
    result = {}
    for path in sys.argv[1:]:
        md = read_model_description(path)
        unzipdir = extract(path)
        fmu = instantiate_fmu(unzipdir, md, fmi_type="CoSimulation")
        vr = {v.name: v.valueReference for v in md.modelVariables}
        first = {c: [v.name for v in md.modelVariables if v.causality == c][0]
                 for c in ("input", "output")}
        if "amb_coupling" in vr:  # a force input alone: the rotor applies it as given
            fmu.setString([vr["amb_coupling"]], ["force"])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr[first["input"]]], [1e-5])
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 1e-4)
        result[md.modelName] = [first["input"], first["output"],
                                fmu.getReal([vr[first["output"]]])[0]]
        fmu.terminate()
        fmu.freeInstance()
    print(json.dumps(result))
""")


def test_fmus_with_different_module_sets_run_in_one_process(built_fmus, tmp_path):
    """The Controller (the smallest ``fmus``) first: the AMB and DualRotor must still
    find their unit modules, which only their own resources hold."""
    order = [str(built_fmus[n]) for n in ("Controller", "AMB", "DualRotor")]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", _ALL_IN_ONE, *order], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert sorted(result) == ["AMB", "Controller", "DualRotor"]
    for name, (inp, out, value) in result.items():  # the unit class, natively, agrees
        unit = UNITS[name]()
        if name == "DualRotor":
            unit.set("amb_coupling", "force")
        unit.set(inp, 1e-5)
        unit.initialise(0.0, None)
        unit.do_step(0.0, 1e-4)
        assert value != 0.0
        assert value == pytest.approx(unit.get(out), rel=1e-12)


def _copy_sources(root):
    for package in ("kernels", "rotor_fe", "amb_nmcm", "controller", "fmus", "scenarios"):
        shutil.copytree(fmus.build.REPO_ROOT / package, root / package,
                        ignore=shutil.ignore_patterns("__pycache__"))


def _guid(path):
    return read_model_description(str(path)).guid  # a new GUID at every build


def test_build_rebuilds_only_when_the_sources_change(tmp_path, monkeypatch):
    root, dest = tmp_path / "repo", tmp_path / "out"
    _copy_sources(root)
    monkeypatch.setattr(fmus.build, "REPO_ROOT", root)
    path_before = list(sys.path)
    paths = build_fmus(dest)
    assert sys.path == path_before and "fmu_amb" not in sys.modules
    assert paths == fmu_paths(dest) and all(p.is_file() for p in paths.values())
    manifest = json.loads((dest / "manifest.json").read_text())
    assert manifest["sha256"] == fmus.build.source_digest(root)
    guids = {n: _guid(p) for n, p in paths.items()}

    # unchanged content (touched, files not shipped, caches): nothing rebuilt
    os.utime(root / "rotor_fe" / "newmark.py")
    (root / "scenarios" / "cli" / "main.py").write_text("# not shipped\n")
    (root / "fmus" / "__pycache__").mkdir(exist_ok=True)
    (root / "fmus" / "__pycache__" / "junk.pyc").write_bytes(b"\0")
    build_fmus(dest)
    assert {n: _guid(p) for n, p in paths.items()} == guids
    assert json.loads((dest / "manifest.json").read_text()) == manifest

    # a changed source, model file or a missing FMU: all rebuilt
    for change in (lambda: _append(root / "rotor_fe" / "newmark.py"),
                   lambda: _append(root / "fmus" / "model_data" / "reference_msds.toml"),
                   lambda: paths["AMB"].unlink()):
        change()
        build_fmus(dest)
        new = {n: _guid(p) for n, p in paths.items()}
        assert all(new[n] != guids[n] for n in paths)
        guids = new
    build_fmus(dest, force=True)
    assert all(_guid(p) != guids[n] for n, p in paths.items())


def _append(path):
    with path.open("a") as f:
        f.write("\n# changed\n")


def test_build_without_platform_binary_fails_clearly(tmp_path, monkeypatch):
    from pythonfmu.builder import FmuBuilder

    monkeypatch.setattr(FmuBuilder, "has_binary", staticmethod(lambda: False))
    with pytest.raises(FMUBuildError, match="no FMU binary for platform"):
        build_fmus(tmp_path, force=True)
    assert issubclass(FMUBuildError, RuntimeError)
