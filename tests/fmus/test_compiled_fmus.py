"""The FMUs run their ahead-of-time compiled kernels: numba is not even imported by a
host that loads them, and they compute what the units compute with numba's kernels.

The host is a fresh process that knows nothing of the project (``python -I``, run from
a temporary folder): fmpy loads each FMU, whose packages come from the FMU itself.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from fmus.amb_unit import AMBUnit
from fmus.controller_unit import ControllerUnit
from fmus.dual_rotor_unit import DualRotorUnit
from fmus.kernel_cache import VARIANTS
from kernels.compiled_kernel import AOT_MANIFEST

UNITS = {"DualRotor": DualRotorUnit, "AMB": AMBUnit, "Controller": ControllerUnit}
#: The kernels each unit calls from Python at every step, which must be compiled.
ENTRY_KERNELS = {
    "DualRotor": {"fmus.rotor_unit_kernel.rotor_unit_step",
                  "fmus.rotor_unit_kernel.rotor_unit_start",
                  "rotor_fe.newmark_lu.factor_operator"},
    "AMB": {"amb_nmcm.circuit_tangent.bearing_outputs", "amb_nmcm.linear_law.linear_outputs",
            "amb_nmcm.fem_map_kernel.fem_map_outputs"},
    "Controller": {"fmus.controller_unit_kernel.controller_unit_start",
                   "fmus.controller_unit_kernel.controller_unit_step"},
}
STEPS, STEP_S = 6, 1e-4

_HOST = textwrap.dedent("""
    import json, sys
    from fmpy import read_model_description, simulate_fmu
    runs = json.loads(sys.argv[1])
    outputs = {}
    for name, path, variants in runs:
        md = read_model_description(path)
        names = [v.name for v in md.modelVariables
                 if v.causality == "output" and v.type == "Real"]
        outputs[name] = [simulate_fmu(path, stop_time=%r, output_interval=%r, output=names,
                                      start_values=start).tolist() for start in variants]
    kernels = sorted(m for m in sys.modules if m.split(".")[0] in ("kernels", "rotor_fe",
                     "amb_nmcm", "controller", "fmus"))
    compiled = {m: [getattr(v, "compiled", None) for v in vars(sys.modules[m]).values()
                    if type(v).__name__ == "Kernel"] for m in kernels}
    print(json.dumps({"outputs": outputs, "numba": "numba" in sys.modules,
                      "compiled": compiled}))
""") % (STEPS * STEP_S, STEP_S)


def _unit_outputs(name: str, start: dict) -> np.ndarray:
    """Time and the Real outputs of the unit run in this process (numba's kernels) as
    fmpy's simulate_fmu runs the FMU: outputs at t = 0 and after each step."""
    unit = UNITS[name]()
    for key, value in start.items():
        unit.set(key, value)
    unit.initialise(0.0, None)
    vrs = [vr for vr, p in enumerate(unit.ports) if p.causality == "output" and p.kind == "Real"]
    rows = [[0.0, *unit.real[vrs]]]
    for k in range(STEPS):
        unit.do_step(k * STEP_S, STEP_S)
        rows.append([(k + 1) * STEP_S, *unit.real[vrs]])
    return np.array(rows)


@pytest.fixture(scope="module")
def host_run(built_fmus, tmp_path_factory):
    runs = [(name, str(built_fmus[name]), list(VARIANTS[name])) for name in UNITS]
    # an empty package cache, as on a machine that never ran these FMUs: the stable copy
    # of each FMU's packages is made from the FMU itself, compiled kernels included
    cache = tmp_path_factory.mktemp("package_cache")
    env = {**os.environ, "MSDS_FMU_CACHE": str(cache)}
    done = subprocess.run([sys.executable, "-I", "-c", _HOST, json.dumps(runs)],
                          cwd=tmp_path_factory.mktemp("host"), capture_output=True, text=True,
                          timeout=600, check=False, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    return {**json.loads(done.stdout.strip().splitlines()[-1]),
            "copies": sorted(p.parent.name for p in cache.glob(f"*/{AOT_MANIFEST}"))}


@pytest.mark.parametrize("name", list(UNITS))
def test_each_unit_fmu_ships_its_entry_kernels_compiled(built_fmus, name):
    with zipfile.ZipFile(built_fmus[name]) as archive:
        manifest = json.loads(archive.read(f"resources/{AOT_MANIFEST}"))
        files = set(archive.namelist())
        assert f"resources/{manifest['module_file']}" in files
        assert ENTRY_KERNELS[name] <= set(manifest["kernels"])
        # the digests name exactly the shipped project modules, as shipped (pythonfmu,
        # which pythonfmu's builder adds, is not compiled from)
        shipped = {n.removeprefix("resources/") for n in files if n.endswith(".py")
                   and n.count("/") >= 2 and not n.startswith("resources/pythonfmu/")}
        digests = {rel: hashlib.sha256(archive.read(f"resources/{rel}")).hexdigest()
                   for rel in shipped}
    assert digests == manifest["sources"]


def test_a_host_runs_the_three_fmus_without_importing_numba(host_run):
    assert host_run["numba"] is False
    assert len(host_run["copies"]) == 3  # one package copy per FMU, kernels with it
    flags = [f for values in host_run["compiled"].values() for f in values]
    assert len(flags) > 20 and any(flags)
    modules = {m for m, values in host_run["compiled"].items() if values}
    assert {"fmus.rotor_unit_kernel", "amb_nmcm.circuit_tangent",
            "controller.pid_kernel"} <= modules


@pytest.mark.parametrize("name", list(UNITS))
def test_the_compiled_fmus_equal_the_units_to_the_bit(host_run, name):
    """Every variant of the build's runs, every Real output at every step."""
    for start, rows in zip(VARIANTS[name], host_run["outputs"][name], strict=True):
        fmu = np.array([list(r) for r in rows], dtype=float)
        unit = _unit_outputs(name, start)
        assert fmu.shape == unit.shape
        assert np.isfinite(unit[1:, 1:]).any()
        assert_array_equal(fmu, unit)
