"""Export a scenario's system as an SSP 1.0 package and run it in libcosim.

What it shows: :func:`scenarios.export_ssp` writes the whole system (the FMUs, the
operation signals as a small C FMU, the connections, the parameter values the master
sets, the step and the stop time) into one ``.ssp`` file; the Open Simulation
Platform's engine, libcosim, runs it from its own SSP loader, with nothing of this
project's master. It then runs the same scenario in the project's master with
``coupling = "jacobi"`` (libcosim's fixed-step algorithm is Jacobi) and prints how far
the two records of disk 1 lie apart.

libcosim is run through :func:`scenarios.cosim.ssp.libcosim_engine.run_libcosim`, a
lower-level entry point (the public API stops at the package: any engine may run it).
It needs the ``engines`` extra: ``pip install "msds-cosim[engines]"`` (libcosimpy).

Run it (from the project folder, or anywhere with ``msds-cosim`` installed)::

    python examples/ssp_in_libcosim.py                              # Fig. 9, NMCM, 1 s
    python examples/ssp_in_libcosim.py scenarios/fig10_loaded.toml --amb-model linear
    python examples/ssp_in_libcosim.py --stop-time-s 0.2 --out out/try

The FMUs are built first if needed (into ``build/fmus``, or ``--fmu-dir``; about 1-2 min
the first time on a machine). Output: ``OUT/<scenario>.ssp`` and the master's results
folder ``OUT/master_jacobi/`` (OUT default ``out/example_ssp``). 1 s is 40,000 steps of
2.5e-5 s: about 10 s in libcosim and 20 s in all on two cores, the FMUs built.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.resources
import sys
from pathlib import Path

import numpy as np

from scenarios import Scenario, export_ssp, load_scenario, run

#: The channels compared between libcosim and the master (m).
CHANNELS = ("rotor.x_disk1", "rotor.y_disk1")


def with_stop_time(scenario: Scenario, stop_time_s: float) -> Scenario:
    """The scenario ending at ``stop_time_s`` (s)."""
    simulation = dataclasses.replace(scenario.simulation, stop_time_s=stop_time_s)
    return dataclasses.replace(scenario, simulation=simulation)


def as_jacobi_every_step(scenario: Scenario, amb_model: str) -> Scenario:
    """The scenario under the master's Jacobi coupling, recording every step (as
    libcosim does), one AMB model."""
    simulation = dataclasses.replace(scenario.simulation, coupling="jacobi",
                                     output_interval_s=scenario.simulation.step_s)
    info = dataclasses.replace(scenario.info, amb_models=(amb_model,))
    return dataclasses.replace(scenario, simulation=simulation, info=info)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", type=Path,
                        help="scenario TOML (default: the package's fig9_unloaded.toml)")
    parser.add_argument("--stop-time-s", type=float, default=1.0,
                        help="end time of the runs (s), default 1")
    parser.add_argument("--amb-model", choices=("nmcm", "linear"), default="nmcm",
                        help="the AMB model in the package (default nmcm)")
    parser.add_argument("--fmu-dir", type=Path,
                        help="where the FMUs are built (default build/fmus)")
    parser.add_argument("--no-compare", action="store_true",
                        help="do not run the master's Jacobi run for comparison")
    parser.add_argument("--out", type=Path, default=Path("out/example_ssp"),
                        help="output folder (default out/example_ssp)")
    args = parser.parse_args(argv)
    try:
        import libcosimpy  # noqa: F401  (the engine itself)

        from scenarios.cosim.ssp.libcosim_engine import run_libcosim  # lower-level
    except ImportError:
        print("ssp_in_libcosim: libcosim is not installed: pip install "
              '"msds-cosim[engines]"', file=sys.stderr)
        return 2

    source = args.scenario or importlib.resources.files("scenarios") / "fig9_unloaded.toml"
    scenario = with_stop_time(load_scenario(Path(str(source))), args.stop_time_s)
    args.out.mkdir(parents=True, exist_ok=True)
    ssp = export_ssp(scenario, args.out / f"{scenario.info.name}.ssp", args.amb_model,
                     fmu_dir=args.fmu_dir)
    print(f"wrote {ssp} ({ssp.stat().st_size / 1e6:.1f} MB)")

    cosim = run_libcosim(ssp)
    y = cosim.series.channel("rotor.y_disk1")
    print(f"libcosim: {cosim.steps} steps of {scenario.simulation.step_s:g} s in "
          f"{cosim.wall_time_s:.1f} s ({cosim.macro_step_us:.0f} us per step); disk 1 y "
          f"from {y.min():.3e} to {y.max():.3e} m")
    if args.no_compare:
        return 0
    master = run(as_jacobi_every_step(scenario, args.amb_model), args.out / "master_jacobi",
                 backend="native")[args.amb_model]
    print(f"master (Jacobi, native): {master.summary['verdict']['status']}")
    for name in CHANNELS:
        reference = master.channel(name)[1:]  # the master records t0 too, libcosim t0 + h on
        difference = np.abs(cosim.series.channel(name) - reference).max()
        print(f"  max |libcosim - master| of {name}: {difference:.3e} m "
              f"({difference / np.abs(reference).max():.1e} of its range)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
