"""Real-time pacing (:mod:`scenarios.cosim.realtime.pacer`): every step computed and counted.

No speed is asserted (that belongs in the benchmarks): only what holds on any machine.
A paced run cannot be faster than the wall clock; a step that takes longer than h is
late; nothing is dropped or repeated; the report's numbers are those of the records.
"""

from __future__ import annotations

import gc
import time

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.cosim.realtime.latency import percentiles_us
from scenarios.cosim.realtime.pacer import (
    QUANTILES,
    RealTimePacer,
    RealTimeReport,
    RealTimeSettings,
    paused_gc,
)
from scenarios.runs.run import prepare, run_model, simulate
from tests.scenarios.scenario_builders import scenario_from


def _paced(n: int, step_s: float, work_s: float = 0.0, setup_steps: int = 0,
           setup_work_s: float = 0.0) -> tuple[RealTimePacer, list[int]]:
    pacer = RealTimePacer(RealTimeSettings(step_s, setup_steps=setup_steps), n)
    done = []
    for k in range(1, n + 1):
        pacer.before_step(k)
        if k <= setup_steps and setup_work_s:
            time.sleep(setup_work_s)
        elif work_s:
            time.sleep(work_s)
        done.append(k)
        pacer.after_step(k)
    return pacer, done


def test_a_paced_loop_keeps_to_absolute_deadlines():
    n, h = 40, 2e-3
    t0 = time.perf_counter()
    pacer, done = _paced(n, h)
    wall = time.perf_counter() - t0
    assert done == list(range(1, n + 1))
    report = pacer.report()
    assert report.steps == n and report.step_s == h
    assert wall >= (n - 1) * h  # released no earlier than T0 + (k - 1) h
    assert report.wall_time_s >= (n - 1) * h
    late = pacer.lateness_ns
    assert report.misses == int(np.count_nonzero(late > 0))
    assert report.miss_percent == pytest.approx(100.0 * report.misses / n)
    assert report.lateness_us["median"] == pytest.approx(np.median(late) / 1e3)
    assert report.computation_us["max"] == pytest.approx(pacer.computation_ns.max() / 1e3)
    # lateness = end - (T0 + k h) and computation = end - start >= 0, both per step
    assert (pacer.computation_ns >= 0).all()
    assert report.real_time_factor == pytest.approx(n * h / report.wall_time_s)


def test_a_machine_too_slow_runs_every_step_and_says_so_in_one_line():
    n, h = 12, 1e-3
    pacer, done = _paced(n, h, work_s=3e-3)  # each step takes > 3 h
    report = pacer.report()
    assert done == list(range(1, n + 1)) and report.steps == n
    assert report.misses == n and report.miss_percent == 100.0
    assert (pacer.computation_ns >= 3e6).all()
    # behind by at least k (3 h - h) after step k: lateness grows, never reset
    assert (pacer.lateness_ns >= np.arange(1, n + 1) * 2e6).all()
    assert report.too_slow and report.real_time_factor < 1 / 2.9
    line = report.slow_line()
    assert line is not None and "\n" not in line
    assert line.startswith("real time NOT kept: this machine is too slow for h = 1000 us, "
                           f"achieved {report.real_time_factor:.3f} x real time")
    assert "every step was computed" in line
    summary = report.summary_line()
    assert f"{n} steps of 1000 us, {n} late (100.00 %)" in summary


def test_a_set_up_step_runs_before_the_pacing_and_is_reported_apart():
    n, h = 30, 2e-3
    pacer, done = _paced(n, h, setup_steps=1, setup_work_s=50e-3)  # a slow first step
    report = pacer.report()
    assert done == list(range(1, n + 1))
    assert report.steps == n - 1  # the paced ones
    assert len(report.setup_us) == 1 and report.setup_us[0] >= 50e3
    # the slow first step makes no later step late: T0 is where it ended
    assert report.lateness_us["median"] < 0
    assert report.misses == int(np.count_nonzero(pacer.lateness_ns[1:] > 0))
    assert report.wall_time_s >= (n - 2) * h
    assert "set-up step" in report.summary_line()


def test_the_report_is_json_ready_and_round_trips():
    pacer, _ = _paced(5, 1e-3)
    report = pacer.report()
    data = report.to_dict()
    assert set(data["computation_us"]) == set(data["lateness_us"]) == set(QUANTILES)
    assert RealTimeReport(**data) == report
    assert not report.too_slow or report.slow_line()


def test_percentiles_are_numpys_in_microseconds():
    values = np.arange(1, 1001, dtype=np.int64) * 1000  # 1 ... 1000 µs
    found = percentiles_us(values, QUANTILES)
    assert_allclose([found[q] for q in QUANTILES],
                    np.quantile(values, list(QUANTILES.values())) / 1e3, rtol=1e-15)
    assert found["max"] == 1000.0 and found["median"] == 500.5
    assert percentiles_us(values[:0], QUANTILES) == dict.fromkeys(QUANTILES)


def test_settings_refuse_nonsense():
    with pytest.raises(ValueError, match="step_s must be a finite number > 0"):
        RealTimeSettings(0.0)
    with pytest.raises(ValueError, match="spin_s must be a finite number >= 0"):
        RealTimeSettings(1e-4, spin_s=-1.0)
    with pytest.raises(ValueError, match="setup_steps must be an integer >= 0"):
        RealTimeSettings(1e-4, setup_steps=-1)


def test_paused_gc_restores_the_collector():
    assert gc.isenabled()
    with paused_gc():
        assert not gc.isenabled()
    assert gc.isenabled()


def test_a_paced_co_simulation_is_the_unpaced_one_with_a_report():
    scenario = scenario_from(stop_time_s=0.01)
    model, system = prepare(scenario)
    paced = simulate(scenario, "linear", "native", model, system,
                     realtime=RealTimeSettings(scenario.simulation.step_s))
    free, _ = run_model(scenario, "linear", "native", model, system)
    assert paced.result.series.values.tobytes() == free.series.values.tobytes()
    report, h = paced.realtime, scenario.simulation.step_s
    assert paced.result.steps == 400
    assert report is not None and report.steps == 399 and len(report.setup_us) == 1
    assert paced.pacer is not None and paced.pacer.computation_ns.shape == (400,)
    assert (paced.pacer.computation_ns > 0).all()
    assert report.wall_time_s >= 398 * h
