"""The fem-map AMB law in a co-simulation: the generic loop runs it, near the NMCM."""

import numpy as np

from scenarios.cosim.master.co_simulation import CoSimulation
from scenarios.cosim.master.native_loop import NativeLoop
from scenarios.runs.run import master_settings, prepare
from scenarios.runs.units_setup import close_all, open_units, operation_signals
from tests.scenarios.scenario_builders import scenario_from


def _run(scenario, amb_model):
    model, system = prepare(scenario)
    handles = open_units(system, scenario, model, amb_model, "native")
    try:
        cosim = CoSimulation(system, handles, operation_signals(scenario, model),
                             master_settings(scenario, model))
        result = cosim.run()
        assert (NativeLoop.build(cosim) is None) == (amb_model == "fem-map")
    finally:
        close_all(handles)
    return result


def test_fig10_runs_with_the_fem_map_and_sits_near_the_nmcm():
    """200 N on disk 1, 0.3 s: both stable; the journals' static sag differs by the
    laws' k_s and k_i (FEM vs NMCM a few to 15 %), the amplitude by less than 20 %."""
    load = {"force_n": 200.0, "ramp_time_s": 0.1}
    runs = {m: _run(scenario_from(amb_models=[m], stop_time_s=0.3, load=load), m)
            for m in ("fem-map", "nmcm")}
    assert {r.verdict.status for r in runs.values()} == {"stable"}
    col = runs["nmcm"].series.names.index("amb1.fy")
    late = runs["nmcm"].series.t_s > 0.2
    means = {m: float(np.mean(r.series.values[late, col])) for m, r in runs.items()}
    print(f"\nAMB 1 mean fy over 0.2-0.3 s: {means}")
    # the bearings carry the same static load, whichever law
    np.testing.assert_allclose(means["fem-map"], means["nmcm"], rtol=0.05)
