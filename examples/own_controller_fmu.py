"""Swap in your own controller FMU, run it, and compare it with the built-in controller.

What it shows: a controller FMU of one's own in place of the built-in Controller. The
example vendor controller is PIDBoard, a six-axis PID board in plain C with its own
variable names (``fmus/examples/pid_board/``: ``pid_board.c`` and
``modelDescription.xml``); ``scenarios/fig10_pid_board.toml`` is Fig. 10 with
``[units.controller]`` pointing at it and mapping the system's names (``x_amb1``,
``i_x_amb1``, ``kp`` ...) to the FMU's (``meas_1``, ``cmd_1``, ``P`` ...).

1. The FMU: pass yours with ``--fmu PATH``; without it, PIDBoard is compiled from its C
   sources with gcc into ``OUT/fmus/PIDBoard.fmu`` by
   :func:`fmus.example_fmus.build_pid_board` (a lower-level entry point: building a
   vendor's FMU is the vendor's tool's job, so it is not in the public API).
2. The scenario: ``fig10_pid_board.toml`` (or your copy of it, with your FMU's names in
   ``[units.controller.variables]``, as the positional argument), its FMU path replaced
   in code with :func:`dataclasses.replace` on ``scenario.units["controller"]``.
3. The run, with :func:`scenarios.run`, and the same scenario without the replacement
   (``units={}``: the built-in controller). PIDBoard does the built-in controller's
   arithmetic in the same order, so the two records agree bit for bit: the printed
   differences are 0. Your own controller differs as far as its algorithm does.

Run it (from the project folder, or anywhere with ``msds-cosim`` installed; gcc is needed
to compile PIDBoard)::

    python examples/own_controller_fmu.py                           # Fig. 10, 3 s, NMCM
    python examples/own_controller_fmu.py --fmu vendor/amb_board.fmu my_board.toml
    python examples/own_controller_fmu.py --stop-time-s 0.2 --backend native --out out/try

The replacement always runs as an FMU; ``--backend native`` runs the rotor and the
bearings in process around it. Output: ``OUT/own_controller/`` and ``OUT/builtin/``
(OUT default ``out/example_own_controller``). The default, two 3 s runs of the FMUs,
takes about 20 s on two cores once the built-in FMUs are built (``build/fmus``).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.resources
from pathlib import Path

import numpy as np

from scenarios import Scenario, load_scenario, run

#: The channels compared: the six control currents (A) and disk 1's displacements (m).
CHANNELS = (*(f"controller.i_{axis}_amb{k}" for k in (1, 2, 3) for axis in "xy"),
            "rotor.x_disk1", "rotor.y_disk1")


def pid_board_fmu(folder: Path) -> Path:
    """Compile the example vendor controller, PIDBoard, into ``folder/PIDBoard.fmu``."""
    from fmus.example_fmus import build_pid_board  # lower-level: not in the public API

    return build_pid_board(folder, platforms=("linux64",))


def with_controller_fmu(scenario: Scenario, fmu: Path) -> Scenario:
    """The scenario with ``[units.controller] fmu`` replaced by ``fmu``."""
    controller = dataclasses.replace(scenario.units["controller"], fmu=str(fmu.resolve()))
    return dataclasses.replace(scenario, units={**scenario.units, "controller": controller})


def shortened(scenario: Scenario, stop_time_s: float | None, amb_model: str) -> Scenario:
    """The scenario with one AMB model and another stop time (s), if given."""
    info = dataclasses.replace(scenario.info, amb_models=(amb_model,))
    scenario = dataclasses.replace(scenario, info=info)
    if stop_time_s is not None:
        simulation = dataclasses.replace(scenario.simulation, stop_time_s=stop_time_s)
        scenario = dataclasses.replace(scenario, simulation=simulation)
    return scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", type=Path,
                        help="scenario TOML with [units.controller] (default: the "
                             "package's fig10_pid_board.toml)")
    parser.add_argument("--fmu", type=Path,
                        help="your controller FMU (default: PIDBoard, compiled from its C "
                             "sources into OUT/fmus/)")
    parser.add_argument("--stop-time-s", type=float,
                        help="end time of the runs (s); default the scenario's (3 s)")
    parser.add_argument("--amb-model", choices=("nmcm", "linear", "fem-map"), default="nmcm",
                        help="AMB model (default nmcm)")
    parser.add_argument("--backend", choices=("fmu", "native"),
                        help="how the built-in units run (default: the scenario's, the FMUs)")
    parser.add_argument("--no-compare", action="store_true",
                        help="do not run the built-in controller for comparison")
    parser.add_argument("--out", type=Path, default=Path("out/example_own_controller"),
                        help="output folder (default out/example_own_controller)")
    args = parser.parse_args(argv)

    source = args.scenario or importlib.resources.files("scenarios") / "fig10_pid_board.toml"
    scenario = shortened(load_scenario(Path(str(source))), args.stop_time_s, args.amb_model)
    if "controller" not in scenario.units:
        parser.error(f"{source}: has no [units.controller] table to put the FMU in")
    args.out.mkdir(parents=True, exist_ok=True)
    fmu = args.fmu if args.fmu is not None else pid_board_fmu(args.out / "fmus")
    print(f"controller FMU: {fmu}")

    own = run(with_controller_fmu(scenario, fmu), args.out / "own_controller",
              backend=args.backend)[args.amb_model]
    print(f"own controller: {own.summary['verdict']['status']}; record in "
          f"{args.out / 'own_controller'}/")
    if args.no_compare:
        return 0
    builtin = run(dataclasses.replace(scenario, units={}), args.out / "builtin",
                  backend=args.backend)[args.amb_model]
    print(f"built-in controller: {builtin.summary['verdict']['status']}")
    print("max |own - built-in| over the record:")
    for name in CHANNELS:
        difference = np.abs(own.channel(name) - builtin.channel(name)).max()
        print(f"  {name:<22} {difference:.3e} {own.unit(name)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
