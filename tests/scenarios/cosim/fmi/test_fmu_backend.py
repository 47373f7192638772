"""The master on the FMU backend: same numbers as native, controller swap, faults, bad FMUs."""

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from fmus.model_data.records import ModelFileError
from scenarios.runs.run import prepare, run_model
from tests.scenarios.scenario_builders import scenario_from

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
#: canonical controller names -> the vendor FMU's
VENDOR_NAMES = {
    **{a: f"meas_{k}" for k, a in enumerate(
        ("x_amb1", "y_amb1", "x_amb2", "y_amb2", "x_amb3", "y_amb3"), 1)},
    **{f"i_{a}": f"cmd_{k}" for k, a in enumerate(
        ("x_amb1", "y_amb1", "x_amb2", "y_amb2", "x_amb3", "y_amb3"), 1)},
    "kp": "P", "ki": "I", "kd": "D", "derivative_filter": "Tf", "sensor_gain": "As",
    "amplifier_gain": "Aa", "current_limit": "Imax", "sample_time": "Ts",
}


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    from fmus.build import build_fmus

    dest = tmp_path_factory.mktemp("fmus")
    build_fmus(dest)
    return dest


@pytest.fixture(scope="session")
def fixture_fmus(tmp_path_factory):
    """The vendor-style and the faulty controller FMUs, built with pythonfmu."""
    from pythonfmu.builder import FmuBuilder

    dest = tmp_path_factory.mktemp("fixture_fmus")
    return {name: FmuBuilder.build_FMU(FIXTURES / f"{name}.py", dest)
            for name in ("vendor_pid_fmu", "faulty_fmu")}


def _run(scenario, backend, fmu_dir, amb_model="nmcm"):
    model, system = prepare(scenario)
    return run_model(scenario, amb_model, backend, model, system, fmu_dir=fmu_dir)


@pytest.mark.parametrize("amb_model", ["nmcm", "linear"])
def test_fmu_backend_gives_the_native_numbers(fmu_dir, amb_model):
    """0.1 s of the loaded scenario: every recorded channel equal to 1e-12 (relative to
    the channel's range)."""
    sc = scenario_from(amb_models=[amb_model], stop_time_s=0.1,
                       load={"force_n": 200.0, "ramp_time_s": 0.05})
    fmu, k_fmu = _run(sc, "fmu", fmu_dir, amb_model)
    native, k_native = _run(sc, "native", fmu_dir, amb_model)
    assert fmu.series.names == native.series.names
    assert fmu.steps == native.steps == 4000
    scale = np.abs(native.series.values).max(axis=0) + 1e-300
    assert_allclose(fmu.series.values / scale, native.series.values / scale, rtol=0, atol=1e-12)
    assert k_fmu == k_native


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_the_c_exchange_is_the_python_loop_bit_for_bit(fmu_dir, coupling):
    """All units FMUs: the master's exchange in C (scenarios/cosim/fmi/exchange.c) and
    its Python loop make the same FMI calls on the same values."""
    from scenarios.cosim.fmi.exchange import exchange_library
    from scenarios.cosim.master.co_simulation import CoSimulation
    from scenarios.runs.run import master_settings
    from scenarios.runs.units_setup import close_all, open_units, operation_signals

    assert exchange_library() is not None  # gcc is there: CI would not test it otherwise
    sc = scenario_from(amb_models=["nmcm"], stop_time_s=0.05, coupling=coupling,
                       load={"force_n": 200.0, "ramp_time_s": 0.02})
    model, system = prepare(sc)
    results = []
    for use_c in (True, False):
        handles = open_units(system, sc, model, "nmcm", "fmu", fmu_dir)
        try:
            cosim = CoSimulation(system, handles, operation_signals(sc, model),
                                 master_settings(sc, model))
            assert cosim._exchange is not None
            if not use_c:
                cosim._exchange = None
            results.append(cosim.run())
        finally:
            close_all(handles)
    c, python = results
    assert c.verdict == python.verdict
    assert c.steps == python.steps == 2000
    assert np.array_equal(c.series.values, python.series.values)


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_the_c_exchange_clips_an_external_controller_as_the_python_loop(fmu_dir, coupling):
    """U_big on the FMU backend: the controller FMU stands for a vendor's (the system
    description names another file) and the master's limit is below what it sends; the
    C exchange clips and counts its commands exactly as the Python loop does."""
    import dataclasses

    from scenarios.cosim.master.co_simulation import CoSimulation
    from scenarios.runs.run import master_settings
    from scenarios.runs.units_setup import close_all, open_units, operation_signals

    sc = scenario_from(amb_models=["linear"], stop_time_s=0.03, coupling=coupling,
                       load={"force_n": 400.0, "ramp_time_s": 0.01})
    model, system = prepare(sc)
    units = dict(system.units)
    units["controller"] = dataclasses.replace(units["controller"], fmu="/vendor/Board.fmu")
    vendor = dataclasses.replace(system, units=units)
    settings = dataclasses.replace(master_settings(sc, model), current_limit_a=1.0)
    results, reports = [], []
    for use_c in (True, False):
        handles = open_units(system, sc, model, "linear", "fmu", fmu_dir)
        try:
            cosim = CoSimulation(vendor, handles, operation_signals(sc, model), settings)
            assert cosim.command_limit is not None and cosim._exchange is not None
            if not use_c:
                cosim._exchange = None
            results.append(cosim.run())
            reports.append(cosim.command_limit.report())
        finally:
            close_all(handles)
    (c, python), (c_report, python_report) = results, reports
    assert c_report["total"] > 100  # the 400 N load asks for more than 1 A
    assert c_report == python_report
    assert c.verdict == python.verdict and c.steps == python.steps
    assert np.array_equal(c.series.values, python.series.values)
    currents = [k for k, n in enumerate(c.series.names) if n.startswith("controller.i_")]
    assert np.abs(c.series.values[:, currents]).max() == 1.0


def test_controller_swapped_for_a_vendor_fmu_through_the_name_mapping(fmu_dir, fixture_fmus):
    """Another FMU with other variable names replaces the controller via the scenario's
    mapping; the run is the built-in controller's to 1e-12."""
    vendor = {"controller": {"fmu": str(fixture_fmus["vendor_pid_fmu"]), "role": "controller",
                             "variables": VENDOR_NAMES}}
    sc_vendor = scenario_from(stop_time_s=0.05, units=vendor)
    sc_builtin = scenario_from(stop_time_s=0.05)
    swapped, _ = _run(sc_vendor, "native", fmu_dir)  # built-ins native, vendor as FMU
    builtin, _ = _run(sc_builtin, "native", fmu_dir)
    assert swapped.verdict.status == "stable"
    assert swapped.series.names == builtin.series.names  # recorded under the canonical names
    assert_allclose(swapped.series.values, builtin.series.values, rtol=1e-12, atol=1e-18)


def test_a_mapping_naming_a_missing_variable_lists_what_the_fmu_has(fmu_dir, fixture_fmus):
    names = dict(VENDOR_NAMES, x_amb1="meas_9")
    sc = scenario_from(stop_time_s=0.01, units={"controller": {
        "fmu": str(fixture_fmus["vendor_pid_fmu"]), "role": "controller", "variables": names}})
    with pytest.raises(ValueError, match=r"no Real input 'meas_9'; its inputs are: meas_1, "):
        _run(sc, "native", fmu_dir)


@pytest.mark.parametrize(("mode", "status", "stop_s", "text"), [
    (1, "diverged", 0.010025,
     r"^unit 'controller': output i_y_amb1 \(A\) is nan at t = 0\.010025 s$"),
    (2, "failed", 0.01, r"^unit 'controller': fmi2DoStep returned fatal at t = 0\.01 s: .*"
                        r"FaultyController: failing on purpose"),
])
@pytest.mark.parametrize("backend", ["native", "fmu"])  # the Python loop, the C exchange
def test_a_failing_fmu_stops_the_run_naming_unit_variable_and_time(
        fmu_dir, fixture_fmus, mode, status, stop_s, text, backend):
    """A NaN output or an FMU error ends the run; the record up to then is kept, the
    instance is freed and its extracted folder removed."""
    import tempfile

    faulty = {"controller": {"fmu": str(fixture_fmus["faulty_fmu"]), "role": "controller",
                             "parameters": {"fail_at": 0.0100125, "mode": mode}}}
    sc = scenario_from(stop_time_s=0.05, units=faulty)
    before = set(Path(tempfile.gettempdir()).iterdir())
    result, _ = _run(sc, backend, fmu_dir)
    assert result.verdict.status == status
    assert re.search(text, result.verdict.message) is not None
    assert "\n" not in result.verdict.message
    assert_allclose(result.verdict.time_s, stop_s, rtol=1e-9)
    assert result.series.t_s[-1] <= stop_s + 1e-12
    assert set(Path(tempfile.gettempdir()).iterdir()) - before == set()



def test_a_failing_fmu_keeps_its_cause_and_log_for_debugging(fmu_dir, fixture_fmus, caplog):
    """Issue 22 item 7: the run's one-line verdict, and (logged at DEBUG, ``msds --debug``)
    the UnitCallError raised from fmpy's error, the FMU's log messages as its notes."""
    from fmpy.fmi1 import FMICallException

    from scenarios.cosim.handles.unit_handle import UnitCallError

    faulty = {"controller": {"fmu": str(fixture_fmus["faulty_fmu"]), "role": "controller",
                             "parameters": {"fail_at": 0.0100125, "mode": 2}}}
    sc = scenario_from(stop_time_s=0.05, units=faulty)
    with caplog.at_level("DEBUG", logger="scenarios.cosim.master.co_simulation"):
        result, _ = _run(sc, "fmu", fmu_dir)
    assert result.verdict.status == "failed" and "\n" not in result.verdict.message
    [record] = [r for r in caplog.records if r.exc_info]
    error = record.exc_info[1]
    assert isinstance(error, UnitCallError) and str(error) == result.verdict.message
    assert isinstance(error.__cause__, FMICallException)
    assert any("FaultyController: failing on purpose" in note for note in error.__notes__)
    assert "FaultyController: failing on purpose" in record.getMessage() + caplog.text

def _fake_fmu(path, fmi_version="2.0", cosim=True):
    kind = ('<CoSimulation modelIdentifier="Fake"/>' if cosim
            else '<ModelExchange modelIdentifier="Fake"/>')
    xml = (f'<?xml version="1.0" encoding="UTF-8"?><fmiModelDescription fmiVersion="{fmi_version}" '
           f'modelName="Fake" guid="{{00000000-0000-0000-0000-000000000000}}">{kind}'
           '<ModelVariables/><ModelStructure/></fmiModelDescription>')
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", xml)
    return path


@pytest.mark.parametrize(("version", "cosim", "message"), [
    ("1.0", True, r"units\.controller\.fmu: fake\.fmu is FMI 1\.0; expected FMI 2\.0"),
    ("2.0", False, r"units\.controller\.fmu: fake\.fmu is not a co-simulation FMU"),
])
def test_an_fmu_that_is_not_fmi2_cosimulation_is_refused(tmp_path, fmu_dir, version, cosim,
                                                         message):
    fake = _fake_fmu(tmp_path / "fake.fmu", version, cosim)
    sc = scenario_from(units={"controller": {"fmu": str(fake), "role": "controller"}})
    with pytest.raises(ModelFileError, match=r"^test_scenario\.toml: " + message):
        _run(sc, "fmu", fmu_dir)
