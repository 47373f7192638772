"""The exported Fig. 9 system in two independent engines: fmpy.ssp and libcosim.

Both couple by Jacobi, so both must reproduce the project's master run with
``simulation.coupling = "jacobi"`` (same AMB model, NMCM): over 0.2 s at h = 2.5e-5 s the
disk-1 and AMB-journal displacements agree to 1e-9 of each channel's range (we find
them equal bit for bit). Each engine applies every parameter binding of the package
(read back from its instances). fmpy.ssp on its own starts every input at 0.0, which
changes the run from the first step (the runner's initial-output pass is needed).

Over a 1 s run the engines' disk-1 amplitudes at f_i and f_o, fitted over 0.5-1.0 s
with the project's harmonic fit, agree within 1 % with the master's Gauss-Seidel run:
true once a Jacobi master is stable and close to Gauss-Seidel (the units' interface
coupling of issue 10, item 1); with force-only coupling Jacobi saturates the current
and this test fails.

The engines' 1 s runs are made once, in a second process started fresh (alongside the
master runs, to keep the test time down), as a user's engine runs the FMUs: with their
ahead-of-time compiled kernels, numba never imported in that process (the master runs
them in this process with numba's kernels: the comparison is also one of the two). The
0.2 s comparison uses their first 8000 steps, which do not depend on the stop time
(the master's runs record every step here, as the engines do).
"""

from __future__ import annotations

import math
import multiprocessing
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.analysis.steady_state import fit_components
from scenarios.cosim.ssp.engine_runs import read_ssp_info
from scenarios.cosim.ssp.fmpy_engine import run_fmpy_ssp
from scenarios.cosim.ssp.libcosim_engine import run_libcosim
from scenarios.runs.run import prepare, run_model
from scenarios.runs.scenario_file import parse_scenario
from scenarios.runs.ssp_export import export_ssp
from scenarios.runs.units_setup import start_speeds

FIG9 = Path(__file__).resolve().parents[4] / "scenarios" / "fig9_unloaded.toml"
AMB_MODEL = "nmcm"
EQUAL_S, FIT_S, FIT_FROM_S = 0.2, 1.0, 0.5
#: max |engine - master| / range of the channel
EQUALITY = 1e-9
#: relative amplitude agreement with Gauss-Seidel
AMPLITUDE = 0.01


def _fig9(coupling: str, stop_s: float):
    data = tomllib.loads(FIG9.read_text())
    data["scenario"]["amb_models"] = [AMB_MODEL]
    data["simulation"].update(coupling=coupling, stop_time_s=stop_s,
                              output_interval_s=data["simulation"]["step_s"])
    return parse_scenario(data, FIG9)


@pytest.fixture(scope="module")
def runs(ssp_fmu_dir, tmp_path_factory):
    """The package, the master's Jacobi (0.2 s) and Gauss-Seidel (1 s) runs and both
    engines' 1 s runs."""
    jacobi = _fig9("jacobi", EQUAL_S)
    ssp = export_ssp(jacobi, tmp_path_factory.mktemp("engines") / "fig9.ssp", AMB_MODEL,
                     ssp_fmu_dir)
    model, system = prepare(jacobi)
    spawn = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(1, mp_context=spawn) as pool:
        fmpy_run = pool.submit(run_fmpy_ssp, str(ssp), FIT_S)
        libcosim_run = pool.submit(run_libcosim, str(ssp), FIT_S)
        numba_there = pool.submit(eval, "'numba' in __import__('sys').modules")
        found = {
            "ssp": ssp, "system": system, "model": model,
            "jacobi": run_model(jacobi, AMB_MODEL, "fmu", model, system,
                                fmu_dir=ssp_fmu_dir)[0],
            "gauss-seidel": run_model(_fig9("gauss-seidel", FIT_S), AMB_MODEL, "fmu", model,
                                      system, fmu_dir=ssp_fmu_dir)[0],
        }
        found["fmpy.ssp"] = fmpy_run.result()
        found["libcosim"] = libcosim_run.result()
        found["numba in the engines' process"] = numba_there.result()
    return found


def test_the_engines_ran_the_fmus_compiled_kernels(runs):
    assert runs["numba in the engines' process"] is False


def _compared_channels(system) -> list[str]:
    return ["rotor.x_disk1", "rotor.y_disk1", *(c for pair in system.journals for c in pair)]


@pytest.mark.parametrize("engine", ["libcosim", "fmpy.ssp"])
def test_engine_equals_the_masters_jacobi_run(runs, engine):
    master, run = runs["jacobi"], runs[engine]
    n = master.steps
    assert n == round(EQUAL_S / master.series.t_s[1]) and run.steps >= n
    assert_allclose(run.series.t_s[:n], master.series.t_s[1:], rtol=0, atol=1e-15)
    worst = {}
    for name in _compared_channels(runs["system"]):
        ref = master.series.channel(name)[1:]
        got = run.series.channel(name)[:n]
        scale = float(np.ptp(ref))
        assert scale > 0.0
        worst[name] = float(np.abs(got - ref).max() / scale)
        assert_allclose(got, ref, rtol=0, atol=EQUALITY * scale, err_msg=name)
    every = max(float(np.abs(run.series.channel(c)[:n] - master.series.channel(c)[1:]).max())
                for c in run.series.names if master.series.has(c))
    print(f"\n{engine} vs master Jacobi over {EQUAL_S} s: worst relative difference "
          f"{max(worst.values()):.3g} ({max(worst, key=worst.get)}); largest absolute "
          f"difference over every common channel {every:.3g}")


@pytest.mark.parametrize("engine", ["libcosim", "fmpy.ssp"])
def test_engine_applies_every_binding(runs, engine):
    bound = read_ssp_info(runs["ssp"]).parameters
    expected = {f"{c}.{name}": value for c, table in bound.items()
                for name, (_, value) in table.items()}
    assert runs[engine].parameters == expected
    assert runs[engine].parameters["amb1.model"] == AMB_MODEL


def test_fmpy_alone_starts_every_input_at_zero(runs):
    """Without the initial-output pass the rotor's first step sees omega = 0 (its angle
    stays 0) and no AMB law; with it, the angle after step 1 is omega_i h as in the
    master."""
    h = read_ssp_info(runs["ssp"]).step_s
    bare = run_fmpy_ssp(runs["ssp"], stop_time_s=3 * h, initial_outputs=False)
    omega_i, _ = start_speeds(_fig9("jacobi", EQUAL_S), runs["model"])
    assert bare.series.channel("rotor.angle_inner")[0] == 0.0
    assert runs["fmpy.ssp"].series.channel("rotor.angle_inner")[0] == pytest.approx(
        omega_i * h, rel=1e-12)
    assert runs["jacobi"].series.channel("rotor.angle_inner")[1] == pytest.approx(
        omega_i * h, rel=1e-12)


def _disk1_amplitudes(series, f_i: float, f_o: float) -> dict[str, float]:
    t = series.t_s
    window = t >= FIT_FROM_S - 1e-9
    found = {}
    for axis in "xy":
        fit = fit_components(t[window], series.channel(f"rotor.{axis}_disk1")[window], f_i, f_o)
        found[f"{axis} f_i"] = fit.amplitude("f_i")
        found[f"{axis} f_o"] = fit.amplitude("f_o")
    return found


@pytest.mark.parametrize("engine", ["libcosim", "fmpy.ssp"])
def test_engine_amplitudes_agree_with_gauss_seidel(runs, engine):
    omega_i, ratio = start_speeds(_fig9("jacobi", EQUAL_S), runs["model"])
    f_i, f_o = abs(omega_i) / (2 * math.pi), abs(ratio * omega_i) / (2 * math.pi)
    reference = _disk1_amplitudes(runs["gauss-seidel"].series, f_i, f_o)
    got = _disk1_amplitudes(runs[engine].series, f_i, f_o)
    print(f"\n{engine} disk 1 over {FIT_FROM_S}-{FIT_S} s, relative to Gauss-Seidel: "
          + ", ".join(f"{k} {got[k] / reference[k] - 1:+.2e}" for k in reference))
    for key, value in reference.items():
        assert got[key] == pytest.approx(value, rel=AMPLITUDE), key
