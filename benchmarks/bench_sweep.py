"""Sweep throughput: points per minute on this machine's cores, for both backends.

Run from the repository root::

    python benchmarks/bench_sweep.py [n_points] [stop_time_s]

Runs ``n_points`` (default 8) load points of the default scenario (NMCM, runs of
``stop_time_s``, default 1.0 s, h = 1e-4 s) through the sweep engine on local worker
processes, once per backend (native units, FMUs), into fresh temporary folders, and
prints the wall time, the points per minute, the mean task time and the native/FMU
ratio measured in the same run.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE  # noqa: E402
from scenarios.studies.paper_tasks import paper_task  # noqa: E402
from scenarios.sweeps.engine import PointSpec, run_points  # noqa: E402
from scenarios.sweeps.point import point_key, point_payload  # noqa: E402


def main(n_points: int = 8, stop_time_s: float = 1.0) -> None:
    workers = os.cpu_count() or 1
    rates = {}
    for backend in ("native", "fmu"):
        points = []
        for k in range(n_points):
            overrides = {"load.force_n": 25.0 * k, "simulation.stop_time_s": stop_time_s}
            payload = point_payload(DEFAULT_SCENARIO_FILE, overrides, "nmcm", backend)
            payload["kind"] = "point"
            points.append(PointSpec(point_key(overrides, "nmcm"), payload))
        with tempfile.TemporaryDirectory(prefix="msds_bench_sweep_") as tmp:
            t0 = time.perf_counter()
            outcome = run_points(points, paper_task, Path(tmp), workers=workers, progress=False)
            wall = time.perf_counter() - t0
        tasks = [r["result"]["wall_time_s"] for r in outcome.records.values()
                 if r["status"] == "ok"]
        rates[backend] = 60.0 * len(tasks) / wall
        print(f"{backend:>6}: {len(tasks)}/{n_points} points in {wall:.1f} s on {workers} "
              f"workers = {rates[backend]:.1f} points/min; median task "
              f"{statistics.median(tasks):.2f} s ({stop_time_s:g} s simulated)")
    print(f"native/fmu throughput ratio: {rates['native'] / rates['fmu']:.2f}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[0]) if args else 8, float(args[1]) if len(args) > 1 else 1.0)
