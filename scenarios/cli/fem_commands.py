"""``msds fem``: the 2-D FEM of the AMB (issue 13).

``msds fem table [--out FILE] [--coarse]``
    Recompute the FEM force table (x/g0 = −0.6 … 0.6 by 0.1, i_x = −3 … 3 A by 0.5 A,
    about 85 solves, 10-15 min on 2 cores) and the centre stiffnesses, and write it
    where the package reads it (``amb_nmcm/fem/force_table.json``) or to FILE. Fig. 5,
    the ``fem-map`` law and ``msds fem compare`` read that file. Needs ``.[fem]``.
``msds fem check [--out DIR]``
    Mesh convergence (gap elements g0/4 and g0/8), Arkkio against virtual work, the
    solve time per point and the field plot at e = 20 %. Needs ``.[fem]``.
``msds fem compare [--out DIR] [--write-model FILE]``
    The NMCM (default, plane, calibrated) and the linear law against the cached FEM
    table: forces, k_i, k_s, largest errors, the fits, the 3-D estimate. No NGSolve.
    With FILE: the full NMCM's calibration as a model file based on the reference model
    (:mod:`scenarios.studies.fem_model_file`); a FILE that cannot be written is refused
    before the comparison runs.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

__all__ = ["add_parsers", "fem_command"]


def add_parsers(sub: Any) -> None:
    """The ``fem`` sub-command and its actions."""
    fem = sub.add_parser("fem", help="the 2-D FEM of the AMB: table, check, compare")
    actions = fem.add_subparsers(dest="fem_action", required=True)
    table = actions.add_parser("table", help="recompute the cached FEM force table")
    table.add_argument("--out", type=Path,
                       help="the .json table file to write (default: the package's table, "
                            "amb_nmcm/fem/force_table.json)")
    table.add_argument("--coarse", action="store_true",
                       help="3 x 3 points on a coarse mesh, for a look (default: off)")
    check = actions.add_parser("check", help="mesh convergence and virtual work")
    check.add_argument("--out", type=Path, default=Path("out/fem"),
                       help="output folder (default: out/fem)")
    compare = actions.add_parser("compare", help="the force laws against the FEM table")
    compare.add_argument("--out", type=Path, default=Path("out/fem"),
                         help="output folder (default: out/fem)")
    for action in (check, compare):
        action.add_argument("--force", action="store_true",
                            help="write into --out even if it holds files msds did not "
                                 "write; that folder is kept, renamed (default: off)")
    compare.add_argument("--write-model", type=str,  # a trailing "/" (a folder meant) is kept
                         help="also write the full NMCM's calibration to this model file, "
                              "based on the reference model (default: none)")


def _require_ngsolve() -> None:
    try:
        import ngsolve  # noqa: F401
    except ImportError:
        raise ValueError("msds fem: NGSolve is not installed; pip install -e \".[fem]\"") \
            from None


def _check_table_target(path: Path | None) -> None:
    """``fem table --out FILE``: an existing FILE is replaced only if it is a force table
    (one line, nothing touched, else)."""
    from amb_nmcm.fem.force_table import read_force_table
    from scenarios.runs.results_manifest import check_writable

    if path is None:
        return
    if path.is_dir():
        raise ValueError(f"--out {path}: is a folder; give the .json table file to write")
    if path.exists():
        try:
            read_force_table(path)
        except ValueError:
            raise ValueError(f"--out {path}: is not a FEM force table msds wrote; nothing "
                             "was touched; give a new file") from None
    check_writable(path.parent, named=path)


def fem_command(args: argparse.Namespace) -> int:
    """Run one ``msds fem`` action."""
    from scenarios.runs.results_folder import OpenResultsFolder, set_aside_note

    if args.fem_action in ("table", "check"):
        _require_ngsolve()  # before anything is written
    if args.fem_action == "table":
        _check_table_target(args.out)
        return _fem_action(args)
    if args.fem_action == "compare" and args.write_model is not None:
        from scenarios.studies.fem_model_file import check_model_target

        check_model_target(args.write_model)  # before anything is written
    command = f"msds fem {args.fem_action}"
    with OpenResultsFolder(args.out, command, args.force) as folder:
        if folder.set_aside is not None:
            print(set_aside_note(folder.folder, folder.set_aside))
        return _fem_action(args)


def _fem_action(args: argparse.Namespace) -> int:
    from fmus.model_data.amb_section import load_amb

    params = load_amb()
    t0 = time.perf_counter()
    if args.fem_action == "table":
        _require_ngsolve()
        from scenarios.studies.fem_check import regenerate_table

        def progress(done: int, total: int) -> None:
            print(f"\r{done}/{total} points, {time.perf_counter() - t0:.0f} s", end="",
                  flush=True)

        path = regenerate_table(params, args.out, args.coarse, progress)
        print(f"\nwrote {path} ({time.perf_counter() - t0:.0f} s)")
        return 0
    if args.fem_action == "check":
        _require_ngsolve()
        from scenarios.studies.fem_check import fem_check, solve_time_summary

        result = fem_check(params, args.out)
        for r in result["points"]:
            print(f"e = {100 * r['e']:.0f} %, i = {r['i_a']:+.1f} A: Arkkio {r['arkkio_n']:.3f} "
                  f"N, virtual work {r['virtual_work_n']:.3f} N "
                  f"({100 * r['arkkio_vs_virtual_work']:+.3f} %), finer gap mesh "
                  f"{r['fine_arkkio_n']:.3f} N ({100 * r['mesh_change']:+.3f} %)")
        print(solve_time_summary(result))
        print(f"wrote {args.out}/fem_check.json, fem_field_e20.png")
        return 0
    from amb_nmcm.fem.force_table import read_force_table
    from scenarios.studies.fem_comparison import fem_comparison
    from scenarios.studies.fem_model_file import check_model_target, write_calibrated_model

    if args.write_model is not None:
        check_model_target(args.write_model)
    table = read_force_table()
    result = fem_comparison(params, args.out, table)
    print((args.out / "fem_comparison.md").read_text())
    if args.write_model is not None:
        path = write_calibrated_model(result["calibrated"].fitted, params, table,
                                      args.write_model)
        print(f"wrote {path}")
    return 0
