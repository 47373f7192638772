"""Run a scenario from Python and plot disk 1: displacement against time, and its orbit.

What it shows: the public API (``from scenarios import load_scenario, run``), a scenario
changed in code with :func:`dataclasses.replace` (the stop time, the AMB models) instead
of an edited copy of its file, and the record as numpy arrays in SI units
(``result["nmcm"].channel("rotor.x_disk1")`` in m against ``.t_s`` in s), drawn with
matplotlib's object API (a ``Figure`` on the Agg canvas: no pyplot, no window, nothing
global changed).

Run it (from the project folder, or anywhere with ``msds-cosim`` installed)::

    python examples/run_and_plot_disk1.py                        # Fig. 10, 3 s, both models
    python examples/run_and_plot_disk1.py scenarios/fig9_unloaded.toml --amb-model nmcm
    python examples/run_and_plot_disk1.py --stop-time-s 0.5 --backend native --out out/try

It writes the run's results folder ``OUT/run/`` (as ``msds run --out OUT/run``) and the
figure ``OUT/disk1.png`` (OUT default ``out/example_disk1``). The default, 3 s of
Fig. 10 with both AMB models and the FMU backend, takes about 20 s on two cores once the
FMUs are built (``build/fmus``; about 1-2 min the first time on a machine).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from scenarios import ModelResult, Scenario, load_scenario, run


def shortened(scenario: Scenario, stop_time_s: float | None,
              amb_model: str | None) -> Scenario:
    """The scenario with another stop time (s) and only one AMB model, if given."""
    if stop_time_s is not None:
        simulation = dataclasses.replace(scenario.simulation, stop_time_s=stop_time_s)
        scenario = dataclasses.replace(scenario, simulation=simulation)
    if amb_model is not None:
        info = dataclasses.replace(scenario.info, amb_models=(amb_model,))
        scenario = dataclasses.replace(scenario, info=info)
    return scenario


def plot_disk1(models: list[ModelResult], orbit_window_s: float, path: Path) -> Path:
    """Disk 1's x and y against time and its orbit (y against x) over the last
    ``orbit_window_s`` (s) of the record (the last half if it is shorter), one line per
    model."""
    figure = Figure(figsize=(11.0, 4.5), layout="constrained")
    FigureCanvasAgg(figure)
    history, orbit = figure.subplots(1, 2, width_ratios=(2, 1))
    for model in models:
        x_um = model.channel("rotor.x_disk1") * 1e6
        y_um = model.channel("rotor.y_disk1") * 1e6
        line, = history.plot(model.t_s, x_um, lw=0.8, label=f"{model.amb_model}: x")
        history.plot(model.t_s, y_um, lw=0.8, ls="--", color=line.get_color(),
                     label=f"{model.amb_model}: y")
        last = model.t_s >= max(model.t_s[-1] - orbit_window_s, 0.5 * model.t_s[-1])
        orbit.plot(x_um[last], y_um[last], lw=0.6, color=line.get_color(),
                   label=model.amb_model)
    history.set(xlabel="t (s)", ylabel="displacement (µm)", title="Disk 1")
    history.legend(fontsize="small")
    history.grid(alpha=0.3)
    orbit.set(xlabel="x (µm)", ylabel="y (µm)", title="Disk 1 orbit, end of the record",
              aspect="equal")
    orbit.grid(alpha=0.3)
    figure.savefig(path, dpi=110)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", type=Path,
                        help="scenario TOML (default: the package's fig10_loaded.toml)")
    parser.add_argument("--stop-time-s", type=float,
                        help="end time of the run (s); default the scenario's (3 s)")
    parser.add_argument("--amb-model", choices=("nmcm", "linear", "fem-map"),
                        help="run only this AMB model (default: the scenario's amb_models)")
    parser.add_argument("--backend", choices=("fmu", "standalone", "native"),
                        help="how the units run (default: the scenario's, the FMUs)")
    parser.add_argument("--out", type=Path, default=Path("out/example_disk1"),
                        help="output folder (default out/example_disk1)")
    args = parser.parse_args(argv)

    scenario = shortened(load_scenario(args.scenario), args.stop_time_s, args.amb_model)
    args.out.mkdir(parents=True, exist_ok=True)
    result = run(scenario, args.out / "run", backend=args.backend)
    for model in result:
        x, y = model.channel("rotor.x_disk1"), model.channel("rotor.y_disk1")
        radius = np.hypot(x, y)[model.t_s >= 0.5 * model.t_s[-1]]
        print(f"{model.amb_model} [{model.backend}]: {model.summary['verdict']['status']}; "
              f"disk 1 radius over the second half {radius.min():.3e} to {radius.max():.3e} m")
    figure = plot_disk1(list(result), scenario.analysis.window_s, args.out / "disk1.png")
    print(f"wrote {figure} and the results folder {result.out_dir}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
