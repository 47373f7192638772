"""Per-call cost of the FMUs through fmpy, against their unit classes in process.

Run from the repository root::

    python benchmarks/bench_fmu.py

Builds the FMUs if needed (``build/fmus``), prints the build time, then for each FMU
the median time (us) of one ``fmi2DoStep`` and of one ``fmi2SetReal`` / ``fmi2GetReal``
of its inputs / outputs, and of the unit's ``do_step`` called directly; the difference
is the price of the FMI boundary (ctypes, pythonfmu's C++ <-> Python per value).
"""

from __future__ import annotations

import shutil
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fmpy import extract, read_model_description  # noqa: E402
from fmpy.simulation import instantiate_fmu  # noqa: E402

from fmus.amb_unit import AMBUnit  # noqa: E402
from fmus.build import build_fmus, default_dest  # noqa: E402
from fmus.controller_unit import ControllerUnit  # noqa: E402
from fmus.dual_rotor_unit import DualRotorUnit  # noqa: E402

H = 1.0e-4
CALLS = 500
BLOCKS = 15
UNITS = {"DualRotor": DualRotorUnit, "AMB": AMBUnit, "Controller": ControllerUnit}
START = {"DualRotor": {"omega_inner": 200.0, "omega_outer": 240.0}, "AMB": {"x": 1e-4},
         "Controller": {"x_amb1": 1e-5}}


def _median_us(call: Callable[[int], object]) -> float:
    call(0)
    samples = []
    for b in range(BLOCKS):
        start = time.perf_counter_ns()
        for k in range(CALLS):
            call(b * CALLS + k)
        samples.append((time.perf_counter_ns() - start) / CALLS / 1e3)
    return statistics.median(samples)


def bench(name: str, path: Path) -> tuple[float, float, float, float, int, int]:
    """(doStep, setReal inputs, getReal outputs, native do_step) in us, n_in, n_out."""
    md = read_model_description(str(path))
    unzipdir = extract(str(path))
    fmu = instantiate_fmu(unzipdir, md, fmi_type="CoSimulation")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for key, value in START[name].items():
        fmu.setReal([vr[key]], [value])
    fmu.exitInitializationMode()
    values = [0.0] * len(inputs)
    step = _median_us(lambda n: fmu.doStep(n * H, H))
    set_in = _median_us(lambda n: fmu.setReal(inputs, values))
    get_out = _median_us(lambda n: fmu.getReal(outputs))
    fmu.terminate()
    fmu.freeInstance()
    shutil.rmtree(unzipdir, ignore_errors=True)

    unit = UNITS[name]()
    for key, value in START[name].items():
        unit.set(key, value)
    unit.initialise(0.0, None)
    native = _median_us(lambda n: unit.do_step(n * H, H))
    return step, set_in, get_out, native, len(inputs), len(outputs)


def main() -> None:
    start = time.perf_counter()
    paths = build_fmus()
    print(f"build_fmus (no-op if up to date): {time.perf_counter() - start:.3f} s")
    start = time.perf_counter()
    build_fmus(default_dest().parent / "bench_fmus", force=True)
    print(f"build_fmus(force=True): {time.perf_counter() - start:.3f} s")
    print(f"{'FMU':<11}{'doStep':>9}{'setReal in':>13}{'getReal out':>13}{'native step':>13}"
          "   (us, median)")
    for name, path in paths.items():
        step, set_in, get_out, native, n_in, n_out = bench(name, path)
        print(f"{name:<11}{step:9.1f}{set_in:9.1f} ({n_in:>2}){get_out:9.1f} ({n_out:>2})"
              f"{native:13.1f}")


if __name__ == "__main__":
    main()
