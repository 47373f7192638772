"""Cost of one co-simulation macro step of the default scenario, per backend and AMB model.

Run from the repository root::

    python benchmarks/bench_cosim.py [stop_time_s] [repeats]

For each backend (``native``: the unit classes in process; ``fmu``: the three FMUs
through fmpy) and each AMB model, runs the default scenario (paper Fig. 10,
h = 1e-4 s) for ``stop_time_s`` (default 0.5 s) ``repeats`` times (default 3) and
prints the median wall time per macro step (us), the real-time factor against the
10 kHz controller rate (< 1 means faster than real time), and the FMU/native ratio
measured in the same run. Set-up (FMU extraction, instantiation) is not in the
figure; it is printed separately.
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scenarios.runs.run import prepare, run_model  # noqa: E402
from scenarios.runs.scenario_file import load_scenario  # noqa: E402


def main(stop_time_s: float = 0.5, repeats: int = 3) -> None:
    base = load_scenario()
    scenario = dataclasses.replace(
        base, simulation=dataclasses.replace(base.simulation, stop_time_s=stop_time_s))
    model, system = prepare(scenario)
    medians: dict[tuple[str, str], float] = {}
    for amb_model in ("nmcm", "linear"):
        for backend in ("native", "fmu"):
            per_step, setup = [], []
            for _ in range(repeats):
                t0 = time.perf_counter()
                result, _ = run_model(scenario, amb_model, backend, model, system)
                setup.append(time.perf_counter() - t0 - result.wall_time_s)
                per_step.append(result.macro_step_us)
            medians[(backend, amb_model)] = statistics.median(per_step)
            print(f"{backend:>6} {amb_model:>6}: {statistics.median(per_step):7.1f} us per macro "
                  f"step (min {min(per_step):.1f}, max {max(per_step):.1f}, {repeats} runs of "
                  f"{result.steps} steps); real-time factor "
                  f"{statistics.median(per_step) / (scenario.simulation.step_s * 1e6):.2f}; "
                  f"set-up and teardown {statistics.median(setup):.2f} s")
    for amb_model in ("nmcm", "linear"):
        ratio = medians[("fmu", amb_model)] / medians[("native", amb_model)]
        print(f"fmu/native ({amb_model}): {ratio:.2f}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(float(args[0]) if args else 0.5, int(args[1]) if len(args) > 1 else 3)
