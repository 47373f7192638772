"""A controller FMU without the interface laws under Jacobi: PIDBoard on the reference machine.

PIDBoard (the vendor example in C, ``fmus/examples/pid_board/``) exchanges values only, so
under a Jacobi master its currents reach the AMBs one step late: one sample of
computation delay. On the reference machine (damped rotor, 40 kHz board) that loop is
stable (``tests/controller/test_cosim_loop.py``), so the vendor controller runs under
the project's Jacobi master and under libcosim on the exported SSP, with the disk-1
amplitudes within 1 % of Gauss-Seidel's. The independent reference: with the linear law
the Gauss-Seidel run is the exact sampled machine
(:func:`controller.sampled_machine.sampled_unbalance_response`) and the Jacobi run the
exact machine with one sample of delay, each within 0.1 %.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from controller.sampled_machine import sampled_unbalance_response
from fmus.model_data.model import load_model
from scenarios.analysis.harmonics import fit_harmonics
from scenarios.cosim.ssp.libcosim_engine import run_libcosim
from scenarios.runs.machine_stability import linear_loop
from scenarios.runs.run import prepare, run_model
from scenarios.runs.scenario_file import parse_scenario
from scenarios.runs.ssp_export import export_ssp

PID_BOARD = Path(__file__).resolve().parents[4] / "scenarios" / "fig10_pid_board.toml"
STOP_S, WINDOW_S = 1.5, 0.3
KEYS = ("x_fi", "x_fo", "y_fi", "y_fo")


def _scenario(fmu_dir: Path, coupling: str):
    data = tomllib.loads(PID_BOARD.read_text())
    data["units"]["controller"]["fmu"] = str(fmu_dir / "PIDBoard.fmu")
    data["simulation"].update(coupling=coupling, stop_time_s=STOP_S,  # every step recorded,
                              output_interval_s=data["simulation"]["step_s"])  # as libcosim
    return parse_scenario(data, PID_BOARD)


def _amplitudes(t: np.ndarray, series, omega_i: float, ratio: float) -> dict[str, float]:
    """Disk-1 amplitudes (m) at f_i and f_o, least squares over the last window."""
    sel = t > t[-1] - WINDOW_S
    f = np.array([omega_i, ratio * omega_i]) / (2 * np.pi)
    out = {}
    for axis in "xy":
        amps, _ = fit_harmonics(t[sel], series.channel(f"rotor.{axis}_disk1")[sel], f)
        out[f"{axis}_fi"], out[f"{axis}_fo"] = np.abs(amps)
    return out


@pytest.fixture(scope="module")
def runs(ssp_fmu_dir, tmp_path_factory):
    """Master Gauss-Seidel and Jacobi (both laws; the built-in units native, PIDBoard an
    FMU) and libcosim on the exported SSP (linear law), 1.5 s each."""
    found = {}
    for coupling in ("gauss-seidel", "jacobi"):
        scenario = _scenario(ssp_fmu_dir, coupling)
        model, system = prepare(scenario)
        for amb_model in scenario.info.amb_models:
            found[coupling, amb_model] = run_model(scenario, amb_model, "native", model, system,
                                                   fmu_dir=ssp_fmu_dir)[0]
    ssp = export_ssp(_scenario(ssp_fmu_dir, "jacobi"),
                     tmp_path_factory.mktemp("vendor") / "pid_board.ssp", "linear", ssp_fmu_dir)
    found["libcosim", "linear"] = run_libcosim(ssp, STOP_S)
    return found


def _disk1(run, scenario) -> dict[str, float]:
    model = load_model(scenario.model_path())
    loop = linear_loop(scenario, model)
    return _amplitudes(run.series.t_s, run.series, 200.0, loop.speed_ratio)


@pytest.mark.parametrize("amb_model", ["nmcm", "linear"])
def test_jacobi_is_stable_and_within_1_percent_of_gauss_seidel(runs, ssp_fmu_dir, amb_model):
    scenario = _scenario(ssp_fmu_dir, "jacobi")
    gs, jac = runs["gauss-seidel", amb_model], runs["jacobi", amb_model]
    assert gs.verdict.status == jac.verdict.status == "stable"
    a_gs, a_jac = _disk1(gs, scenario), _disk1(jac, scenario)
    print(f"\n{amb_model}: Jacobi / Gauss-Seidel - 1: "
          + ", ".join(f"{k} {a_jac[k] / a_gs[k] - 1:+.4f}" for k in KEYS))
    for key in KEYS:
        assert a_jac[key] == pytest.approx(a_gs[key], rel=0.01), key


def test_the_runs_are_the_exact_machine_with_and_without_the_delay(runs, ssp_fmu_dir):
    """Linear law: Gauss-Seidel = the board's exact hold, Jacobi = one sample of delay."""
    scenario = _scenario(ssp_fmu_dir, "jacobi")
    loop = linear_loop(scenario, load_model(scenario.model_path()))
    for coupling, delay in (("gauss-seidel", 0), ("jacobi", 1)):
        exact = sampled_unbalance_response(loop, 200.0, loop.pid.sample_time_s, delay)
        ref = exact.amplitude(loop.system, 2)
        got = _disk1(runs[coupling, "linear"], scenario)
        for key in KEYS:
            assert_allclose(got[key], ref[key], rtol=1e-3, err_msg=f"{coupling} {key}")


def test_libcosim_runs_the_vendor_controller_as_the_masters_jacobi(runs, ssp_fmu_dir):
    """libcosim (Jacobi, every unit an FMU) on the exported package: stable, within 1 % of
    Gauss-Seidel, and the master's Jacobi run to round-off of the amplitudes."""
    scenario = _scenario(ssp_fmu_dir, "jacobi")
    engine = runs["libcosim", "linear"]
    t = engine.series.t_s
    assert np.all(np.isfinite(engine.series.channel("rotor.y_disk1")))
    assert np.abs(engine.series.channel("rotor.y_amb1")).max() < 0.5e-3  # no touchdown
    loop = linear_loop(scenario, load_model(scenario.model_path()))
    got = _amplitudes(t, engine.series, 200.0, loop.speed_ratio)
    gs, jac = _disk1(runs["gauss-seidel", "linear"], scenario), \
        _disk1(runs["jacobi", "linear"], scenario)
    for key in KEYS:
        assert got[key] == pytest.approx(gs[key], rel=0.01), key
        assert got[key] == pytest.approx(jac[key], rel=1e-6), key
