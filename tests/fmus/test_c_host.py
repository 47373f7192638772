"""The FMUs in a host with no Python: a C program that dlopens them, as C/C++ tools do.

``c_host/fmi2_cosim_host.c`` (compiled with gcc against fmpy's FMI 2 headers, not
linked against libpython: the ``linux64_host`` fixture, :mod:`tests.fmus.c_host.hosts`)
runs the five units Gauss-Seidel from a plan the test writes
from the master's own set-up (the parameters it sets, its resolved connections, its
order and the operation signals). It runs with no PYTHONPATH, PYTHONHOME or LD_PRELOAD
and a PATH that starts with the system's own Python, a different installation: the
FMUs' binary must find the right Python by itself. The results must equal the fmpy
master's on the same case; a missing package must give NULL from fmi2Instantiate, one
line on stderr and a normal exit.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from scenarios.cosim.fmi.fmu_handle import FMUHandle
from scenarios.cosim.master.co_simulation import CoSimulation
from scenarios.cosim.system.description import OPERATION_SIGNALS
from scenarios.runs.run import master_settings, prepare
from scenarios.runs.units_setup import close_all, open_units, operation_signals
from tests.fmus.c_host.hosts import BASE_ENV
from tests.scenarios.scenario_builders import scenario_from

#: The host's environment: nothing of Python, the system's python3 first on PATH.
HOST_ENV = BASE_ENV


@pytest.fixture(scope="module")
def c_host(linux64_host) -> Path:
    return linux64_host.executable


def _needed(binary: Path) -> list[str]:
    out = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True,
                         check=True).stdout
    return [line.split("[", 1)[1].rstrip("]") for line in out.splitlines() if "(NEEDED)" in line]


def _extract(fmu: Path, folder: Path) -> Path:
    target = folder / fmu.stem
    if not target.exists():
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(target)
    return target


def write_plan(scenario, amb_model: str, fmu_dir: Path | None, folder: Path,
               backend: str = "fmu"):
    """Run the fmpy master on ``scenario`` and write what it did as the C host's plan
    (``backend``: the pythonfmu FMUs of ``fmu_dir`` or the standalone ones).

    Returns (plan path, signals path, the master's result, the names of the host's
    CSV columns after the time).
    """
    model, system = prepare(scenario)
    recorded: dict[str, dict] = {}
    original = FMUHandle.set_parameters

    def record(self, values):
        recorded.setdefault(self.name, {}).update(values)
        original(self, values)

    FMUHandle.set_parameters = record
    try:
        handles = open_units(system, scenario, model, amb_model, backend, fmu_dir)
    finally:
        FMUHandle.set_parameters = original
    try:
        settings = master_settings(scenario, model)
        cosim = CoSimulation(system, handles, operation_signals(scenario, model), settings)
        names = list(system.units)
        index = {name: k for k, name in enumerate(names)}
        lines = [f"step {settings.step_s!r}", f"steps {settings.n_steps}", "start 0.0"]
        for name in names:
            path = Path(handles[name].path)
            md = read_model_description(str(path))
            lines.append(f"unit {name} {_extract(path, folder)} "
                         f"{md.coSimulation.modelIdentifier} {md.guid}")
        for name in names:
            variables = handles[name].variables
            for key, value in recorded.get(name, {}).items():
                info = variables[key]
                if info.kind == "String":
                    lines.append(f"sparam {index[name]} {info.value_reference} {value}")
                else:
                    kind = {"Real": "R", "Integer": "I", "Boolean": "B"}[info.kind]
                    text = repr(float(value)) if kind == "R" else str(int(value))
                    lines.append(f"param {index[name]} {kind} {info.value_reference} {text}")
            for vr, (src, k) in zip(cosim.inputs[name].vr, cosim.sources[name], strict=True):
                lines.append(f"input {index[name]} {vr} {-1 if src == 'operation' else index[src]}"
                             f" {k}")
            lines += [f"output {index[name]} {vr}" for vr in cosim.outputs[name].vr]
        lines.append("order " + " ".join(str(index[n]) for n in settings.order))
        plan = folder / "plan.txt"
        plan.write_text("\n".join(lines) + "\n")
        signals = operation_signals(scenario, model)
        buffer = np.zeros(len(OPERATION_SIGNALS))  # the speeds, the load, the injected sines
        rows = []
        for k in range(settings.n_steps):
            signals(settings.start_time_s + k * settings.step_s, buffer)
            rows.append(" ".join(repr(float(v)) for v in buffer))
        signal_file = folder / "signals.txt"
        signal_file.write_text("\n".join(rows) + "\n")
        result = cosim.run()
        columns = cosim.channels()[0]
    finally:
        close_all(handles)
    return plan, signal_file, result, columns


def _run_host(c_host, plan, signals, out, env=HOST_ENV):
    return subprocess.run([str(c_host), str(plan), str(signals), str(out)], env=env,
                          capture_output=True, text=True, timeout=300, check=False)


def test_the_host_has_no_python_in_it(c_host):
    assert not any("python" in lib for lib in _needed(c_host))
    assert not any(k.startswith("PYTHON") or k in ("LD_PRELOAD", "VIRTUAL_ENV")
                   for k in HOST_ENV)
    assert shutil.which("python3", path=HOST_ENV["PATH"]) == "/usr/bin/python3"


def test_the_fmu_binary_needs_no_python_to_load(built_fmus, tmp_path):
    for name, fmu in built_fmus.items():
        binary = _extract(fmu, tmp_path) / "binaries" / "linux64" / f"{name}.so"
        out = subprocess.run(["nm", "-D", "--undefined-only", str(binary)],
                             capture_output=True, text=True, check=True).stdout
        assert [s for s in out.split() if s.startswith(("Py", "_Py"))] == []


@pytest.mark.parametrize("amb_model", ["nmcm", "linear"])
def test_c_host_equals_the_fmpy_master(c_host, built_fmus, tmp_path, amb_model):
    """Fig. 10 case (200 N ramped onto disk 1) for 0.2 s at h = 2.5e-5 s, Gauss-Seidel;
    the NMCM case three times (exit code 0 every time), the third with PYTHONHOME and
    PYTHONPATH pointing at nothing: the FMUs' interpreter is isolated from them."""
    scenario = scenario_from(amb_models=[amb_model], stop_time_s=0.2,
                             load={"force_n": 200.0, "ramp_time_s": 0.1})
    fmu_dir = next(iter(built_fmus.values())).parent
    plan, signals, result, columns = write_plan(scenario, amb_model, fmu_dir, tmp_path)
    expected = np.column_stack([result.series.t_s, result.series.values])
    recorded = [0] + [1 + columns.index(name) for name in result.series.names]
    scale = np.ptp(expected, axis=0)
    scale[scale == 0.0] = 1.0
    for run in range(3 if amb_model == "nmcm" else 1):
        out = tmp_path / f"out{run}.csv"
        env = HOST_ENV if run < 2 else {**HOST_ENV, "PYTHONHOME": str(tmp_path / "no_home"),
                                          "PYTHONPATH": str(tmp_path / "no_path")}
        done = _run_host(c_host, plan, signals, out, env)
        assert done.returncode == 0, done.stderr
        print(f"\n{amb_model}: C host {done.stdout.strip()}; fmpy master "
              f"{result.macro_step_us:.1f} us per macro step")
        got = np.loadtxt(out, delimiter=",")
        assert got.shape == (8001, 1 + len(columns))
        got = got[:, recorded]  # the master does not record the interface laws
        worst = float(np.max(np.abs(got - expected) / scale))
        assert worst <= 1e-12


def _broken_copy(fmu: Path, folder: Path, site: str) -> Path:
    """The FMU with its runtime record pointing at another package folder."""
    target = _extract(fmu, folder)
    record = target / "resources" / "msds_python_runtime.txt"
    lines = [line for line in record.read_text().splitlines() if not line.startswith("site=")]
    record.write_text("\n".join([*lines, f"site={site}"]) + "\n")
    return target


def test_missing_package_gives_null_one_line_and_a_normal_exit(c_host, built_fmus, tmp_path):
    empty = tmp_path / "empty_site"
    empty.mkdir()
    folder = _broken_copy(built_fmus["AMB"], tmp_path, str(empty))
    md = read_model_description(str(built_fmus["AMB"]))
    plan = tmp_path / "plan.txt"
    plan.write_text(f"step 1e-4\nsteps 1\nunit amb1 {folder} AMB {md.guid}\norder 0\n")
    signals = tmp_path / "signals.txt"
    signals.write_text("0 0 0\n")
    done = _run_host(c_host, plan, signals, tmp_path / "out.csv")
    assert done.returncode == 1  # the host's own exit after the NULL; no abort, no signal
    # the binary's own line (logging was off), and the same text to the host's logger
    lines = [line for line in done.stderr.splitlines() if line.startswith("FMU instance")]
    assert len(lines) == 1
    assert lines[0].startswith("FMU instance 'amb1': cannot start: ModuleNotFoundError: "
                               "No module named 'numpy'")
    assert str(empty) in lines[0]
    logged = [line for line in done.stderr.splitlines() if line.startswith("[amb1 3 ")]
    assert len(logged) == 1 and "No module named 'numpy'" in logged[0]
    assert "fmi2Instantiate returned NULL" in done.stderr


#: A Python host that is not the project's: ctypes only, no fmpy, no numpy.
_CTYPES_HOST = """
import ctypes, sys
folder, guid = sys.argv[1:3]
lib = ctypes.CDLL(folder + "/binaries/linux64/AMB.so")
LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int,
                          ctypes.c_char_p, ctypes.c_char_p)
class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                ("step_finished", ctypes.c_void_p), ("env", ctypes.c_void_p)]
libc = ctypes.CDLL(None)
callbacks = Callbacks(LOGGER(lambda *a: None), ctypes.cast(libc.calloc, ctypes.c_void_p),
                      ctypes.cast(libc.free, ctypes.c_void_p), None, None)
lib.fmi2Instantiate.restype = ctypes.c_void_p
c = lib.fmi2Instantiate(b"amb1", 1, guid.encode(), ("file://" + folder + "/resources").encode(),
                        ctypes.byref(callbacks), 0, 0)
if not c:
    print("NULL")
    sys.exit(0)
c = ctypes.c_void_p(c)
vr = (ctypes.c_uint * 1)(0)
x = (ctypes.c_double * 1)(2e-4)
assert lib.fmi2SetupExperiment(c, 0, ctypes.c_double(0), ctypes.c_double(0), 0,
                               ctypes.c_double(0)) == 0
assert lib.fmi2EnterInitializationMode(c) == 0
assert lib.fmi2SetReal(c, vr, 1, x) == 0
assert lib.fmi2ExitInitializationMode(c) == 0
assert lib.fmi2DoStep(c, ctypes.c_double(0), ctypes.c_double(1e-4), 1) == 0
fx_vr = (ctypes.c_uint * 1)(int(sys.argv[3]))
fx = (ctypes.c_double * 1)()
assert lib.fmi2GetReal(c, fx_vr, 1, fx) == 0
assert lib.fmi2Terminate(c) == 0
lib.fmi2FreeInstance(c)
print(repr(fx[0]))
"""


def _system_python() -> str:
    done = subprocess.run(["/usr/bin/python3", "-I", "-c",
                           "import sys, importlib.util as u; print(sys.version_info[:2], "
                           "u.find_spec('numpy') is None)"],
                          capture_output=True, text=True, check=False)
    if done.returncode != 0 or done.stdout.strip() != "(3, 11) True":
        pytest.skip("needs a system /usr/bin/python3 3.11 without numpy")
    return "/usr/bin/python3"


def test_another_python_host_finds_the_recorded_packages(built_fmus, tmp_path):
    """The system's own Python 3.11 (no numpy) hosts the AMB FMU: the binary appends the
    recorded environment's folders, and the force equals the force law's."""
    from amb_nmcm.force_law import make_force_law
    from fmus.model_data.amb_section import load_amb

    python = _system_python()
    folder = _extract(built_fmus["AMB"], tmp_path)
    md = read_model_description(str(built_fmus["AMB"]))
    fx_vr = next(v.valueReference for v in md.modelVariables if v.name == "fx")
    done = subprocess.run([python, "-I", "-c", _CTYPES_HOST, str(folder), md.guid, str(fx_vr)],
                          env=HOST_ENV, capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0, done.stderr
    fx = make_force_law(load_amb()).forces(2e-4, 0.0, 0.0, 0.0)[0]
    assert float(done.stdout.strip().splitlines()[-1]) == pytest.approx(fx, rel=1e-12)


def test_missing_package_in_a_python_host(built_fmus, tmp_path):
    """The same host with the record pointing at an empty folder: NULL, one line, exit 0."""
    python = _system_python()
    empty = tmp_path / "empty_site"
    empty.mkdir()
    folder = _broken_copy(built_fmus["AMB"], tmp_path, str(empty))
    md = read_model_description(str(built_fmus["AMB"]))
    done = subprocess.run([python, "-I", "-c", _CTYPES_HOST, str(folder), md.guid, "0"],
                          env=HOST_ENV, capture_output=True, text=True, timeout=120,
                          check=False)
    assert done.returncode == 0
    assert done.stdout.strip() == "NULL"
    lines = [line for line in done.stderr.splitlines() if line.startswith("FMU instance")]
    assert len(lines) == 1 and "No module named 'numpy'" in lines[0]
    assert "home of the host" in lines[0] and str(empty) in lines[0]
