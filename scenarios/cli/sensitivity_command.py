"""``msds sensitivity``: argument parsing and the zone table it prints.

``msds sensitivity [SCENARIO] [--axes A ...] [--frequencies F ...] [--amplitude-m A]
[--amb-model linear|nmcm] [--omega-inner-rad-s W] [--workers N | --scheduler ADDRESS]
[--backend native|fmu] [--out DIR]``
    The sensitivity function of each control axis at the controller input (ISO 14839-3)
    from the linear models (the machine, the machine with one sample of delay, the
    co-simulation's model) and measured by stepped-sine co-simulation (one sweep point
    per axis and frequency), its peak and zone (the machine's rates the axis);
    ``sensitivity.json`` and ``sensitivity.png`` in DIR (default
    ``out/<scenario>_sensitivity``). ``--model-only``: the linear models only.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.cli.sweep_commands import add_parallel_arguments

__all__ = ["add_parser", "parse_frequencies", "print_table", "sensitivity_command"]


def parse_frequencies(tokens: list[str]) -> tuple[float, ...]:
    """Numbers (Hz) and ``a:b:n`` ranges (n values from a to b, logarithmic)."""
    values: list[float] = []
    for token in tokens:
        parts = token.split(":")
        try:
            if len(parts) == 3:
                a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
                if a <= 0.0 or b <= 0.0 or n < 1:
                    raise ValueError
                values += [float(v) for v in np.geomspace(a, b, n)]
            else:
                values.append(float(token))
        except ValueError:
            raise ValueError(f"--frequencies: {token!r} is not a frequency (Hz) or a range "
                             "a:b:n (a, b > 0)") from None
    return tuple(values)


def add_parser(sub: Any) -> None:
    """The ``sensitivity`` sub-command."""
    from controller.sensitivity import AXIS_NAMES
    from scenarios.studies.sensitivity_study import DEFAULT_FREQUENCIES_HZ

    p = sub.add_parser("sensitivity", help="sensitivity functions and ISO 14839-3 zones")
    p.add_argument("scenario", nargs="?", type=Path,
                   help="scenario TOML (default: scenarios/fig10_loaded.toml, paper Fig. 10)")
    p.add_argument("--axes", nargs="+", help="control axes to measure (default: all six, "
                   f"{' '.join(AXIS_NAMES)})")
    p.add_argument("--frequencies", nargs="+", help="stepped-sine frequencies, numbers or "
                   "a:b:n ranges, n values from a to b, logarithmic (Hz; default: " +
                   " ".join(f"{f:g}" for f in DEFAULT_FREQUENCIES_HZ) +
                   " and each axis's model peak)")
    p.add_argument("--amplitude-m", type=float, default=1e-7,
                   help="injected amplitude, a displacement equivalent (m; default: 1e-7)")
    p.add_argument("--amb-model", choices=("linear", "nmcm"), default="linear",
                   help="AMB force law of the measured runs (default: linear)")
    p.add_argument("--omega-inner-rad-s", type=float,
                   help="inner rotor speed (rad/s; default: the scenario's)")
    p.add_argument("--model-only", action="store_true",
                   help="only the linear models, no co-simulation (default: off, both)")
    p.add_argument("--out", type=Path,
                   help="output folder (default: out/<scenario>_sensitivity)")
    p.add_argument("--force", action="store_true",
                   help="replace --out even if it holds files msds did not write; that "
                        "folder is kept, renamed (default: off)")
    add_parallel_arguments(p)


_COLUMNS = (("machine", "machine (ZOH)"), ("machine_delay", "machine + 1 sample delay"),
            ("cosim_model", "co-sim model (Newmark)"))


def _cell(row: dict, name: str) -> str:
    db = row.get(f"{name}_peak_db")
    if db is None:
        return f"{'-':>26}"
    return f"{db:7.2f} dB {row[f'{name}_peak_hz']:8.1f} Hz  {row[f'{name}_zone']}   "


def print_table(summary: dict) -> None:
    """The zone table: per axis the peak |S|, its frequency and zone, four ways (the
    machine's zone rates the axis)."""
    from scenarios.runs.machine_stability import MACHINE_MODELS

    radius = summary["closed_loop_spectral_radius"]
    print(f"{summary['scenario']}: sensitivity at the controller input, omega_i = "
          f"{summary['omega_inner_rad_s']:g} rad/s, h = {summary['sample_time_s']:g} s "
          f"(ISO 14839-3 zones: A < {summary['zone_limits_db'][0]:.1f} dB < B < "
          f"{summary['zone_limits_db'][1]:.1f} dB < C < {summary['zone_limits_db'][2]:.1f} dB "
          "< D)")
    columns = [(name, title) for name, title in _COLUMNS if name in radius]
    for name, _ in columns:
        r = radius[name]
        state = "stable" if r < 1.0 else "UNSTABLE: zone D whatever S"
        mode = summary.get("least_damped_mode", {}).get(name)
        least = "" if not mode else (f"; least damped mode {mode['frequency_hz']:.1f} Hz, "
                                     f"zeta {mode['damping_ratio']:.4f}")
        print(f"  linear model, {MACHINE_MODELS[name][1]}: closed-loop spectral radius "
              f"{r:.6f} ({state}){least}")
    print(f"{'axis':8} " + " ".join(f"{title:>26}" for _, title in columns)
          + f" {'measured (' + summary['amb_model'] + ')':>26} {'|diff| < 1 kHz':>15}  zone")
    for row in summary["table"]:
        diff = row.get("max_difference_db_below_1khz")
        print(f"{row['axis']:8} " + " ".join(_cell(row, name) for name, _ in columns)
              + f" {_cell(row, 'measured')} {'-' if diff is None else f'{diff:.3f} dB':>15}"
              + f"  {row.get('zone', '-')}")
    wall = summary["wall_time_s"]
    print(f"wall time: linear models {wall['linear_model']:.1f} s, measured sweep "
          f"{wall['measured_sweep']:.1f} s ({wall['points_run']} points run, "
          f"{wall['points_from_disk']} from disk)")
    for key, error in summary.get("failed_points", {}).items():
        print(f"  failed point {key}: {error}")
    for text in summary.get("saturated_points", []):
        print(f"msds: warning: the control current reached its limit ({text}): the "
              "estimate there is not the small-signal S; lower --amplitude-m")


def sensitivity_command(args: argparse.Namespace) -> int:
    """Run ``msds sensitivity`` (:func:`scenarios.studies.sensitivity_api.sensitivity`)."""
    from scenarios.studies.sensitivity_api import sensitivity
    from scenarios.studies.sensitivity_study import SensitivitySettings

    defaults = SensitivitySettings()
    settings = SensitivitySettings(
        axes=tuple(args.axes) if args.axes else defaults.axes,
        frequencies_hz=(parse_frequencies(args.frequencies) if args.frequencies
                        else defaults.frequencies_hz),
        amplitude_m=args.amplitude_m, amb_model=args.amb_model, backend=args.backend,
        omega_inner_rad_s=args.omega_inner_rad_s)
    found = sensitivity(args.scenario, args.out, settings, model_only=args.model_only,
                        workers=args.workers, scheduler=args.scheduler,
                        progress=not args.no_progress, force=args.force)
    print_table(found.summary)
    out = found.out_dir
    if found.set_aside is not None:
        from scenarios.runs.results_folder import set_aside_note

        print(set_aside_note(out, found.set_aside))
    print(f"wrote {out / 'sensitivity.json'} and {out / 'sensitivity.png'}")
    return 0
