"""Sweep the static load on disk 1 and read the sweep's ``results.csv``.

What it shows: :func:`scenarios.sweep` (``msds sweep`` from Python) over the scenario
field ``load.force_n`` (N, the static load, downward on disk 1 in Fig. 10) for every AMB
model of the scenario, and the table it writes, ``results.csv``, read with the
:mod:`csv` module: one row per (value, AMB model) with the verdict and the disk-1
amplitudes (m) at the inner and outer rotor frequencies f_i and f_o.

:func:`~scenarios.sweep` reads its scenario from a file (each worker process loads it),
so a shorter run (``--stop-time-s``) is an edited copy of the scenario file, written
beside the sweep's folder (the public API has no stop-time argument for a sweep).

Run it (from the project folder, or anywhere with ``msds-cosim`` installed)::

    python examples/sweep_load.py                              # 0 ... 300 N, 3 s per point
    python examples/sweep_load.py --values 0 50 100 --amb-model linear
    python examples/sweep_load.py --stop-time-s 0.6 --workers 2 --out out/try

Output: ``OUT/sweep/`` (``results.csv``, ``results.json``, one record per point in
``points/``, the waterfall figures; OUT default ``out/example_sweep_load``), resumable:
run it again and the points already on disk are not run again. The default, 4 loads x 2
AMB models of 3 s each natively, takes about 10 s on two cores; at 300 N both models
touch down (AMB 1's current at its 3 A limit).
"""

from __future__ import annotations

import argparse
import csv
import re
from pathlib import Path

from scenarios import load_scenario, sweep

#: The scenario field swept: the static load's magnitude (N).
PARAM = "load.force_n"


def scenario_copy(source: Path | None, folder: Path, stop_time_s: float | None) -> Path:
    """The scenario file itself, or a copy in ``folder`` with ``[simulation] stop_time_s``
    replaced (its model and system paths made absolute, so the copy finds them)."""
    scenario = load_scenario(source)
    if stop_time_s is None:
        return Path(scenario.source)
    text = Path(scenario.source).read_text(encoding="utf-8")
    text, found = re.subn(r"(?m)^stop_time_s\s*=.*$", f"stop_time_s = {stop_time_s!r}", text)
    if found != 1:
        raise ValueError(f"{scenario.source}: expected one 'stop_time_s = ...' line in "
                         f"[simulation], found {found}")
    for key, path in (("model", scenario.model_path()), ("system", scenario.system_path())):
        if path is not None:
            text = re.sub(rf'(?m)^{key}\s*=\s*".*?"', f'{key} = "{path.as_posix()}"', text)
    copy = folder / Path(scenario.source).name
    copy.write_text(text, encoding="utf-8")
    return copy


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", type=Path,
                        help="scenario TOML (default: the package's fig10_loaded.toml)")
    parser.add_argument("--values", type=float, nargs="+", default=[0.0, 100.0, 200.0, 300.0],
                        help="the loads (N), default 0 100 200 300")
    parser.add_argument("--stop-time-s", type=float,
                        help="end time of each run (s); default the scenario's (3 s)")
    parser.add_argument("--amb-model", choices=("nmcm", "linear", "fem-map"),
                        help="sweep only this AMB model (default: the scenario's amb_models)")
    parser.add_argument("--workers", type=int,
                        help="worker processes (default: one per core)")
    parser.add_argument("--out", type=Path, default=Path("out/example_sweep_load"),
                        help="output folder (default out/example_sweep_load)")
    args = parser.parse_args(argv)

    args.out.mkdir(parents=True, exist_ok=True)
    scenario_file = scenario_copy(args.scenario, args.out, args.stop_time_s)
    models = None if args.amb_model is None else [args.amb_model]
    result = sweep(scenario_file, PARAM, args.values, models=models, out_dir=args.out / "sweep",
                   workers=args.workers)
    print(f"{result.ran} points run, {result.skipped} taken from {result.out_dir}/points/, "
          f"{len(result.failed)} failed")

    with result.table.open(newline="", encoding="utf-8") as table:
        rows = list(csv.DictReader(table))
    print("F_L (N)   model  verdict  settled | disk 1 (um): x f_i, x f_o, y f_i, y f_o, "
          "y mean | AMB 1 max |i_y| (A)")
    for row in rows:
        disk1 = ", ".join(
            f"{float(row[k]) * 1e6:.3f}" if row[k] else "-"  # empty: not determined
            for k in ("disk1_x_fi_m", "disk1_x_fo_m", "disk1_y_fi_m", "disk1_y_fo_m",
                      "disk1_y_mean_m"))
        current = f"{float(row['amb1_y_current_max_a']):.3f}" if row["amb1_y_current_max_a"] \
            else "-"
        print(f"{float(row[PARAM]):7.1f} {row['amb_model']:>7} {row['verdict']:>8} "
              f"{row['settled']:>8} | {disk1} | {current}")
    print(f"read {result.table} ({len(rows)} rows); figures: "
          f"{', '.join(p.name for p in result.figures) or 'none'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
