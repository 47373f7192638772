"""The results issue 3 asks for (paper Figs 9, 10, 12), from full default-scenario runs.

Native backend (the same units as the FMUs, see test_fmu_backend.py), the shipped
scenarios fig9_unloaded.toml and fig10_loaded.toml at their default settings
(h = 1e-4 s, 3 s, steady state judged over 0.3 s windows).
"""

import dataclasses

import pytest
from numpy.testing import assert_allclose

from scenarios.runs.run import prepare, run_model, summarise
from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE, load_scenario

COMBINATIONS = ("f_o-f_i", "f_o+f_i", "2f_i", "2f_o")


def _run(path, amb_model):
    scenario = load_scenario(path)
    model, system = prepare(scenario)
    result, stiffness = run_model(scenario, amb_model, "native", model, system)
    summary, _ = summarise(scenario, model, amb_model, "native", result, stiffness)
    return summary


@pytest.fixture(scope="module")
def runs():
    unloaded = DEFAULT_SCENARIO_FILE.with_name("fig9_unloaded.toml")
    return {(load, m): _run(path, m) for load, path in ((0, unloaded), (200, DEFAULT_SCENARIO_FILE))
            for m in ("nmcm", "linear")}


def _peaks(summary, axis="y"):
    return {p["label"]: p["amplitude_m"] for p in summary["analysis"]["disk1_peaks"][axis]}


@pytest.mark.parametrize("key", [(0, "nmcm"), (0, "linear"), (200, "nmcm"), (200, "linear")])
def test_every_default_run_is_stable_and_settles(runs, key):
    s = runs[key]
    assert s["verdict"]["status"] == "stable"
    assert s["analysis"]["steady_state"]["settled"] is True


def test_fig10_nmcm_shows_combination_components(runs):
    """F_L = 200 N: at least two of f_o-f_i, f_o+f_i, 2f_i, 2f_o above 0.5 % of f_i (NMCM)."""
    for axis in ("x", "y"):
        p = _peaks(runs[(200, "nmcm")], axis)
        above = [c for c in COMBINATIONS if p[c] > 0.005 * p["f_i"]]
        assert len(above) >= 2


def test_fig10_linear_model_has_no_combination_components(runs):
    """F_L = 200 N, linear law: every combination component below 0.05 % of f_i."""
    for axis in ("x", "y"):
        p = _peaks(runs[(200, "linear")], axis)
        ratios = {c: a / p["f_i"] for c, a in p.items() if c not in ("f_i", "f_o")}
        assert max(ratios.values()) < 5e-4


def test_fig9_unloaded_spectra_are_dominated_by_f_i_and_f_o(runs):
    """F_L = 0: no even-order component (symmetry) above 0.05 % of f_i in either model.

    What we find besides: the NMCM's cubic terms leave odd third-order components
    (2f_o-f_i about 1.2 %, 2f_i-f_o about 0.5 % of f_i); the linear law none.
    """
    for model in ("nmcm", "linear"):
        p = _peaks(runs[(0, model)])
        for c in COMBINATIONS:
            assert p[c] < 5e-4 * p["f_i"]
    lin = _peaks(runs[(0, "linear")])
    assert max(a / lin["f_i"] for c, a in lin.items() if c not in ("f_i", "f_o")) < 5e-4


def test_fig9_models_differ_by_the_nmcm_current_stiffness(runs, reference_model):
    """F_L = 0: the two models' f_i and f_o amplitudes at disk 1, compared.

    The issue expects agreement within 5 %. What we find: the NMCM's centre current
    stiffness is 9.4 % above Eq. 4 (fringing), the 30 Hz closed-loop mode sits next to
    f_i = 31.8 Hz, and the amplitudes differ by about -16 % (f_i) and +9 % (f_o). This
    test asserts that finding; the next one checks that the difference is the centre
    gains and not the nonlinearity.
    """
    nmcm = runs[(0, "nmcm")]["analysis"]["probes"]["disk1"]
    lin = runs[(0, "linear")]["analysis"]["probes"]["disk1"]
    assert_allclose(nmcm["y_fi_m"] / lin["y_fi_m"], 0.84, atol=0.03)
    assert_allclose(nmcm["y_fo_m"] / lin["y_fo_m"], 1.09, atol=0.03)


def test_fig9_nmcm_agrees_with_its_own_linearisation(runs, reference_model):
    """F_L = 0: the NMCM run within 5 % of the frequency-domain steady state of the loop
    linearised with the NMCM's own k_i, k_s at the centre (same digital PID)."""
    from amb_nmcm.force_law import linearize, make_force_law
    from controller.closed_loop import unbalance_response

    k_i, k_s = linearize(make_force_law(reference_model.amb, "nmcm"))
    loop = dataclasses.replace(reference_model.conventional_loop(), current_stiffness_n_a=k_i,
                               displacement_stiffness_n_m=k_s)
    ref = unbalance_response(loop, 200.0, 1e-4).amplitude(loop.system, 2)
    got = runs[(0, "nmcm")]["analysis"]["probes"]["disk1"]
    for key in ("x_fi", "y_fi", "x_fo", "y_fo"):
        assert_allclose(got[f"{key}_m"], ref[key], rtol=0.05)


def test_fig12_nmcm_current_peaks_nearer_the_limit(runs):
    """F_L = 200 N: max |i_y| of AMB 1 is larger with the NMCM than with the linear law.

    Sign: i_y > 0 raises the +y (upper) pair's current; the downward load makes the
    AMB 1 vertical current positive here, the paper plots it towards -3 A.
    """
    nmcm = runs[(200, "nmcm")]["analysis"]["current_max_fit_a"]["amb1_y"]
    lin = runs[(200, "linear")]["analysis"]["current_max_fit_a"]["amb1_y"]
    assert lin < nmcm < 3.0
