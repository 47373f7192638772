"""The co-simulation master on the native backend: coupling, convergence, verdicts."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from fmus.model_data.records import DEFAULT_MODEL_FILE, ModelFileError
from scenarios.analysis.harmonics import fit_harmonics
from scenarios.runs.run import prepare, run_model
from scenarios.runs.scenario_file import parse_scenario
from scenarios.studies.monolithic import MonolithicSettings, run_conventional_monolithic
from tests.scenarios.scenario_builders import scenario_from


def _disk1(result):
    s = result.series
    return np.column_stack([s.channel("rotor.x_disk1"), s.channel("rotor.y_disk1")])


#: The rotor applying the AMB forces as given (the coupling before interface laws).
FORCE_COUPLED = {"rotor": {"fmu": "DualRotor", "role": "rotor",
                           "parameters": {"amb_coupling": "force"}}}


#: The paper's variant: its 10 kHz controller on the undamped rotor, Newmark gamma 0.6.
PAPER = {"model": DEFAULT_MODEL_FILE.with_name("paper_controller_msds.toml"),
         "simulation": {"newmark_gamma": 0.6, "newmark_beta": 0.3025}}


def _cosim(step_s, stop_s=0.25, coupling="gauss-seidel", controller=None, **tables):
    """A linear-law run natively, the controller sampling once per step h."""
    sc = scenario_from(amb_models=["linear"], step_s=step_s, stop_time_s=stop_s,
                       coupling=coupling, controller={"sample_time_s": step_s,
                                                      **(controller or {})}, **tables)
    model, system = prepare(sc)
    return run_model(sc, "linear", "native", model, system)[0]


def _convergence(reference_loop, **tables):
    """Co-simulation (linear AMB law, Gauss-Seidel) against the monolithic run, same h."""
    errors = {}
    for h in (5e-5, 2.5e-5, 1.25e-5):
        mono = run_conventional_monolithic(
            reference_loop, 200.0, MonolithicSettings(step_s=h, stop_time_s=0.25),
            probe_nodes=(2,))
        cosim = _cosim(h, **tables)
        x_ref = mono.node_history(2)
        x = _disk1(cosim)
        assert_allclose(cosim.series.t_s, mono.t_s, rtol=0, atol=1e-12)
        errors[h] = float(np.abs(x - x_ref).max() / np.abs(x_ref).max())
    return errors


def test_force_coupled_cosimulation_converges_to_the_monolithic_solution(reference_loop):
    """With the AMB force held over a step (``amb_coupling = "force"``) the coupling
    error (explicit k_s x) is first order in h.

    The monolithic reference couples the AMBs' k_s x implicitly and holds the PID
    current, the co-simulation holds the whole AMB force over a step; the difference
    must halve with h (ratio 2 +- 25 %) and is stated at the default h = 2.5e-5 s.
    """
    e = _convergence(reference_loop, units=FORCE_COUPLED)
    print(f"\nforce-coupled co-simulation vs monolithic, disk 1, 0-0.25 s: {e}")
    assert e[2.5e-5] < 0.05
    assert_allclose(e[5e-5] / e[2.5e-5], 2.0, rtol=0.25)
    assert_allclose(e[2.5e-5] / e[1.25e-5], 2.0, rtol=0.25)


def test_interface_law_cosimulation_is_the_monolithic_solution(reference_loop):
    """With the interface laws (the default system) the rotor applies the AMB stiffness
    at its end-of-step position, as the monolithic run does: no coupling error is left
    (the linear law's tangent is exact), at every h."""
    e = _convergence(reference_loop)
    print(f"\ninterface-law co-simulation vs monolithic, disk 1, 0-0.25 s: {e}")
    assert max(e.values()) < 1e-9


def test_jacobi_destabilises_the_force_coupled_loop_of_the_papers_controller():
    """Jacobi feeds every unit the outputs of t_k: with the AMB force held (``force``
    coupling) the memoryless AMBs then act a full step late and the controller sees x
    one step later, two extra steps of delay. On the paper's variant (10 kHz board,
    undamped rotor, kept bounded by Newmark gamma = 0.6: one-step spectral radius
    0.9997) the Jacobi run grows until the control current saturates, the Gauss-Seidel
    run stays stable.
    """
    jacobi = _cosim(1e-4, stop_s=0.3, coupling="jacobi", units=FORCE_COUPLED, **PAPER)
    gauss_seidel = _cosim(1e-4, stop_s=0.3, units=FORCE_COUPLED, **PAPER)
    assert jacobi.verdict.status == "current saturated"
    assert gauss_seidel.verdict.status == "stable"
    peak = np.abs(jacobi.series.channel("controller.i_y_amb1")).max()
    assert peak == pytest.approx(3.0, rel=1e-12)


def _amplitudes(result, name, window_s=0.3):
    """(f_i, f_o) amplitudes (m) of a channel, least squares over the last window."""
    t, x = result.series.t_s, result.series.channel(name)
    sel = t > t[-1] - window_s
    amps, _ = fit_harmonics(t[sel], x[sel], np.array([200.0, 240.0]) / (2 * np.pi))
    return tuple(np.abs(amps))


def test_jacobi_leaves_the_force_coupled_reference_machine_stable(reference_loop):
    """The reference machine (damped rotor, 40 kHz board) under Jacobi with the AMB force
    held and no interface law: stable, as its one-step map says
    (``tests/controller/test_cosim_loop.py``). The delays cost accuracy, not stability:
    Gauss-Seidel's disk-1 amplitudes are the exact sampled machine's
    (:func:`controller.sampled_machine.sampled_unbalance_response`) within 0.1 %, and
    Jacobi's (two samples of delay on the current) those of the exact machine with two
    samples of delay within 0.3 % (the rest: k_s x one step late), 1.8 % above."""
    from controller.sampled_machine import sampled_unbalance_response

    h = 2.5e-5
    jacobi = _cosim(h, stop_s=1.5, coupling="jacobi", units=FORCE_COUPLED)
    gauss_seidel = _cosim(h, stop_s=1.5, units=FORCE_COUPLED)
    assert jacobi.verdict.status == gauss_seidel.verdict.status == "stable"
    for run, delay, tolerance in ((gauss_seidel, 0, 1e-3), (jacobi, 2, 3e-3)):
        exact = sampled_unbalance_response(reference_loop, 200.0, h, delay).amplitude(
            reference_loop.system, 2)
        for axis in "xy":
            assert_allclose(_amplitudes(run, f"rotor.{axis}_disk1"),
                            (exact[f"{axis}_fi"], exact[f"{axis}_fo"]), rtol=tolerance)


def test_jacobi_with_interface_laws_gives_the_gauss_seidel_answer():
    """The default system (AMB and controller interface laws): Jacobi at h = 2.5e-5 s is
    stable and, with the linear law, the rotor moves as under Gauss-Seidel up to
    round-off. The controller's own outputs are Gauss-Seidel's one step late (under
    Jacobi it sees x_k in the step that ends at t_k+1): the rotor evaluated its law."""
    jacobi = _cosim(2.5e-5, stop_s=0.3, coupling="jacobi", load={"force_n": 200.0})
    gauss_seidel = _cosim(2.5e-5, stop_s=0.3, load={"force_n": 200.0})
    assert jacobi.verdict.status == gauss_seidel.verdict.status == "stable"
    for name in gauss_seidel.series.names:
        gs, jac = gauss_seidel.series.channel(name), jacobi.series.channel(name)
        scale = max(float(np.ptp(gs)), 1e-300)
        if name.startswith("rotor."):
            assert np.max(np.abs(jac - gs)) / scale < 1e-9, name
        elif name.startswith("controller."):
            assert np.max(np.abs(jac[1:] - gs[:-1])) / scale < 1e-9, name


def test_output_sampling_is_independent_of_the_step():
    """output_interval 5 h records every 5th point of the same trajectory."""
    fine = _cosim(2.5e-5, stop_s=0.05)
    coarse = _cosim(2.5e-5, stop_s=0.05, simulation={"output_interval_s": 1.25e-4})
    assert coarse.series.t_s.size == 401
    assert_allclose(coarse.series.t_s, fine.series.t_s[::5], rtol=0, atol=1e-15)
    assert_allclose(_disk1(coarse), _disk1(fine)[::5], rtol=0, atol=0)


def test_runs_are_deterministic():
    a, b = _cosim(2.5e-5, stop_s=0.03), _cosim(2.5e-5, stop_s=0.03)
    assert np.array_equal(a.series.values, b.series.values)


def test_touchdown_ends_the_run_with_a_verdict():
    """A 3 kN step load on disk 1 throws the rotor onto the AMB 1 touchdown clearance."""
    result = _cosim(2.5e-5, stop_s=0.2, load={"force_n": 3000.0, "ramp_time_s": 0.0})
    v = result.verdict
    assert v.status == "touchdown"
    assert v.where == "AMB 1"
    assert 0.0 < v.time_s < 0.2
    assert result.steps < 8000
    # what was computed is kept, up to the touchdown
    assert_allclose(result.series.t_s[-1], v.time_s, rtol=0, atol=1e-12)
    s = result.series
    r = math.hypot(s.channel("rotor.x_amb1")[-1], s.channel("rotor.y_amb1")[-1])
    assert r > 0.5 * 2e-3


def test_saturated_current_is_a_verdict_not_an_abort():
    """A low current limit with a large load: the current sits at its limit."""
    result = _cosim(2.5e-5, stop_s=0.1, load={"force_n": 150.0, "ramp_time_s": 0.0},
                    controller={"current_limit_a": 0.5})
    assert result.verdict.status in ("current saturated", "touchdown")
    i = result.series.channel("controller.i_y_amb1")
    assert np.abs(i).max() == pytest.approx(0.5, rel=1e-12)


def test_connection_to_a_missing_variable_lists_what_the_unit_has(tmp_path):
    system = tmp_path / "sys.toml"
    from scenarios.cosim.system.description import DEFAULT_SYSTEM_FILE

    text = DEFAULT_SYSTEM_FILE.read_text().replace('to = ["amb1.i_x", ', 'to = ["amb1.i_q", ')
    system.write_text(text)
    sc = scenario_from(system=str(system), stop_time_s=0.001)
    model, system_desc = prepare(sc)
    with pytest.raises(ValueError, match=r"amb1\.i_q.*no Real input 'i_q'.*i_x, i_y, x, y"):
        run_model(sc, "linear", "native", model, system_desc)


@pytest.mark.parametrize(("table", "key", "value", "message"), [
    ("simulation", "step", 1e-4, r"simulation\.step: unknown key; expected one of step_s"),
    ("simulation", "step_s", "fast", r"simulation\.step_s: expected a number, got 'fast'"),
    ("simulation", "coupling", "newton", r"simulation\.coupling: expected one of"),
    ("load", "force_n", -5.0, r"load: force_n must be a finite number >= 0"),
    ("simulation", "output_interval_s", 1.1e-4,
     r"simulation: output_interval_s = 0.00011 must be a whole multiple of step_s"),
])
def test_bad_scenario_values_name_file_and_field(tmp_path, table, key, value, message):
    data = {"scenario": {"name": "bad"}, table: {key: value}}
    with pytest.raises(ModelFileError, match=r"^bad\.toml: " + message):
        parse_scenario(data, tmp_path / "bad.toml")


def test_unknown_section_and_missing_fmu(tmp_path):
    with pytest.raises(ModelFileError, match=r"bad\.toml: simulaton: unknown section"):
        parse_scenario({"scenario": {"name": "x"}, "simulaton": {}}, tmp_path / "bad.toml")
    sc = scenario_from(units={"controller": {"fmu": str(tmp_path / "nope.fmu"),
                                             "role": "controller"}})
    model, system = prepare(sc)
    with pytest.raises(ModelFileError, match=r"units\.controller\.fmu: FMU file not found"):
        run_model(sc, "linear", "fmu", model, system)
