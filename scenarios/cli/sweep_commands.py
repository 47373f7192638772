"""``msds sweep`` and ``msds paper``: argument parsing and what they print.

``msds sweep SCENARIO --param NAME --values V ... [--models M ...] [--workers N |
--scheduler ADDRESS] [--backend native|fmu] [--out DIR]``
    One scenario field swept over values (``a:b:n`` = n values from a to b), every AMB
    model of the scenario (or ``--models``); each point a file in ``DIR/points/``
    (resume by running again), then ``results.csv``, ``results.json`` and the waterfall
    and component figures in DIR (default ``out/sweep_<scenario>_<param>``).
``msds paper [FIG ...] [--quick] [--workers N | --scheduler ADDRESS] [--out DIR]``
    The paper's studies (all figures by default), their figures, ``paper_results.json``
    and ``report.md`` in DIR (default ``out/paper`` or ``out/paper_quick``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["add_parsers", "paper_command", "parse_values", "sweep_command"]


def parse_values(tokens: list[str]) -> list[Any]:
    """Numbers, ``a:b:n`` ranges (n values from a to b) or words, in order."""
    values: list[Any] = []
    for token in tokens:
        parts = token.split(":")
        if len(parts) == 3:
            try:
                a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
            except ValueError:
                raise ValueError(f"--values: {token!r} is not a range a:b:n") from None
            if n < 1:
                raise ValueError(f"--values: {token!r}: n must be >= 1")
            values += [float(v) for v in np.linspace(a, b, n)]
            continue
        try:
            values.append(int(token) if token.lstrip("-").isdigit() else float(token))
        except ValueError:
            values.append(token)
    if not values:
        raise ValueError("--values: give at least one value")
    return values


def add_parallel_arguments(parser: argparse.ArgumentParser) -> None:
    """``--workers N | --scheduler ADDRESS``, ``--backend``, ``--no-progress``: how a
    command that runs a sweep runs its points."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--workers", type=int,
                       help="local worker processes (processes; default: one per core)")
    group.add_argument("--scheduler",
                       help="Dask scheduler address to run the points on, e.g. "
                            "tcp://10.0.0.5:8786 (default: none, local processes)")
    parser.add_argument("--backend", choices=("native", "fmu"), default="native",
                        help="native: the units in process; fmu: the pythonfmu FMUs "
                             "through fmpy (default: native)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (default: off, a bar on stderr)")


def add_parsers(sub: Any) -> None:
    """The ``sweep`` and ``paper`` sub-commands."""
    from scenarios.studies.paper import FIGURES

    sweep = sub.add_parser("sweep", help="sweep one scenario parameter over values")
    sweep.add_argument("scenario", type=Path, help="scenario TOML (required)")
    sweep.add_argument("--param", required=True,
                       help="dotted scenario field, e.g. load.force_n, controller.kp "
                            "(required)")
    sweep.add_argument("--values", required=True, nargs="+",
                       help="the field's values in its own SI unit (load.force_n: N), or "
                            "a:b:n ranges, n values from a to b (required)")
    sweep.add_argument("--models", nargs="+", choices=("nmcm", "linear", "fem-map"),
                       help="AMB models (default: the scenario's amb_models)")
    sweep.add_argument("--out", type=Path,
                       help="output folder (default: out/sweep_<scenario>_<param>)")
    add_parallel_arguments(sweep)
    _add_force(sweep)
    paper = sub.add_parser("paper", help="the paper's studies, figures and report")
    paper.add_argument("figures", nargs="*", metavar="FIG",
                       help=f"some of {', '.join(FIGURES)} (default: all)")
    paper.add_argument("--quick", action="store_true",
                       help="coarse grids and short runs, for a look (default: off)")
    paper.add_argument("--out", type=Path,
                       help="output folder (default: out/paper, with --quick out/paper_quick)")
    add_parallel_arguments(paper)
    _add_force(paper)


def _add_force(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--force", action="store_true",
                        help="write into --out even if it holds files msds did not write; "
                             "that folder is kept, renamed (default: off)")


def _results_folder(args: argparse.Namespace, out: Path, digest: str | None = None) -> Any:
    """The command's ``--out`` (:class:`~scenarios.runs.results_folder.OpenResultsFolder`:
    refused in one line, exit 2, if it is a file, not writable, another command's now,
    or holds files msds did not write unless ``--force``)."""
    from scenarios.runs.results_folder import OpenResultsFolder

    command = " ".join(["msds", args.command, *getattr(args, "argv", [])]).strip()
    return OpenResultsFolder(out, command, args.force, folders=("points",),
                             scenario_digest=digest)


def _print_set_aside(folder: Any) -> None:
    from scenarios.runs.results_folder import set_aside_note

    if folder.set_aside is not None:
        print(set_aside_note(folder.folder, folder.set_aside))


def sweep_command(args: argparse.Namespace) -> int:
    """``msds sweep`` (:func:`scenarios.studies.parameter_sweep.sweep`)."""
    from scenarios.runs.results_folder import set_aside_note
    from scenarios.studies.parameter_sweep import sweep

    t0 = time.perf_counter()
    done = sweep(args.scenario, args.param, parse_values(args.values), models=args.models,
                 out_dir=args.out, workers=args.workers, scheduler=args.scheduler,
                 backend=args.backend, progress=not args.no_progress, force=args.force,
                 command=" ".join(["msds", *args.argv]))
    out = done.out_dir
    if done.set_aside is not None:
        print(set_aside_note(out, done.set_aside))
    print(f"{len(done.records)} points: {done.ran} run, {done.skipped} found on disk, "
          f"{len(done.failed)} failed ({time.perf_counter() - t0:.1f} s)")
    if done.earlier:
        print(f"  {done.earlier} points of an earlier version of the scenario, model, "
              f"system or code ignored (kept in {out}/points/earlier/)")
    for key in done.failed:
        print(f"  failed: {key}: {done.records[key]['error']}")
    print(f"wrote {out}/: results.csv, results.json, points/*.json, "
          + ", ".join(p.name for p in done.figures))
    return 0


def paper_command(args: argparse.Namespace) -> int:
    """``msds paper``."""
    from scenarios.studies.paper import FIGURES, PaperSettings, run_paper
    from scenarios.studies.paper_report import evaluate_claims

    settings = PaperSettings.quick(args.backend) if args.quick else \
        PaperSettings(backend=args.backend)
    figures = tuple(args.figures) or FIGURES
    out = args.out or Path("out") / ("paper_quick" if args.quick else "paper")
    with _results_folder(args, out) as folder:
        _print_set_aside(folder)
        t0 = time.perf_counter()
        found = run_paper(figures, out, settings, workers=args.workers,
                          scheduler=args.scheduler, progress=not args.no_progress)
    for row in evaluate_claims(found):
        if row["status"] != "not computed":
            print(f"{row['id']:>24}: {row['status']}")
    if found.get("failed_points"):
        print(f"failed points: {len(found['failed_points'])} (see report.md)")
    print(f"wrote {out}/report.md, paper_results.json and the figures "
          f"({time.perf_counter() - t0:.0f} s)")
    return 0
