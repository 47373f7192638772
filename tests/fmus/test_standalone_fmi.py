"""The standalone FMUs' FMI layer: what it refuses (one logged line each), what it honours,
and that its units compute what the pythonfmu FMUs compute, bit for bit.

The units are driven through fmpy's low-level FMU2Slave (the C functions, no master).
"""

from __future__ import annotations

import shutil
import zipfile
from ctypes import byref

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CoSimulation,
    fmi2ModelExchange,
)
from numpy.testing import assert_allclose

H = 2.5e-5


@pytest.fixture
def raw_fmu(fmu_logger):
    """open(path, folder=None) -> (FMU2Slave, model description, callbacks, folder)."""
    opened = []
    logger, messages = fmu_logger

    def open_(path, folder=None):
        md = read_model_description(str(path))
        folder = folder or extract(str(path))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="u")
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        opened.append((fmu, folder))
        return fmu, md, callbacks, folder

    yield open_, messages
    for fmu, folder in opened:
        fmu.freeLibrary()
        shutil.rmtree(folder, ignore_errors=True)


def _resources(folder) -> bytes:
    return ("file://" + str(folder) + "/resources").encode()


def _errors(messages):
    return [text for status, text in messages if status >= 3]


def test_instantiate_refuses_a_wrong_guid_model_exchange_and_no_resources(
        standalone_fmus, raw_fmu):
    open_, messages = raw_fmu
    fmu, md, callbacks, folder = open_(standalone_fmus["AMB"])
    cases = ((fmi2CoSimulation, b"{00000000-0000-0000-0000-000000000000}", _resources(folder),
              "fmuGUID {00000000-0000-0000-0000-000000000000} is not this FMU's"),
             (fmi2ModelExchange, md.guid.encode(), _resources(folder), "co-simulation only"),
             (fmi2CoSimulation, md.guid.encode(), None, "got NULL"),
             (fmi2CoSimulation, md.guid.encode(), b"http://example.org/r", "must be a file:"))
    for kind, guid, location, text in cases:
        before = len(messages)
        assert fmu.fmi2Instantiate(b"u", kind, guid, location, byref(callbacks), 0, 0) is None
        assert len(_errors(messages[before:])) == 1
        assert text in messages[-1][1]


def test_a_corrupted_model_data_file_is_refused_in_one_line(standalone_fmus, raw_fmu,
                                                            tmp_path):
    open_, messages = raw_fmu
    folder = tmp_path / "amb"
    with zipfile.ZipFile(standalone_fmus["AMB"]) as archive:
        archive.extractall(folder)
    data = folder / "resources" / "model_data.bin"
    original = data.read_bytes()
    fmu, md, callbacks, _ = open_(standalone_fmus["AMB"], str(folder))
    for damaged, text in ((original[: len(original) // 2], "is corrupted"),
                          (b"NOTMSDS!" + original[8:], "is not an MSDS model data file"),
                          (original + b"\0", "is corrupted (at its trailing bytes)")):
        data.write_bytes(damaged)
        before = len(messages)
        assert fmu.fmi2Instantiate(b"u", fmi2CoSimulation, md.guid.encode(), _resources(folder),
                                   byref(callbacks), 0, 0) is None
        assert len(_errors(messages[before:])) == 1
        assert text in messages[-1][1] and "model_data.bin" in messages[-1][1]


def _start(fmu, md, callbacks, folder, reals=(), integers=(), strings=()):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.instantiate(callbacks=callbacks)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for name, value in reals:
        fmu.setReal([vr[name]], [value])
    for name, value in integers:
        fmu.setInteger([vr[name]], [value])
    for name, value in strings:
        fmu.setString([vr[name]], [value])
    return vr


def test_a_parameter_the_build_cannot_honour_names_itself(standalone_fmus, raw_fmu):
    from fmpy.fmi1 import FMICallException

    open_, messages = raw_fmu
    fmu, md, callbacks, folder = open_(standalone_fmus["DualRotor"])
    _start(fmu, md, callbacks, folder, integers=[("load_disk", 2)])
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert _errors(messages) == [
        "fmi2ExitInitializationMode: parameter load_disk = 2 cannot be honoured: this "
        "standalone FMU computed its model data for load_disk = 1 at build time (build it "
        "again for another value: msds build --standalone)"]
    fmu.freeInstance()


def test_newmark_parameters_out_of_the_stable_family_are_refused(standalone_fmus, raw_fmu):
    from fmpy.fmi1 import FMICallException

    open_, messages = raw_fmu
    fmu, md, callbacks, folder = open_(standalone_fmus["DualRotor"])
    _start(fmu, md, callbacks, folder, reals=[("newmark_gamma", 0.6)])  # beta 0.25 < 0.3025
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, H)
    assert _errors(messages) == ["fmi2DoStep at t = 0 s: parameters newmark_gamma, "
                                 "newmark_beta: gamma must be >= 0.5 and beta >= "
                                 "(gamma + 1/2)^2 / 4, h > 0"]
    fmu.freeInstance()


def test_a_jacobian_rotor_with_forces_but_no_laws_is_refused(standalone_fmus, raw_fmu):
    from fmpy.fmi1 import FMICallException

    open_, messages = raw_fmu
    fmu, md, callbacks, folder = open_(standalone_fmus["DualRotor"])
    _start(fmu, md, callbacks, folder, reals=[("fx_amb1", 5.0)])  # default: jacobian
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, H)
    assert len(_errors(messages)) == 1
    assert "amb_coupling = 'jacobian' applies the AMBs' interface laws" in _errors(messages)[0]
    fmu.freeInstance()


def test_a_configuration_that_was_not_built_lists_the_built_ones(standalone_fmus, raw_fmu):
    from fmpy.fmi1 import FMICallException

    open_, messages = raw_fmu
    fmu, md, callbacks, folder = open_(standalone_fmus["AMB"])
    _start(fmu, md, callbacks, folder, strings=[("model", "bogus")])
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert _errors(messages) == ['fmi2ExitInitializationMode: parameter model = "bogus": this '
                                 'standalone FMU was built for "nmcm", "linear", "fem-map" only']
    fmu.freeInstance()


def test_a_kernel_failure_is_a_step_error_with_the_units_reason(standalone_fmus, raw_fmu):
    from fmpy.fmi1 import FMICallException

    open_, messages = raw_fmu
    fmu, md, callbacks, folder = open_(standalone_fmus["AMB"])
    vr = _start(fmu, md, callbacks, folder)
    fmu.exitInitializationMode()
    fmu.doStep(0.0, H)
    fmu.setReal([vr["x"]], [1.0])  # far beyond the air gap
    with pytest.raises(FMICallException):
        fmu.doStep(H, H)
    assert len(_errors(messages)) == 1
    assert "eccentricity reaches the air gap" in _errors(messages)[0]
    fmu.freeInstance()


def _outputs(path, start, stop=0.01, step=H):
    md = read_model_description(str(path))
    names = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    result = simulate_fmu(str(path), stop_time=stop, step_size=step, output_interval=step,
                          start_values=start, output=names)
    return np.column_stack([result[n] for n in names])


@pytest.mark.parametrize(("name", "start"), [
    ("DualRotor", {"omega_inner": 300.0, "omega_outer": 360.0, "fx_amb1": 5.0,
                   "load_force": 20.0, "amb_coupling": "force"}),
    ("DualRotor", {"omega_inner": 300.0, "omega_outer": 360.0, "fx0_amb1": 5.0,
                   "dfx_dx_amb1": 1e5, "dfx_dix_amb1": 90.0, "i_limit": 3.0,
                   "i_next0_x_amb1": 0.1, "di_next_dx_x_amb1": -2e3}),
    ("DualRotor", {"omega_inner": 300.0, "omega_outer": 360.0, "newmark_gamma": 0.6,
                   "newmark_beta": 0.3025, "substeps": 2, "speed_tolerance": 1.0}),
    ("DualRotor", {"omega_inner": 300.0, "amb_coupling": "force", "fx_amb2": 1.0}),
    ("AMB", {"x": 1e-4, "y": -5e-5, "i_x": 0.4, "model": "nmcm",
             "tangent_tolerance_m": 1e-6}),
    ("AMB", {"x": 1e-4, "i_y": -0.3, "model": "linear"}),
    ("Controller", {"x_amb1": 2e-5, "y_amb3": -1e-5}),
])
def test_the_standalone_unit_computes_what_the_pythonfmu_unit_does(standalone_fmus, built_fmus,
                                                                   name, start):
    """Bit for bit: the same kernels (numba's code of the same sources, generic CPU) on the
    same numbers; the honoured parameters (gamma, substeps, tolerances) included."""
    got = _outputs(standalone_fmus[name], start)
    expected = _outputs(built_fmus[name], start)
    assert np.isfinite(got).all() and np.ptp(got) > 0.0
    assert np.array_equal(got, expected)


def test_the_fem_map_amb_equals_the_pythonfmu_one(standalone_fmus, built_fmus):
    start = {"x": 2e-4, "y": 1e-4, "i_x": 0.8, "i_y": -0.5, "model": "fem-map"}
    got = _outputs(standalone_fmus["AMB"], start, stop=1e-3)
    expected = _outputs(built_fmus["AMB"], start, stop=1e-3)
    assert_allclose(got, expected, rtol=0, atol=1e-12 * np.ptp(expected))


def test_the_controller_at_a_step_of_four_samples(standalone_fmus, built_fmus):
    start = {"x_amb1": 2e-5, "d_y_amb2": 1e-6}
    got = _outputs(standalone_fmus["Controller"], start, step=1e-4)
    assert np.array_equal(got, _outputs(built_fmus["Controller"], start, step=1e-4))
