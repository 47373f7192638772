"""The compiled native loop and the compiled unit kernels give the generic answer.

Three paths through the same scenario: the units' Python reference code
(``compiled = false``, today's arithmetic: numpy's BLAS for the Newmark step, the
Python-level force-law and PID calls), the compiled kernels stepped by the generic
master loop (a no-op observer keeps the master on it), and the compiled native loop
(:mod:`scenarios.cosim.master.native_loop`, many steps per call). The last two must agree bit
for bit, verdicts included; the compiled kernels must agree with the reference code to
1e-12 of each channel's range (the kernels sum the Newmark products in their own order).
"""

import dataclasses

import numpy as np
import pytest

from scenarios.cosim.master.co_simulation import CoSimulation
from scenarios.runs.run import master_settings, prepare
from scenarios.runs.units_setup import close_all, open_units, operation_signals
from tests.scenarios.scenario_builders import scenario_from

UNITS = (("rotor", "DualRotor", "rotor"), ("controller", "Controller", "controller"),
         ("amb1", "AMB", "amb"), ("amb2", "AMB", "amb"), ("amb3", "AMB", "amb"))


class _Watch:
    """A no-op observer: keeps the master on its generic, unit-by-unit loop."""

    def __init__(self) -> None:
        self.steps = 0

    def before_step(self, k: int) -> None:
        self.steps += 1

    def after_step(self, k: int) -> None:
        pass


def _reference_units() -> dict[str, dict]:
    units = {n: {"fmu": f, "role": r, "parameters": {"compiled": False}} for n, f, r in UNITS}
    units["rotor"]["parameters"]["amb_coupling"] = "jacobian"
    return units


def _run(scenario, amb_model, generic=False):
    model, system = prepare(scenario)
    handles = open_units(system, scenario, model, amb_model, "native")
    try:
        cosim = CoSimulation(system, handles, operation_signals(scenario, model),
                             master_settings(scenario, model))
        watch = _Watch() if generic else None
        result = cosim.run(observer=watch)
    finally:
        close_all(handles)
    if generic:
        assert watch.steps == result.steps
    return result


def _same(a, b):
    assert a.verdict == b.verdict
    assert a.steps == b.steps
    assert a.series.names == b.series.names
    assert np.array_equal(a.series.t_s, b.series.t_s)
    assert np.array_equal(a.series.values, b.series.values)


LOADED = {"force_n": 200.0, "ramp_time_s": 0.1}


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("amb_model", ["nmcm", "linear"])
def test_native_loop_is_the_generic_loop_bit_for_bit(amb_model, coupling):
    sc = scenario_from(amb_models=[amb_model], stop_time_s=0.25, coupling=coupling,
                       load=LOADED)
    _same(_run(sc, amb_model), _run(sc, amb_model, generic=True))


@pytest.mark.parametrize("amb_model", ["nmcm", "linear"])
def test_compiled_kernels_match_the_reference_code(amb_model):
    """Fig. 10 (200 N on disk 1), 0.2 s: every channel within 1e-12 of its range."""
    compiled = _run(scenario_from(amb_models=[amb_model], stop_time_s=0.2, load=LOADED),
                    amb_model)
    reference = _run(scenario_from(amb_models=[amb_model], stop_time_s=0.2, load=LOADED,
                                   units=_reference_units()), amb_model)
    assert compiled.verdict.status == reference.verdict.status == "stable"
    scale = np.ptp(reference.series.values, axis=0)
    scale[scale == 0.0] = 1.0
    worst = np.max(np.abs(compiled.series.values - reference.series.values) / scale)
    print(f"\n{amb_model}: compiled vs reference, worst channel {worst:.2e} of its range")
    assert worst <= 1e-12


@pytest.mark.parametrize(("tables", "status"), [
    ({"load": {"force_n": 900.0, "ramp_time_s": 0.01}}, "touchdown"),
    ({"controller": {"kp": 60.0}, "load": {"force_n": 200.0, "ramp_time_s": 0.05}},
     "current saturated"),
])
def test_verdicts_are_the_generic_loops(tables, status):
    sc = scenario_from(amb_models=["nmcm"], stop_time_s=0.4, **tables)
    fused, generic = _run(sc, "nmcm"), _run(sc, "nmcm", generic=True)
    assert fused.verdict.status == status
    _same(fused, generic)


def test_a_run_up_refactorises_inside_the_compiled_loop():
    """Speeds change every step (tolerance 0): the fused loop refactorises the rotor's
    operator in place and gives the generic loop's numbers, and the reference code's
    (an explicit operator rebuilt with numpy at every step) to 1e-12 of the range."""
    run_up = {"run_up_to_rad_s": 260.0, "run_up_time_s": 0.04, "run_up_start_s": 0.005}
    sc = scenario_from(amb_models=["linear"], stop_time_s=0.05, operation=run_up)
    fused = _run(sc, "linear")
    _same(fused, _run(sc, "linear", generic=True))
    reference = _run(scenario_from(amb_models=["linear"], stop_time_s=0.05, operation=run_up,
                                   units=_reference_units()), "linear")
    scale = np.ptp(reference.series.values, axis=0)
    scale[scale == 0.0] = 1.0
    worst = np.max(np.abs(fused.series.values - reference.series.values) / scale)
    print(f"\nrun-up: compiled vs reference, worst channel {worst:.2e} of its range")
    assert worst <= 1e-12


def test_output_interval_and_interrupt_points_agree():
    sc = scenario_from(amb_models=["linear"], stop_time_s=0.25,
                       simulation={"output_interval_s": 7e-4})
    fused, generic = _run(sc, "linear"), _run(sc, "linear", generic=True)
    _same(fused, generic)
    assert fused.series.t_s.size == 1 + 2500 // 7


def test_a_replaced_unit_falls_back_to_the_generic_loop(tmp_path):
    """A reference (Python) controller is not compiled: the master steps unit by unit,
    with the same numbers as the compiled units to 1e-12."""
    units = {"controller": {"fmu": "Controller", "role": "controller",
                            "parameters": {"compiled": False}}}
    sc = scenario_from(amb_models=["linear"], stop_time_s=0.05, units=units)
    plain = scenario_from(amb_models=["linear"], stop_time_s=0.05)
    a, b = _run(sc, "linear"), _run(plain, "linear")
    assert np.array_equal(a.series.values, b.series.values)  # the PID kernel is exact
    assert dataclasses.asdict(a.verdict) == dataclasses.asdict(b.verdict)


INJECTED = {"axis": "y_amb2", "amplitude_m": 2e-6, "frequency_hz": 730.0, "start_time_s": 0.01}


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_an_injected_sine_is_the_generic_loops_bit_for_bit(coupling):
    """The sensitivity test's sine at a controller input: native = generic, and it acts
    (the injected axis moves off the run without it; d is recorded when asked)."""
    sc = scenario_from(amb_models=["nmcm"], stop_time_s=0.05, coupling=coupling,
                       injection=INJECTED)
    fused, generic = _run(sc, "nmcm"), _run(sc, "nmcm", generic=True)
    _same(fused, generic)
    plain = _run(scenario_from(amb_models=["nmcm"], stop_time_s=0.05, coupling=coupling),
                 "nmcm")
    y = fused.series.channel("rotor.y_amb2") - plain.series.channel("rotor.y_amb2")
    t = fused.series.t_s
    assert np.abs(y[t <= 0.01]).max() == 0.0  # nothing before the sine starts
    assert np.abs(y[t > 0.02]).max() > 1e-7


def test_an_injected_sine_in_the_compiled_kernel_is_the_reference_codes():
    """The PID kernel with a disturbance gives the Python reference path's currents."""
    sc = scenario_from(amb_models=["linear"], stop_time_s=0.03, injection=INJECTED)
    units = {"controller": {"fmu": "Controller", "role": "controller",
                            "parameters": {"compiled": False}}}
    ref = scenario_from(amb_models=["linear"], stop_time_s=0.03, injection=INJECTED,
                        units=units)
    a, b = _run(sc, "linear"), _run(ref, "linear")
    assert np.array_equal(a.series.values, b.series.values)


def test_a_zero_disturbance_changes_no_bit():
    """A sine that starts after the run's end leaves every bit as without [injection]
    (that d = 0 is the controller before the inputs existed, -A_s (x - 0) = -A_s x, is
    checked by the PIDBoard test: the C board without them equals it bit for bit)."""
    sc = scenario_from(amb_models=["nmcm"], stop_time_s=0.03)
    injected_zero = scenario_from(amb_models=["nmcm"], stop_time_s=0.03,
                                  injection={"axis": "x_amb1", "amplitude_m": 1e-7,
                                             "start_time_s": 1.0})
    _same(_run(sc, "nmcm"), _run(injected_zero, "nmcm"))
