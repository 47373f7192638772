"""The ``msds`` argument parser: every command, its options, their units and defaults.

:func:`build_parser` is what :func:`scenarios.cli.main.main` parses with. Each option's
help ends with one clause, ``(UNIT; default: X)``, ``(default: X)`` or ``(required)``
(a flag: ``(default: off)``), so that ``msds COMMAND --help`` names the unit and the
default of every option (``tests/scenarios/cli/test_help_text.py`` holds every command
to it). The sub-commands of their own modules add their parsers here
(:mod:`scenarios.cli.sweep_commands`, :mod:`~scenarios.cli.fem_commands`,
:mod:`~scenarios.cli.sensitivity_command`, :mod:`~scenarios.cli.build_command`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["build_parser"]


def _version() -> str:
    """The installed distribution's version (``pyproject.toml``), or "unknown"."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("msds-cosim")
    except PackageNotFoundError:
        return "unknown (not installed)"


#: Help of a SCENARIO argument that may be omitted.
_SCENARIO_HELP = "scenario TOML (default: scenarios/fig10_loaded.toml, paper Fig. 10)"
#: Help of a MODEL argument that may be omitted.
_MODEL_HELP = "model file TOML (default: the reference MSDS, fmus/model_data/reference_msds.toml)"


def build_parser() -> argparse.ArgumentParser:
    """The ``msds`` argument parser with every sub-command (what :func:`main` parses with)."""
    parser = argparse.ArgumentParser(
        prog="msds", description="Co-simulate the magnetically suspended dual-rotor system "
        "(FMI 2.0 FMUs) and study it.", epilog="msds COMMAND --help: the command's options, "
        "each with its unit and its default.")
    parser.add_argument("--version", action="version", version=f"msds {_version()}")
    parser.add_argument("--debug", action="store_true",
                        help="on an error, print its whole traceback chain (its cause) "
                        "instead of one line; log the traceback of a unit's error that "
                        "ends a run (default: off)")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="co-simulate a scenario")
    run.add_argument("scenario", nargs="?", type=Path, help=_SCENARIO_HELP)
    run.add_argument("--backend", choices=("fmu", "standalone", "native"),
                     help="fmu: the pythonfmu FMUs through fmpy; standalone: the compiled "
                     "FMUs through fmpy; native: the same units in process (default: the "
                     "scenario's simulation.backend, fmu if it names none)")
    run.add_argument("--out", type=Path, help="output folder; a folder holding files msds "
                     "did not write is refused (default: out/<scenario name>)")
    run.add_argument("--force", action="store_true",
                     help="replace --out even if it holds files msds did not write; that "
                          "folder is kept, renamed (default: off)")
    run.add_argument("--no-progress", action="store_true",
                     help="no progress bar (default: off, a bar on stderr)")
    run.add_argument("--realtime", action="store_true",
                     help="pace the macro steps to the wall clock at the step h, report "
                     "the latencies (default: off, as fast as it runs)")
    server = sub.add_parser("controller-server", allow_abbrev=False,  # no "--key SECRET"
                            help="the built-in PID behind the UDP controller link")
    server.add_argument("--port", type=int, required=True,
                        help="UDP port to listen on, 0: any free one (required)")
    server.add_argument("--host", default="127.0.0.1",
                        help="address to listen on, 0.0.0.0: every one (default: 127.0.0.1)")
    server.add_argument("--scenario", type=Path,
                        help="scenario whose PID values to use (default: "
                             "scenarios/fig10_loaded.toml)")
    keyed = server.add_mutually_exclusive_group()
    keyed.add_argument("--key-file", type=Path,
                       help="the link's shared key, a file of mode 0600 (default: the "
                            "environment variable MSDS_UDP_KEY)")
    keyed.add_argument("--insecure", action="store_true",
                       help="no key: accept datagrams without a MAC, for development only "
                            "(default: off)")
    server.add_argument("--idle-s", type=float, default=10.0,
                        help="a session silent this long has ended, at most 600 s "
                             "(s; default: 10)")
    key = sub.add_parser("controller-key",
                         help="write a new key file for the UDP controller link")
    key.add_argument("path", type=Path, help="the key file to create, mode 0600 (required)")
    from scenarios.cli.fem_commands import add_parsers as add_fem_parsers
    from scenarios.cli.sweep_commands import add_parsers

    add_parsers(sub)
    add_fem_parsers(sub)
    from scenarios.cli.sensitivity_command import add_parser as add_sensitivity_parser

    add_sensitivity_parser(sub)
    export = sub.add_parser("export-ssp", help="write the scenario's system as an SSP 1.0 file")
    export.add_argument("scenario", nargs="?", type=Path, help=_SCENARIO_HELP)
    export.add_argument("--out", type=Path, required=True,
                        help="the .ssp file to write (required)")
    export.add_argument("--standalone", action="store_true",
                        help="package the standalone compiled FMUs, no Python needed "
                             "(default: off, the pythonfmu FMUs)")
    export.add_argument("--amb-model", choices=("nmcm", "linear", "fem-map"),
                        help="AMB force law (default: the scenario's first amb_models entry)")
    masters = sub.add_parser("masters", help="the scenario under Gauss-Seidel and Jacobi")
    masters.add_argument("scenario", nargs="?", type=Path, help=_SCENARIO_HELP)
    masters.add_argument("--amb-model", choices=("nmcm", "linear", "fem-map"),
                         help="AMB force law (default: every amb_models entry)")
    masters.add_argument("--force-coupling", action="store_true",
                         help="also run both masters with the AMB forces held over a step "
                              "(default: off)")
    masters.add_argument("--backend", choices=("native", "fmu"), default="native",
                         help="native: the units in process; fmu: the pythonfmu FMUs "
                              "through fmpy (default: native)")
    integ = sub.add_parser("integrator", help="the scenario under the integrator's variants")
    integ.add_argument("scenario", nargs="?", type=Path, help=_SCENARIO_HELP)
    integ.add_argument("--stop-time-s", type=float,
                       help="run length (s; default: the scenario's simulation.stop_time_s)")
    integ.add_argument("--json", action="store_true",
                       help="print JSON instead of the table (default: off)")
    from scenarios.cli.build_command import add_parser as add_build_parser

    add_build_parser(sub)
    phys = sub.add_parser("physics", help="physics-core report of a model")
    phys.add_argument("model", nargs="?", type=Path, help=_MODEL_HELP)
    phys.add_argument("--out", type=Path, default=Path("out/physics"),
                      help="output folder (default: out/physics)")
    phys.add_argument("--force", action="store_true",
                      help="write into --out even if it holds files msds did not write; "
                           "that folder is kept, renamed (default: off)")
    modes = sub.add_parser("modes", help="natural frequencies at standstill")
    modes.add_argument("model", nargs="?", type=Path, help=_MODEL_HELP)
    modes.add_argument("--json", action="store_true",
                       help="print JSON instead of the table (default: off)")
    modes.add_argument("--support-stiffness", type=float, default=2.0e5,
                       help="stiffness of the linear support at each AMB node "
                            "(N/m; default: 2e5)")
    modes.add_argument("--support-damping", type=float, default=300.0,
                       help="damping of the linear support at each AMB node "
                            "(N s/m; default: 300)")
    modes.add_argument("--count", type=int, default=8,
                       help="how many modes to list, lowest first (modes; default: 8)")
    _describe_commands(parser)
    return parser


def _describe_commands(parser: argparse.ArgumentParser) -> None:
    """A sub-command's one-line help is also the description its ``--help`` prints
    (unless it has its own), at every level (``msds fem table``)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {c.dest: c.help for c in action._choices_actions}
            for name, child in action.choices.items():
                if child.description is None:
                    child.description = helps.get(name)
                _describe_commands(child)
