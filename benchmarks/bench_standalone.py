"""Cost of the standalone FMUs against the pythonfmu FMUs and the units' kernels alone.

    python benchmarks/bench_standalone.py [STEPS] [REPEATS]

Fig. 9 (NMCM, unloaded) at h = 2.5e-5 s, STEPS macro steps (default 5000), the whole
system (rotor, three AMBs, controller), Gauss-Seidel. In one run, alternating, REPEATS
times (default 5):

* the project's C host (``tests/fmus/c_host``, no Python) on the standalone and on the
  pythonfmu FMUs: the median per macro step, timed by the host around each step;
* fmpy's master (the project's) on both sets;
* the units' kernels alone: the five units' entry kernels called in one compiled loop
  on their own arrays, inputs held (no FMI, no exchange, no supervision); and the native
  backend, which runs the system on the same kernels in one compiled loop with the
  exchange, the supervision and the recording;
* a fresh host process's time to instantiate the five units (ms from its start);
* a paced run of the standalone system in the C host at the scenario's step: deadline
  misses and lateness percentiles (p50/p99/p99.9/max), as ``msds run --realtime``;
* with wine and mingw-w64: the win64 host on the win64 binaries.

Prints medians over the repeats and the ratios; asserts nothing (figures, not tests).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fmus.build import build_fmus  # noqa: E402
from fmus.standalone.build import build_standalone_fmus  # noqa: E402
from scenarios.runs.run import prepare, run_model  # noqa: E402
from scenarios.runs.scenario_file import parse_scenario  # noqa: E402
from tests.fmus.c_host.hosts import HostUnavailableError, make_host, parse_report  # noqa: E402
from tests.fmus.test_c_host import write_plan  # noqa: E402

FIG9 = ROOT / "scenarios" / "fig9_unloaded.toml"


def _scenario(steps: int):
    data = tomllib.loads(FIG9.read_text())
    h = data["simulation"]["step_s"]
    data["scenario"]["amb_models"] = ["nmcm"]
    data["simulation"].update(stop_time_s=steps * h, output_interval_s=h)
    return parse_scenario(data, FIG9)


def _with(plan: Path, extra: list[str], name: str) -> Path:
    out = plan.with_name(name)
    out.write_text(plan.read_text() + "".join(f"{line}\n" for line in extra))
    return out


def _kernels_alone_us(steps: int) -> float:
    """us per step of the units' entry kernels alone (see the module doc)."""
    import time

    from numba import njit

    from amb_nmcm.circuit_tangent import bearing_outputs
    from fmus.amb_unit import AMBUnit
    from fmus.controller_unit import ControllerUnit
    from fmus.controller_unit_kernel import controller_unit_step
    from fmus.dual_rotor_unit import DualRotorUnit
    from fmus.rotor_unit_kernel import rotor_unit_step

    h = 2.5e-5
    rotor = DualRotorUnit()
    for name, value in (("omega_inner", 200.0), ("omega_outer", 240.0),
                        ("dfx_dx_amb1", 1e5), ("i_limit", 3.0)):
        rotor.set(name, value)
    rotor.initialise(0.0, None)
    rotor.do_step(0.0, h)
    ambs = []
    for _ in range(3):
        amb = AMBUnit()
        amb.set("x", 1e-6)
        amb.set("i_x", 0.1)
        amb.initialise(0.0, None)
        ambs.append((amb.real, amb._in_idx, amb._out_idx, amb.law._constants, amb._tangent,
                     0.0, 0.0))
    controller = ControllerUnit()
    controller.initialise(0.0, None)
    ctrl = controller.step_arguments(0.0, h)[:12]

    @njit
    def loop(n, rotor_args, a1, a2, a3, ctrl_args, h):
        for k in range(n):
            rotor_unit_step(*rotor_args)
            bearing_outputs(*a1)
            bearing_outputs(*a2)
            bearing_outputs(*a3)
            controller_unit_step(*ctrl_args, k * h, h)

    args = (rotor._kernel_args, *ambs, ctrl, h)
    loop(10, *args)  # compile
    started = time.perf_counter()
    loop(steps, *args)
    return (time.perf_counter() - started) / steps * 1e6


def main(argv: list[str]) -> None:
    steps = int(argv[0]) if argv else 5000
    repeats = int(argv[1]) if len(argv) > 1 else 5
    scenario = _scenario(steps)
    py_paths, sa_paths = build_fmus(), build_standalone_fmus()
    work = Path(tempfile.mkdtemp(prefix="msds_bench_standalone_"))
    plans, fmpy_us = {}, {"standalone": [], "pythonfmu": []}
    for name, backend, folder in (("standalone", "standalone", sa_paths["AMB"].parent),
                                  ("pythonfmu", "fmu", py_paths["AMB"].parent)):
        (work / name).mkdir()
        plan, signals, result, _ = write_plan(scenario, "nmcm", folder, work / name, backend)
        plans[name] = (plan, signals)
        fmpy_us[name].append(result.macro_step_us)
    hosts = {"linux64": make_host("linux64", work / "hosts")}
    try:
        hosts["win64"] = make_host("win64", work / "hosts")
    except HostUnavailableError as exc:
        print(f"win64: skipped ({exc})")
    step_us: dict[str, list[float]] = {}
    start_ms: dict[str, list[float]] = {}
    native_us, alone_us = [], []
    model, system = prepare(scenario)
    for _ in range(repeats):
        for platform, host in hosts.items():
            for name, (plan, signals) in plans.items():
                if platform == "win64" and name == "pythonfmu":
                    continue  # the pythonfmu FMUs are linux64 only
                done = host.run(plan, signals, plan.with_name("out.csv"))
                if done.returncode != 0:
                    raise SystemExit(f"{platform} {name}: {done.stderr.strip()}")
                report = parse_report(done.stdout)
                key = f"{platform} {name}"
                step_us.setdefault(key, []).append(float(report["step_time"]["median_us"]))
                start_ms.setdefault(key, []).append(
                    float(report["instantiate"]["from_process_start_ms"]))
        for name, backend in (("standalone", "standalone"), ("pythonfmu", "fmu")):
            fmpy_us[name].append(run_model(scenario, "nmcm", backend, model, system)[0]
                                 .macro_step_us)
        native_us.append(run_model(scenario, "nmcm", "native", model, system)[0].macro_step_us)
        alone_us.append(_kernels_alone_us(steps))
    kernels = statistics.median(alone_us)
    print(f"\nFig. 9, NMCM, {steps} macro steps of 2.5e-5 s, medians of {repeats} runs "
          "(us per macro step; ratio to the kernels alone)")
    rows = [(f"C host {key}", statistics.median(v)) for key, v in step_us.items()]
    rows += [(f"fmpy master {name}", statistics.median(v)) for name, v in fmpy_us.items()]
    rows.append(("native backend (one compiled loop)", statistics.median(native_us)))
    rows.append(("the units' kernels alone", kernels))
    for label, value in rows:
        print(f"  {label:<34} {value:8.1f}   x{value / kernels:5.2f}")
    print("\ninstantiation of the five units in a fresh host process (ms from its start)")
    for key, values in start_ms.items():
        print(f"  {key:<34} {statistics.median(values):8.1f}")
    plan, signals = plans["standalone"]
    for platform, host in hosts.items():
        paced = _with(plan, ["realtime 1"], "plan_paced.txt")
        done = host.run(paced, signals, plan.with_name("paced.csv"))
        rt = parse_report(done.stdout).get("realtime", {})
        if done.returncode != 0 or not rt:
            print(f"paced {platform}: failed: {done.stderr.strip()}")
            continue
        print(f"\npaced standalone run, {platform} C host, h = {rt['step_us']:.1f} us: "
              f"{int(rt['misses'])} deadline misses of {int(rt['steps'])} "
              f"({rt['miss_percent']:.3f} %); lateness p50 {rt['lateness_median_us']:.1f}, "
              f"p99 {rt['lateness_p99_us']:.1f}, p99.9 {rt['lateness_p999_us']:.1f}, max "
              f"{rt['lateness_max_us']:.1f} us; computation p50 "
              f"{rt['computation_median_us']:.1f}, p99 {rt['computation_p99_us']:.1f}, max "
              f"{rt['computation_max_us']:.1f} us")


if __name__ == "__main__":
    main(sys.argv[1:])
