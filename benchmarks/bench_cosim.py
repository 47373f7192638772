"""Cost of one co-simulation macro step, per path, AMB model and for a run-up.

Run from the repository root::

    python benchmarks/bench_cosim.py [stop_time_s] [repeats]

Everything is measured in this one run, so the ratios hold on any machine (machines
here differ up to 5x in speed). On the default scenario (paper Fig. 10, h = 2.5e-5 s),
for ``stop_time_s`` (default 0.5 s), ``repeats`` times (default 3), medians:

* ``reference native``: the units' Python reference code (``compiled = false`` on every
  unit: numpy's explicit Newmark operator, the force laws and the PIDs called from
  Python, the arithmetic of the project before its kernels were compiled), stepped by
  the master unit by unit;
* ``compiled native``: the compiled kernels in the master's compiled loop
  (:mod:`scenarios.cosim.master.native_loop`);
* ``reference FMU`` / ``compiled FMU``: the same units as FMUs through fmpy;
* ``idle FMUs``: FMUs with the units' variables and a step that does nothing
  (``benchmarks/idle_fmus.py``, built here): the FMI boundary alone (fmpy's calls, the
  shim, pythonfmu, the slave wrapper) plus the master's own work.

Each path runs 0.01 s untimed first (loading the kernels, warming the caches). Prints
µs per macro step (medians, then the fastest run of each path: on a shared machine the
least disturbed), the real-time factor at the scenario's step (< 1: faster than real time),
the compiled/reference ratios, and the share of the compiled FMU step that is the
boundary. Then a run-up (omega_i 200 -> 400 rad/s over the run: the operator is
refactorised inside the compiled step whenever a speed leaves the tolerance) and the
same at constant speed, timed step by step (a no-op observer: the master then runs its
compiled loop one step per call, as in a real-time run): median, 99th and 99.9th
percentile, maximum, and how many steps took more than 3x the median; what the
constant-speed run also shows is the machine's, not the refactorisation's. ROSS, if
installed, is not used: its Newmark is not timed here (install ``ross-rotordynamics``
and see ``bench_newmark.py``).
"""

from __future__ import annotations

import dataclasses
import gc
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from idle_fmus import build_idle_fmus  # noqa: E402

from scenarios.cosim.master.co_simulation import CoSimulation  # noqa: E402
from scenarios.cosim.system.description import unit_spec  # noqa: E402
from scenarios.runs.run import master_settings, prepare, run_model  # noqa: E402
from scenarios.runs.scenario_file import load_scenario  # noqa: E402
from scenarios.runs.units_setup import (  # noqa: E402
    build_needed_fmus,
    close_all,
    open_units,
    operation_signals,
)

UNITS = (("rotor", "DualRotor", "rotor"), ("controller", "Controller", "controller"),
         ("amb1", "AMB", "amb"), ("amb2", "AMB", "amb"), ("amb3", "AMB", "amb"))
PATHS = ("reference native", "compiled native", "reference FMU", "compiled FMU", "idle FMUs")


def _units(fmus: dict[str, str] | None = None, compiled: bool = True) -> dict:
    """Unit replacements: the same five units, other FMUs or the reference code."""
    units = {}
    for name, fmu, role in UNITS:
        table = {"fmu": (fmus or {}).get(fmu, fmu), "role": role,
                 "parameters": {} if compiled else {"compiled": False}}
        if name == "rotor":
            table["parameters"]["amb_coupling"] = "jacobian"  # the shipped system's
        units[name] = unit_spec(name, table, f"bench units.{name}", ROOT)
    return units


def _scenario(base, stop_time_s: float, units: dict | None = None, **operation):
    return dataclasses.replace(
        base, simulation=dataclasses.replace(base.simulation, stop_time_s=stop_time_s),
        operation=dataclasses.replace(base.operation, **operation),
        units=units if units is not None else base.units)


def _per_step(scenario, amb_model: str, backend: str) -> float:
    model, system = prepare(scenario)
    result, _ = run_model(scenario, amb_model, backend, model, system)
    if result.verdict.status != "stable":
        raise RuntimeError(f"{amb_model}/{backend}: verdict {result.verdict.status}")
    return result.macro_step_us


class _StepClock:
    """Wall time of every macro step (ns), from before_step to after_step."""

    def __init__(self, n: int) -> None:
        self.ns = np.zeros(n + 1, dtype=np.int64)
        self._start = 0

    def before_step(self, k: int) -> None:
        self._start = time.perf_counter_ns()

    def after_step(self, k: int) -> None:
        self.ns[k] = time.perf_counter_ns() - self._start


def _run_up_steps(scenario, amb_model: str, backend: str) -> tuple[np.ndarray, int]:
    model, system = prepare(scenario)
    handles = open_units(system, scenario, model, amb_model, backend)
    clock = _StepClock(scenario.simulation.n_steps)
    gc.disable()
    try:
        cosim = CoSimulation(system, handles, operation_signals(scenario, model),
                             master_settings(scenario, model))
        result = cosim.run(observer=clock)
        factorisations = -1
        rotor = handles["rotor"]
        if hasattr(rotor, "unit") and rotor.unit.stepper is not None:
            factorisations = rotor.unit.stepper.factorisation_count
    finally:
        gc.enable()
        close_all(handles)
    if result.verdict.status != "stable":
        raise RuntimeError(f"run-up {amb_model}/{backend}: verdict {result.verdict.status}")
    return clock.ns[1:result.steps + 1] / 1e3, factorisations


def main(stop_time_s: float = 0.5, repeats: int = 3) -> None:
    base = load_scenario()
    build_needed_fmus(prepare(base)[1], "fmu")
    with tempfile.TemporaryDirectory(prefix="msds_idle_") as tmp:
        start = time.perf_counter()
        idle = build_idle_fmus(Path(tmp))
        print(f"idle FMUs built in {time.perf_counter() - start:.1f} s")
        idle_units = _units({"DualRotor": str(idle["IdleDualRotor"]),
                             "AMB": str(idle["IdleAMB"]),
                             "Controller": str(idle["IdleController"])})
        paths = {"reference native": (_units(compiled=False), "native"),
                 "compiled native": (None, "native"),
                 "reference FMU": (_units(compiled=False), "fmu"),
                 "compiled FMU": (None, "fmu"), "idle FMUs": (idle_units, "fmu")}
        h_us = base.simulation.step_s * 1e6
        table: dict[tuple[str, str], float] = {}
        least: dict[tuple[str, str], float] = {}
        for amb_model in ("nmcm", "linear"):
            for path in PATHS:
                units, backend = paths[path]
                _per_step(_scenario(base, 0.01, units), amb_model, backend)  # warm-up
                sc = _scenario(base, stop_time_s, units)
                samples = [_per_step(sc, amb_model, backend) for _ in range(repeats)]
                table[(path, amb_model)] = statistics.median(samples)
                least[(path, amb_model)] = min(samples)
        print(f"\nµs per macro step (h = {h_us:.0f} µs), medians of {repeats} runs of "
              f"{stop_time_s} s; real-time factor in brackets")
        print(f"{'path':<18}{'NMCM':>18}{'linear':>18}")
        for path in PATHS:
            cells = "".join(f"{table[(path, m)]:9.1f} ({table[(path, m)] / h_us:5.2f})"
                            for m in ("nmcm", "linear"))
            print(f"{path:<18}{cells}")
        print("fastest of the runs (on a shared machine the least disturbed): " + "; ".join(
            f"{path} {least[(path, 'nmcm')]:.1f} / {least[(path, 'linear')]:.1f}"
            for path in PATHS))
        for amb_model in ("nmcm", "linear"):
            t = {p: table[(p, amb_model)] for p in PATHS}
            native = t["reference native"] / t["compiled native"]
            fmu = t["reference FMU"] / t["compiled FMU"]
            print(f"{amb_model}: reference/compiled native {native:.1f}x, FMU {fmu:.1f}x; "
                  "idle FMUs = "
                  f"{100 * t['idle FMUs'] / t['compiled FMU']:.0f} % of the compiled FMU step")

    print(f"\nper step (µs), NMCM, each step timed (1-step blocks): the run-up omega_i 200 -> "
          f"400 rad/s over {stop_time_s} s, and constant speed for comparison (the same "
          "timing, no refactorisation)")
    ramp = dict(omega_inner_rad_s=200.0, run_up_to_rad_s=400.0, run_up_start_s=0.0,
                run_up_time_s=stop_time_s)
    for label, units, backend in (("compiled native", None, "native"),
                                  ("compiled FMU", None, "fmu")):
        for case, operation in (("run-up", ramp), ("constant", {})):
            _run_up_steps(_scenario(base, 0.01, units, **operation), "nmcm", backend)  # warm
            steps, factorisations = _run_up_steps(
                _scenario(base, stop_time_s, units, **operation), "nmcm", backend)
            med = float(np.median(steps))
            p99, p999 = np.percentile(steps, [99.0, 99.9])
            slow = int(np.sum(steps > 3.0 * med))
            print(f"{label + ', ' + case:<26}median {med:7.1f}  p99 {p99:7.1f}  p99.9 "
                  f"{p999:7.1f}  max {steps.max():8.1f} ({steps.max() / med:.1f}x median); "
                  f"steps > 3x median: {slow} of {steps.size}"
                  + (f"; factorisations {factorisations}" if factorisations >= 0 else ""))

if __name__ == "__main__":
    args = sys.argv[1:]
    main(float(args[0]) if args else 0.5, int(args[1]) if len(args) > 1 else 3)
