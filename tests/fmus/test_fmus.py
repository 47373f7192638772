"""The DualRotor, AMB and Controller FMUs: valid, self-describing, and equal to their units.

Each FMU runs alone under fmpy and must reproduce its unit class (or the physics
function the unit wraps) to 1e-12: the FMU executes the same code on the same values.
The error path (a unit exception -> fmi2Error with the message logged), several
instances in one process and the FMU's own copy of the packages are tested too; the
build is tested in ``test_build.py``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.simulation import instantiate_fmu
from fmpy.validation import validate_fmu
from numpy.testing import assert_allclose

from amb_nmcm.force_law import linearize, make_force_law
from controller.parameters import PIDParameters
from controller.pid import DiscretePID
from fmus.amb_unit import AMBUnit
from fmus.controller_unit import AXES, ControllerUnit
from fmus.dual_rotor_unit import DualRotorUnit
from fmus.model_data.model import load_model
from fmus.model_description import package_version
from fmus.ports import SI_UNITS

UNITS = {"DualRotor": DualRotorUnit, "AMB": AMBUnit, "Controller": ControllerUnit}
H = 2.5e-5  # the reference controller board's sample time (s)


def _instance(path, logger=None):
    """(FMU2Slave instantiated with loggingOn, value reference by name, unzip folder)."""
    md = read_model_description(str(path))
    unzipdir = extract(str(path))
    fmu = instantiate_fmu(unzipdir, md, fmi_type="CoSimulation", debug_logging=True,
                          logger=logger)
    return fmu, {v.name: v.valueReference for v in md.modelVariables}, unzipdir


def _release(fmu, unzipdir):
    """Terminate and free an instance of :func:`_instance`, delete its unzip folder."""
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)


def _initialise(fmu, vr, reals=None):
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for name, value in (reals or {}).items():
        fmu.setReal([vr[name]], [value])
    fmu.exitInitializationMode()


@pytest.mark.parametrize("name", list(UNITS))
def test_fmpy_validate_finds_no_problem(built_fmus, name):
    assert validate_fmu(str(built_fmus[name])) == []


@pytest.mark.parametrize("name", list(UNITS))
def test_model_description_describes_every_variable(built_fmus, name):
    """Value reference k = port k; a description everywhere; a declared SI unit on Reals."""
    md = read_model_description(str(built_fmus[name]))
    unit = UNITS[name]()
    assert md.modelName == md.coSimulation.modelIdentifier == name
    assert md.author == "MSDS project" and md.license == "MIT"
    assert md.version == package_version()
    # what a fresh process imports (tests/fmus/test_fmu_binaries.py): numpy, no numba
    assert "needs Python 3.11 with numpy at run time" in md.description
    assert "numba" not in md.description
    assert float(md.defaultExperiment.stepSize) == H
    assert md.coSimulation.canHandleVariableCommunicationStepSize == (name != "DualRotor")

    units = {u.name: u.baseUnit for u in md.unitDefinitions}
    for u, base in units.items():
        assert {k: getattr(base, k) for k in SI_UNITS[u]} == SI_UNITS[u]
    variables = sorted(md.modelVariables, key=lambda v: v.valueReference)
    assert [v.name for v in variables] == [p.name for p in unit.ports]
    assert [v.valueReference for v in variables] == list(range(len(unit.ports)))
    for v, port in zip(variables, unit.ports, strict=True):
        assert v.description == port.description
        assert v.causality == port.causality and v.type == port.kind
        if v.type == "Real":
            assert v.unit == port.unit and v.unit in units
            if v.start is not None:  # the XML start is the unit's default, to the bit
                assert float(v.start) == unit.real[v.valueReference]
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    calculated = {v.name for v in md.modelVariables if v.causality == "calculatedParameter"}
    assert {u.variable.name for u in md.outputs} == outputs
    assert {u.variable.name for u in md.initialUnknowns} == outputs | calculated


@pytest.mark.parametrize("model", ["nmcm", "linear", "fem-map"])
def test_amb_fmu_equals_force_law(built_fmus, model):
    """fx, fy at x = 0.2 mm, i_y = 0.5 A; k_i, k_s after initialisation."""
    result = simulate_fmu(str(built_fmus["AMB"]), stop_time=2 * H, output_interval=H,
                          start_values={"x": 2e-4, "i_y": 0.5, "model": model},
                          output=["fx", "fy", "k_i", "k_s"])
    law = make_force_law(load_model().amb, model)
    fx, fy = law.forces(2e-4, 0.0, 0.0, 0.5)
    k_i, k_s = linearize(law)
    assert abs(fx) > 1.0 and abs(fy) > 1.0
    for column, expected in (("fx", fx), ("fy", fy), ("k_i", k_i), ("k_s", k_s)):
        assert_allclose(result[column], expected, rtol=1e-12, atol=0.0, err_msg=column)


def test_controller_fmu_equals_discrete_pid(built_fmus):
    """Constant x_amb1 = 10 um over 10 steps of 25 us: sample 0 at init, one per step."""
    result = simulate_fmu(str(built_fmus["Controller"]), stop_time=10 * H, output_interval=H,
                          start_values={"x_amb1": 1e-5})
    pid = DiscretePID(PIDParameters(), H)
    x = np.zeros(6)
    x[0] = 1e-5
    expected = np.array([pid.step(x).copy() for _ in range(11)])
    assert len(result) == 11 and abs(expected[-1, 0]) > 0.1
    for k, axis in enumerate(AXES):
        assert_allclose(result[f"i_{axis}"], expected[:, k], rtol=1e-12, atol=0.0)


def test_dual_rotor_fmu_equals_unit(built_fmus):
    """Unbalance response at 200 / 240 rad/s, no AMB force, 0.05 s at 25 us steps."""
    result = simulate_fmu(str(built_fmus["DualRotor"]), stop_time=0.05, output_interval=H,
                          start_values={"omega_inner": 200.0, "omega_outer": 240.0},
                          output=["x_disk2"])
    unit = DualRotorUnit()
    unit.set("omega_inner", 200.0)
    unit.set("omega_outer", 240.0)
    unit.initialise(0.0, None)
    native = [unit.get("x_disk2")]
    for n in range(2000):
        unit.do_step(n * H, H)
        native.append(unit.get("x_disk2"))
    native = np.array(native)
    assert len(result) == 2001 and np.max(np.abs(native)) > 1e-7
    assert_allclose(result["x_disk2"], native, rtol=1e-12, atol=1e-12 * np.max(np.abs(native)))


def test_bad_parameter_raises_and_logs_the_variable(built_fmus, fmu_logger):
    logger, messages = fmu_logger
    unzipdir = extract(str(built_fmus["Controller"]))  # simulate_fmu leaves its own
    with pytest.raises(FMICallException) as caught:
        simulate_fmu(str(unzipdir), stop_time=H, debug_logging=True, logger=logger,
                     start_values={"sample_time": -1.0})
    shutil.rmtree(unzipdir, ignore_errors=True)
    assert caught.value.function == "fmi2ExitInitializationMode"
    assert caught.value.status == 3  # fmi2Error: this instance's error, not fmi2Fatal
    assert any("parameter sample_time must be finite > 0, got -1.0" in text
               for _, text in messages), messages


def test_step_error_raises_in_do_step_and_instance_can_be_freed(built_fmus, fmu_logger):
    """The DualRotor refuses a changed step (fmi2Error); terminating and freeing the
    instance afterwards, as many masters do, does not corrupt memory."""
    logger, messages = fmu_logger
    fmu, vr, unzipdir = _instance(built_fmus["DualRotor"], logger)
    _initialise(fmu, vr)
    fmu.doStep(0.0, H)
    with pytest.raises(FMICallException) as caught:
        fmu.doStep(H, 2 * H)
    assert caught.value.function == "fmi2DoStep"
    assert caught.value.status == 3
    assert any("communication step changed" in text for _, text in messages), messages
    _release(fmu, unzipdir)


def test_parameter_set_after_initialisation_is_refused(built_fmus, fmu_logger):
    logger, messages = fmu_logger
    fmu, vr, unzipdir = _instance(built_fmus["Controller"], logger)
    _initialise(fmu, vr)
    with pytest.raises(FMICallException) as caught:
        fmu.setReal([vr["kp"]], [1.0])
    assert caught.value.function == "fmi2SetReal"
    assert any("parameter kp is fixed" in text for _, text in messages), messages
    _release(fmu, unzipdir)


def test_three_amb_instances_in_one_process(built_fmus):
    """The master runs one AMB instance per bearing."""
    law = make_force_law(load_model().amb)
    fmus_ = []
    for x in (1e-4, 2e-4, -1e-4):
        fmu, vr, unzipdir = _instance(built_fmus["AMB"])
        _initialise(fmu, vr, {"x": x})
        fmus_.append((fmu, vr, unzipdir, x))
    for fmu, vr, _, x in fmus_:
        fmu.doStep(0.0, H)
        assert fmu.getReal([vr["fx"]])[0] == pytest.approx(law.forces(x, 0.0, 0.0, 0.0)[0],
                                                           rel=1e-12)
    for fmu, _, unzipdir, _ in fmus_:
        _release(fmu, unzipdir)


_SELF_CONTAINED = textwrap.dedent("""
    import json, shutil, sys
    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.simulation import instantiate_fmu
    controller, amb = sys.argv[1:3]
    # first FMU: its packages are imported from a copy fmpy deletes after the run
    simulate_fmu(controller, stop_time=1e-3, output_interval=1e-4)
    md = read_model_description(amb)
    unzipdir = extract(amb)
    fmu = instantiate_fmu(unzipdir, md, fmi_type="CoSimulation")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr["x"]], [2e-4])
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-4)
    fx = fmu.getReal([vr["fx"]])[0]
    names = ("pythonfmu", "fmus.slave", "amb_nmcm", "fmus.model_data.amb_section",
             "fmus.model_data.records")
    files = {n: sys.modules[n].__file__ for n in names}
    fmu.terminate()
    fmu.freeInstance()
    print(json.dumps({"unzipdir": str(unzipdir), "files": files, "fx": fx}))
    shutil.rmtree(unzipdir, ignore_errors=True)
""")


def test_fmu_runs_its_own_copy_of_the_packages(built_fmus, tmp_path):
    """In a fresh process the FMUs import the packages they ship, from their stable
    copies (a folder per content digest, where numba caches the compiled kernels), not
    the project's, even after the first FMU's extracted folder was deleted: modules both
    ship come from the FMU loaded first, the AMB's own from its copy."""
    cache = tmp_path / "cache"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["MSDS_FMU_CACHE"] = str(cache)
    out = subprocess.run(
        [sys.executable, "-c", _SELF_CONTAINED, str(built_fmus["Controller"]),
         str(built_fmus["AMB"])], cwd=tmp_path, env=env, capture_output=True, text=True,
        timeout=120, check=True)
    report = json.loads(out.stdout.strip().splitlines()[-1])
    with zipfile.ZipFile(built_fmus["AMB"]) as archive:
        digest = archive.read("resources/msds_packages.sha256").decode().strip()
    root = os.path.realpath(cache)
    for name, path in report["files"].items():
        if name == "pythonfmu":
            continue  # the host's own (imported before the FMU's) or the FMU's
        assert os.path.realpath(path).startswith(root + os.sep), (name, path)
    amb_copy = os.path.realpath(cache / digest)
    for name in ("amb_nmcm", "fmus.model_data.amb_section"):
        assert os.path.realpath(report["files"][name]).startswith(amb_copy + os.sep), name
    fx = make_force_law(load_model().amb).forces(2e-4, 0.0, 0.0, 0.0)[0]
    assert report["fx"] == pytest.approx(fx, rel=1e-12)


_TWICE = textwrap.dedent("""
    import sys
    from fmpy import simulate_fmu
    for run in range(3):
        simulate_fmu(sys.argv[1], stop_time=1e-3, output_interval=1e-4)
    print("ok")
""")


@pytest.mark.parametrize("name", list(UNITS))
def test_simulate_fmu_runs_again_after_its_folder_is_gone(built_fmus, name, tmp_path):
    """fmpy's simulate_fmu deletes the extracted folder after each run; pythonfmu keeps
    the first run's slave class, so the unit must read its data from the folder of the
    instance it serves (a fresh process, not importing the project)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", _TWICE, str(built_fmus[name])], cwd=tmp_path,
                         env=env, capture_output=True, text=True, timeout=180, check=False)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "ok"


@pytest.mark.parametrize(("name", "steps", "message"), [
    ("Controller", [(0.0, 0.0)], "communicationStepSize must be a finite number > 0 s, got 0.0"),
    ("Controller", [(0.0, -H)],
     "communicationStepSize must be a finite number > 0 s, got -2.5e-05"),
    ("DualRotor", [(0.0, H), (H, H), (0.0, H)],
     "currentCommunicationPoint 0.0 s is before the end of the previous step, 5e-05 s"),
    ("AMB", [(0.0, float("nan"))], "communicationStepSize must be a finite number > 0 s, got nan"),
])
def test_a_misused_do_step_is_an_fmi_error_with_the_reason(built_fmus, fmu_logger, name, steps,
                                                           message):
    logger, messages = fmu_logger
    fmu, vr, unzipdir = _instance(built_fmus[name], logger)
    _initialise(fmu, vr)
    for t, h in steps[:-1]:
        fmu.doStep(t, h)
    with pytest.raises(FMICallException) as caught:
        fmu.doStep(*steps[-1])
    assert caught.value.function == "fmi2DoStep" and caught.value.status == 3
    assert any(message in text for _, text in messages), messages
    _release(fmu, unzipdir)


@pytest.mark.parametrize(("name", "variable"), [("Controller", "x_amb1"),
                                                ("DualRotor", "fx_amb2"), ("AMB", "i_y")])
def test_a_nan_input_is_an_fmi_error_naming_the_variable(built_fmus, fmu_logger, name, variable):
    logger, messages = fmu_logger
    fmu, vr, unzipdir = _instance(built_fmus[name], logger)
    _initialise(fmu, vr)
    with pytest.raises(FMICallException) as caught:
        fmu.setReal([vr[variable]], [float("nan")])
    assert caught.value.function == "fmi2SetReal" and caught.value.status == 3
    assert any(f"input {variable} must be finite, got nan" in text for _, text in messages), \
        messages
    _release(fmu, unzipdir)


def test_an_unknown_value_reference_is_named(built_fmus, fmu_logger):
    logger, messages = fmu_logger
    fmu, vr, unzipdir = _instance(built_fmus["AMB"], logger)
    _initialise(fmu, vr)
    with pytest.raises(FMICallException) as caught:
        fmu.getReal([9999])
    assert caught.value.function == "fmi2GetReal" and caught.value.status == 3
    count = len(vr)
    assert any(f"fmi2GetReal: unknown value reference 9999 (this FMU's are 0 ... {count - 1})"
               in text for _, text in messages), messages
    _release(fmu, unzipdir)


CYCLES = textwrap.dedent("""
    import sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    for path in sys.argv[1:]:
        for _ in range(3):
            md = read_model_description(path)
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName="x",
                            modelIdentifier=md.coSimulation.modelIdentifier)
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.doStep(0.0, 1e-4)
            fmu.terminate()
            fmu.freeInstance()
            fmu.freeLibrary()
    print("all cycles done", flush=True)
""")


def test_load_free_reload_cycles_end_cleanly(built_fmus, tmp_path):
    """Issue 12: instantiate, free and unload each FMU three times in one process; the
    process exits normally (it segfaulted at exit on issue 11's main)."""
    proc = subprocess.run([sys.executable, "-c", CYCLES, *map(str, built_fmus.values())],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip() == "all cycles done"
