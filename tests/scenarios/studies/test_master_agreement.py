"""Under Jacobi the units give the Gauss-Seidel answer (issue 10's targets, short runs).

The full 3 s runs of Figs 9 and 10 are in the notes (``msds masters``); here 0.6 s of
each case, both AMB models: the disk-1 amplitudes fitted over the last analysis window
agree within 1 % (they agree far closer: the rotor trajectories within 1e-3 of their
range), and the verdicts are ``stable``.
"""

import dataclasses

import pytest

from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE, load_scenario
from scenarios.studies.master_agreement import compare_masters


@pytest.mark.parametrize("case", ["fig9_unloaded.toml", "fig10_loaded.toml"])
@pytest.mark.parametrize("amb_model", ["nmcm", "linear"])
def test_jacobi_gives_the_gauss_seidel_amplitudes(case, amb_model):
    scenario = load_scenario(DEFAULT_SCENARIO_FILE.with_name(case))
    scenario = dataclasses.replace(
        scenario, simulation=dataclasses.replace(scenario.simulation, stop_time_s=0.6),
        analysis=dataclasses.replace(scenario.analysis, window_s=0.15))
    gauss_seidel, jacobi = compare_masters(scenario, amb_model)
    assert gauss_seidel.verdict == jacobi.verdict == "stable"
    assert set(jacobi.deviation) == {"x_fi_m", "x_fo_m", "y_fi_m", "y_fo_m"}
    assert max(abs(d) for d in jacobi.deviation.values()) < 0.01
    assert jacobi.max_rotor_difference < 1e-3
