"""Cost of one macro step of the exported system in each engine, all FMU backend.

Run from the repository root::

    python benchmarks/bench_engines.py [stop_time_s] [repeats]

Exports the Fig. 9 case (``scenarios/fig9_unloaded.toml``, NMCM bearings) as an SSP
and runs it ``repeats`` times (default 3) for ``stop_time_s`` (default 0.5 s) at
h = 1e-4 s in each engine, the engines interleaved in every repeat:

* ``master GS``: the project's master, Gauss-Seidel (rotor -> controller -> AMBs), the
  FMUs through fmpy's ``FMU2Slave`` with one vectorised get/set per unit and step;
* ``master J``: the same master, Jacobi;
* ``libcosim``: libcosim's fixed-step (Jacobi) algorithm through libcosimpy, from the
  package (one worker thread on this machine);
* ``fmpy.ssp``: ``fmpy.ssp.simulate_ssp`` (Jacobi), which sets and gets every connector
  by its own FMI call.

Prints per engine the median wall time per macro step (us) over the steps alone
(without loading, instantiation and initialisation, which are printed separately),
and each engine's ratio to the master's Gauss-Seidel run.
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scenarios.cosim.ssp.fmpy_engine import run_fmpy_ssp  # noqa: E402
from scenarios.cosim.ssp.libcosim_engine import run_libcosim  # noqa: E402
from scenarios.runs.run import prepare, run_model  # noqa: E402
from scenarios.runs.scenario_file import load_scenario  # noqa: E402
from scenarios.runs.ssp_export import export_ssp  # noqa: E402

FIG9 = Path(__file__).resolve().parents[1] / "scenarios" / "fig9_unloaded.toml"
AMB_MODEL = "nmcm"


def main(stop_time_s: float = 0.5, repeats: int = 3) -> None:
    base = load_scenario(FIG9)

    def scenario(coupling: str):
        return dataclasses.replace(base, simulation=dataclasses.replace(
            base.simulation, stop_time_s=stop_time_s, coupling=coupling))

    model, system = prepare(base)
    per_step: dict[str, list[float]] = {}
    setup: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory(prefix="bench_engines_") as tmp:
        ssp = export_ssp(scenario("jacobi"), Path(tmp) / "fig9.ssp", AMB_MODEL)
        for _ in range(repeats):
            for coupling, label in (("gauss-seidel", "master GS"), ("jacobi", "master J")):
                t0 = time.perf_counter()
                result, _ = run_model(scenario(coupling), AMB_MODEL, "fmu", model, system)
                per_step.setdefault(label, []).append(result.macro_step_us)
                setup.setdefault(label, []).append(time.perf_counter() - t0
                                                   - result.wall_time_s)
                steps = result.steps
            for runner in (run_libcosim, run_fmpy_ssp):
                run = runner(ssp)
                per_step.setdefault(run.engine, []).append(run.macro_step_us)
                setup.setdefault(run.engine, []).append(run.wall_time_s - run.stepping_time_s)
    reference = statistics.median(per_step["master GS"])
    print(f"Fig. 9 ({AMB_MODEL}), {steps} steps of {base.simulation.step_s:g} s, {repeats} runs "
          "per engine, FMU backend")
    for label, values in per_step.items():
        median = statistics.median(values)
        print(f"{label:>10}: {median:7.0f} us per macro step (min {min(values):.0f}, max "
              f"{max(values):.0f}); {median / reference:4.2f} x master GS; set-up "
              f"{statistics.median(setup[label]):.2f} s")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(float(args[0]) if args else 0.5, int(args[1]) if len(args) > 1 else 3)
