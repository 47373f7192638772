"""The co-simulation unit classes against the physics packages they wrap."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from amb_nmcm.force_law import linearize, make_force_law
from controller.pid import DiscretePID
from fmus.amb_unit import AMBUnit, amb_parameter_values
from fmus.controller_unit import AXES, ControllerUnit
from fmus.dual_rotor_unit import PROBES, DualRotorUnit, probe_nodes
from fmus.ports import SI_UNITS, UnitParameterError
from rotor_fe.transient import DualRotorStepper

#: The communication step: the reference controller board's sample time (s).
H = 2.5e-5


@pytest.mark.parametrize("cls", [DualRotorUnit, AMBUnit, ControllerUnit])
def test_every_port_has_a_unit_a_description_and_a_unique_name(cls):
    names = [p.name for p in cls.ports]
    assert len(names) == len(set(names))
    for p in cls.ports:
        assert p.unit in SI_UNITS
        assert len(p.description) > 3


def test_rotor_unit_is_the_stepper(reference_model, reference_system):
    """With held AMB forces and speeds, the unit reproduces DualRotorStepper bit for bit."""
    unit = DualRotorUnit()
    unit.set("amb_coupling", "force")  # the forces as given, no interface laws
    unit.set("omega_inner", 200.0)
    unit.set("omega_outer", 240.0)
    unit.initialise(0.0, None)
    stepper = DualRotorStepper(reference_system, H, probe_nodes(reference_model.rotor),
                               200.0, 240.0)
    forces = np.array([1.0, -2.0, 0.5, 0.0, -1.0, 3.0])
    for k, name in enumerate(f"f{a}_amb{j}" for j in (1, 2, 3) for a in "xy"):
        unit.set(name, forces[k])
    for k in range(200):
        unit.do_step(k * H, H)
        expected = stepper.advance(forces, 200.0, 240.0)
    got = np.array([unit.get(f"{a}_{p}") for p in PROBES for a in "xy"])
    assert np.array_equal(got, expected)
    assert unit.get("angle_inner") == stepper.angles_rad[0]


def test_rotor_unit_substeps_match_a_finer_stepper(reference_model, reference_system):
    unit = DualRotorUnit()
    unit.set("substeps", 4)
    unit.set("omega_inner", 200.0)
    unit.set("omega_outer", 240.0)
    unit.initialise(0.0, None)
    stepper = DualRotorStepper(reference_system, H / 4, probe_nodes(reference_model.rotor),
                               200.0, 240.0)
    for k in range(50):
        unit.do_step(k * H, H)
    for _ in range(200):
        expected = stepper.advance(np.zeros(6), 200.0, 240.0)
    assert_allclose(unit.get("x_disk2"), expected[2 * PROBES.index("disk2")], rtol=1e-12)


def test_rotor_unit_load_acts_on_its_disk(reference_system):
    """A static load held long enough deflects its disk along the load direction."""
    unit = DualRotorUnit()
    unit.set("unbalance_inner_eccentricity", 0.0)
    unit.set("unbalance_outer_eccentricity", 0.0)
    unit.set("load_disk", 3)
    unit.set("load_direction", 0.0)  # +x
    unit.set("load_force", 50.0)
    unit.initialise(0.0, None)
    unit.do_step(0.0, H)
    for k in range(1, 20):
        unit.do_step(k * H, H)
    assert unit.get("x_disk3") > 0.0
    assert unit.get("y_disk3") == 0.0
    assert abs(unit.get("x_disk3")) > abs(unit.get("x_disk1"))


def test_rotor_unit_rejects_a_bad_parameter():
    unit = DualRotorUnit()
    unit.set("load_disk", 7)
    with pytest.raises(UnitParameterError, match="load_disk must be 1-4, got 7"):
        unit.initialise(0.0, None)


def test_controller_unit_is_the_discrete_pid(reference_model):
    unit = ControllerUnit()
    unit.initialise(0.0, None)
    pid = DiscretePID(reference_model.controller, H)
    x = np.zeros(6)
    expected = pid.step(x).copy()
    rng = np.random.default_rng(7)
    for k in range(100):
        x = 1e-5 * rng.standard_normal(6)
        for name, value in zip(AXES, x, strict=True):
            unit.set(name, value)
        unit.do_step(k * H, H)
        expected = pid.step(x).copy()
    got = np.array([unit.get(f"i_{a}") for a in AXES])
    assert np.array_equal(got, expected)


def test_controller_samples_at_its_own_period():
    """T_s = 2 h: the current changes every second step only (held between samples)."""
    unit = ControllerUnit()
    unit.set("sample_time", 2 * H)
    unit.initialise(0.0, None)
    values = []
    for k in range(6):
        unit.set("y_amb1", 1e-8 * (k + 1))  # small: the current stays below its limit
        unit.do_step(k * H, H)
        values.append(unit.get("i_y_amb1"))
    assert all(math.isfinite(v) for v in values)
    assert values[0] == 0.0 and values[1] != 0.0  # first sample at t = 2 h
    assert values[2] == values[1] and values[4] == values[3] and values[3] != values[1]


def test_controller_rejects_a_negative_sample_time():
    unit = ControllerUnit()
    unit.set("sample_time", -1.0)
    with pytest.raises(UnitParameterError, match="parameter sample_time must be finite > 0"):
        unit.initialise(0.0, None)


@pytest.mark.parametrize("model", ["nmcm", "linear", "fem-map"])
def test_amb_unit_is_the_force_law(reference_model, model):
    unit = AMBUnit()
    for name, value in amb_parameter_values(reference_model.amb).items():
        unit.set(name, value)
    unit.set("model", model)
    unit.initialise(0.0, None)
    law = make_force_law(reference_model.amb, model)
    k_i, k_s = linearize(law)
    assert unit.get("k_i") == k_i and unit.get("k_s") == k_s
    for name, value in (("x", 2e-4), ("y", -1e-4), ("i_x", 0.5), ("i_y", -1.2)):
        unit.set(name, value)
    unit.do_step(0.0, H)
    fx, fy = law.forces(2e-4, -1e-4, 0.5, -1.2)
    if model == "fem-map":  # the compiled B-spline sums against FITPACK's: round-off
        assert_allclose([unit.get("fx"), unit.get("fy")], [fx, fy], rtol=1e-13)
    else:
        assert unit.get("fx") == fx and unit.get("fy") == fy
    ev = law.evaluate(2e-4, -1e-4, 0.5, -1.2)
    assert_allclose([unit.get(f"i_coil_{p}") for p in ("xp", "xn", "yp", "yn")],
                    ev.coil_currents_a, rtol=1e-12)
    assert_allclose([unit.get(f"b_{p}") for p in ("xp", "xn", "yp", "yn")],
                    ev.gap_flux_density_t, rtol=1e-12)
    assert math.isfinite(unit.get("fx"))


def test_amb_unit_names_a_bad_geometry_parameter(reference_model):
    unit = AMBUnit()
    unit.set("air_gap_m", -0.002)
    with pytest.raises(UnitParameterError, match="air_gap_m must be finite and > 0"):
        unit.initialise(0.0, None)


@pytest.mark.parametrize("compiled", [True, False])  # the kernel's rule, its Python source
def test_rotor_coupling_default_is_jacobian_and_refuses_unconnected_laws(compiled):
    """The default applies the interface laws; a step with a force input set but every
    law input still 0 (the forces connected, the laws not) fails with one line."""
    unit = DualRotorUnit()
    assert unit.get("amb_coupling") == "jacobian"
    unit.set("compiled", compiled)
    unit.initialise(0.0, None)
    unit.set("fx_amb1", 5.0)
    with pytest.raises(UnitParameterError, match=r"amb_coupling = 'jacobian' applies the "
                       r"AMBs' interface laws, but their inputs .* are all 0 while the force "
                       r"inputs .* set amb_coupling = 'force'"):
        unit.do_step(0.0, H)


def _disk1_under(coupling: str, rotor_parameters: dict) -> np.ndarray:
    """Disk 1 x, y over 0.1 s of a 100 N ramped load, linear AMB law, native units, the
    rotor with only the given parameters (the system description's replaced)."""
    from scenarios.runs.run import prepare, run_model
    from tests.scenarios.scenario_builders import scenario_from

    sc = scenario_from(amb_models=["linear"], stop_time_s=0.1, coupling=coupling,
                       load={"force_n": 100.0, "ramp_time_s": 0.05},
                       units={"rotor": {"fmu": "DualRotor", "role": "rotor",
                                        "parameters": rotor_parameters}})
    model, system = prepare(sc)
    series = run_model(sc, "linear", "native", model, system)[0].series
    return np.column_stack([series.channel("rotor.x_disk1"), series.channel("rotor.y_disk1")])


def test_rotor_default_coupling_gives_the_gauss_seidel_answer_under_jacobi():
    """Connected as the shipped system description connects it, the rotor with its default
    parameters gives under a Jacobi master what Gauss-Seidel gives (within 1e-12 of the
    range: the linear law's tangent is exact); the force coupling does not (above 1e-4)."""
    default_gs = _disk1_under("gauss-seidel", {})
    scale = np.ptp(default_gs, axis=0)
    default_jacobi = _disk1_under("jacobi", {})
    assert np.max(np.abs(default_jacobi - default_gs) / scale) <= 1e-12
    force_jacobi = _disk1_under("jacobi", {"amb_coupling": "force"})
    assert np.max(np.abs(force_jacobi - default_gs) / scale) > 1e-4
