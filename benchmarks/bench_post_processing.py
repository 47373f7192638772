"""Post-processing of a long record: before (one in-memory CSV, every sample drawn) and
after (timeseries.npz + a streamed, row-capped CSV, decimated figures), same run.

Run from the repository root::

    python benchmarks/bench_post_processing.py [record_s] [repeats] [--after-only]

The record is synthetic and the size of a run of ``record_s`` simulated seconds
(default 135 s) at the default scenario's output interval (1e-4 s, 10 kHz) with the
channels the default system records (59 + t: 480 bytes a row, 4.8 MB per simulated
second; 135 s = 1.35 million rows, 648 MB): each rotor channel is a steady response at
f_i and f_o (the paper's Fig. 10 speeds), so the analysis finds it settled and fits over
the whole record, as after a long run. Each measurement runs in a fresh process
(``spawn``) that builds the record, then times:

* ``analysis``: the summary's analysis (:func:`scenarios.runs.run.add_analysis`, the
  same before and after);
* ``timeseries``: before, the former ``TimeSeries.write_csv`` (every row as one list of
  Python floats, written at once); after,
  :func:`scenarios.runs.post_processing.write_timeseries`;
* ``figures``: before, every figure with every sample (``max_points=None``); after,
  :func:`scenarios.analysis.run_figures.write_run_figures` (decimated);

and the peak resident memory of the process above the record's (``ru_maxrss``). Prints
medians over ``repeats`` (default 3 after; the before variant runs once, it takes
minutes), then the ratio.
"""

from __future__ import annotations

import csv
import math
import multiprocessing
import queue
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _record(record_s: float):
    """A TimeSeries of the default system's channels, ``record_s`` long at 10 kHz."""
    from scenarios.cosim.master.recorder import TimeSeries
    from scenarios.runs.run import prepare, run_model
    from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE, load_scenario
    from scenarios.sweeps.point import scenario_with

    scenario = scenario_with(load_scenario(DEFAULT_SCENARIO_FILE),
                             {"simulation.stop_time_s": 2e-3})
    model, system = prepare(scenario)
    short, _ = run_model(scenario, "nmcm", "native", model, system)
    names, units = short.series.names, short.series.units
    n = int(round(record_s / 1e-4)) + 1
    t = np.arange(n) * 1e-4
    fi, fo = 200.0 / (2 * math.pi), 240.0 / (2 * math.pi)
    values = np.empty((n, len(names)))
    for k, name in enumerate(names):
        scale = 1e-5 if name.startswith("rotor.") else 1.0
        values[:, k] = scale * (0.3 + np.cos(2 * math.pi * fi * t + k)
                                + 0.5 * np.cos(2 * math.pi * fo * t))
    return scenario, model, TimeSeries(t, names, values, units)


def _csv_before(series, path: Path) -> None:
    """The former writer: the whole record as one list of Python float lists."""
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["t (s)"] + [f"{n} ({u})" for n, u in zip(series.names, series.units,
                                                                  strict=True)])
        writer.writerows(np.column_stack([series.t_s, series.values]).tolist())


def _figures_before(series, analysis, out: Path, curves, clearance_m: float) -> None:
    """Every figure of write_run_figures with every sample."""
    from scenarios.analysis import run_figures as rf

    steady = analysis.steady
    disk1 = analysis.fits["rotor.x_disk1"], analysis.fits["rotor.y_disk1"]
    rf.plot_time_history(series, "disk1", out / "a.png", steady, max_points=None)
    rf.plot_orbits(series, out / "b.png", steady.fit_start_s, clearance_m, max_points=None)
    rf.plot_spectrum(series, "disk1", out / "c.png", disk1, analysis.f_inner_hz,
                     analysis.f_outer_hz, steady.fit_start_s, max_points=None)
    rf.plot_current(series, out / "d.png", "controller.i_y_amb1", 3.0, max_points=None)
    rf.plot_force_current(series, out / "e.png", curves, fit_start_s=steady.fit_start_s,
                          max_points=None)


def _measure(variant: str, record_s: float, answer) -> None:
    """In a fresh process: build the record, time the three steps, report the memory."""
    sys.path.insert(0, str(ROOT))
    from amb_nmcm.capacity import bearing_capacity_curves
    from scenarios.analysis.run_figures import write_run_figures
    from scenarios.cosim.master.records import MasterResult, Verdict
    from scenarios.runs.post_processing import write_timeseries
    from scenarios.runs.run import add_analysis

    scenario, model, series = _record(record_s)
    curves = bearing_capacity_curves(model.amb)
    clearance = scenario.simulation.touchdown_clearance_ratio * model.amb.air_gap_m
    result = MasterResult(series, Verdict("interrupted"), 4 * series.t_s.size, 1.0)
    base_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    times = {}
    with tempfile.TemporaryDirectory(prefix="msds_bench_post_") as tmp:
        out = Path(tmp)
        t0 = time.perf_counter()
        analysis = add_analysis({}, scenario, model, result)
        times["analysis"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        if variant == "before":
            _csv_before(series, out / "timeseries.csv")
        else:
            write_timeseries(series, out)
        times["timeseries"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        if variant == "before":
            _figures_before(series, analysis, out, curves, clearance)
        else:
            write_run_figures(series, analysis, out, capacity_curves=curves,
                              clearance_m=clearance, current_limit_a=3.0)
        times["figures"] = time.perf_counter() - t0
        sizes = {p.name: p.stat().st_size for p in out.iterdir() if "timeseries" in p.name}
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    answer.put((times, (peak_kb - base_kb) / 1024, series.values.nbytes / 2**20, sizes))


def _once(variant: str, record_s: float):
    context = multiprocessing.get_context("spawn")
    answer = context.Queue()
    process = context.Process(target=_measure, args=(variant, record_s, answer))
    process.start()
    while True:  # the answer, or the child's end without one (its traceback is printed)
        try:
            got = answer.get(timeout=1.0)
            break
        except queue.Empty:
            if not process.is_alive():
                raise RuntimeError(f"the {variant} measurement ended without an answer "
                                   f"(exit {process.exitcode})") from None
    process.join()
    return got


def main(record_s: float = 135.0, repeats: int = 3, before: bool = True) -> None:
    variants = {"before": 1 if before else 0, "after": repeats}
    medians = {}
    for variant, count in variants.items():
        runs = [_once(variant, record_s) for _ in range(count)]
        if not runs:
            continue
        steps = {k: statistics.median(r[0][k] for r in runs) for k in runs[0][0]}
        total = statistics.median(sum(r[0].values()) for r in runs)
        memory = statistics.median(r[1] for r in runs)
        medians[variant] = total
        files = ", ".join(f"{k} {v / 2**20:.0f} MiB" for k, v in sorted(runs[0][3].items()))
        print(f"{variant:>6} ({count} run{'s' * (count > 1)}, record {record_s:g} s = "
              f"{runs[0][2]:.0f} MiB): total {total:.1f} s (analysis "
              f"{steps['analysis']:.1f} s, timeseries {steps['timeseries']:.1f} s, figures "
              f"{steps['figures']:.1f} s); peak memory above the record {memory:.0f} MiB; "
              f"{files}", flush=True)
    if len(medians) == 2:
        print(f"before/after: {medians['before'] / medians['after']:.1f}x")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(float(args[0]) if args else 135.0, int(args[1]) if len(args) > 1 else 3,
         "--after-only" not in sys.argv)
