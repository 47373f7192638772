"""The ``msds`` command.

``msds run [SCENARIO] [--backend fmu|native] [--out DIR] [--realtime]``
    Co-simulate a scenario (default: paper Fig. 10, both AMB models) and write the
    time series, ``summary.json`` and figures to DIR (default ``out/<scenario>``);
    ``--realtime`` paces the steps to the wall clock and reports the latencies.
``msds controller-server --port P [--host H] [--scenario SCENARIO] [--key-file K | --insecure]``
    The built-in PID (the scenario's values) behind the UDP link of a scenario's
    ``[units.controller] udp = "H:P"``, until Ctrl-C or SIGTERM; the datagrams are
    authenticated with the key in K (or ``MSDS_UDP_KEY``). ``msds controller-key K``
    writes a new key file (mode 0600).
``msds sweep SCENARIO --param NAME --values ...`` and ``msds paper [FIG ...]``
    Parameter sweeps and the paper's studies (see :mod:`scenarios.cli.sweep_commands`).
``msds sensitivity [SCENARIO] [--axes A ...] [--frequencies F ...] [--amb-model M]``
    Sensitivity functions of the control axes (linear models and stepped-sine
    co-simulation), peak |S| and ISO 14839-3 zone per axis (see
    :mod:`scenarios.cli.sensitivity_command`).
``msds build [--force] [--dest DIR] [--standalone]``
    Build the FMUs into ``build/fmus`` (see :mod:`scenarios.cli.build_command`).
``msds export-ssp [SCENARIO] --out FILE.ssp [--amb-model nmcm|linear]``
    Write the scenario's whole system (its FMUs, the operation signals as an FMU, the
    connections, the parameter values the master sets, the step and stop time) as an
    SSP 1.0 package, to run in another engine (fmpy.ssp, libcosim, ...).
``msds masters [SCENARIO] [--amb-model nmcm|linear] [--force-coupling] [--backend B]``
    The scenario under Gauss-Seidel and Jacobi: verdicts, disk-1 amplitudes at f_i and
    f_o, their deviation from Gauss-Seidel (``--force-coupling`` adds both masters with
    the AMB forces held over a step, the coupling before the interface laws).
``msds integrator [SCENARIO] [--stop-time-s S] [--json]``
    The scenario under the rotor integrator's variants (1, 2, 4 Newmark steps per
    communication step; gamma 0.6 for contrast): verdicts, disk-1 amplitudes, their
    deviation from the default run, and the linear law's exact sampled steady state.
``msds physics [MODEL] [--out DIR]``
    The physics-core report of a model file (default: the reference MSDS): modes,
    closed-loop stability, AMB force laws, a monolithic linear run against the
    frequency-domain steady state. Files go to DIR (default ``out/physics``).
``msds modes [MODEL] [--json]``
    Damped natural frequencies at standstill with linear supports at the AMB nodes.
``msds fem table|check|compare``
    The 2-D FEM of the AMB (see :mod:`scenarios.cli.fem_commands`).

``msds COMMAND --help`` names every option of the command with its unit and its default
(the parser: :mod:`scenarios.cli.parsers`).

Bad input (a model file with an unknown key, a wrong type, a value out of range)
ends with one line naming the file and the field, and exit code 2. ``msds --debug ...``
prints an error's whole traceback chain (its cause) instead of the line.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
from collections.abc import Iterator
from pathlib import Path

from fmus.model_data.model import load_model
from fmus.model_data.records import ModelFileError
from scenarios.cli.error_output import debug_logging, report_error
from scenarios.cli.parsers import build_parser

__all__ = ["build_parser", "main"]


def _modes(args: argparse.Namespace) -> int:
    from rotor_fe.assembly import assemble
    from rotor_fe.modal import modal_analysis

    model = load_model(args.model)
    result = modal_analysis(assemble(model.rotor), 0.0, model.operation.speed_ratio,
                            args.support_stiffness, args.support_damping)
    rows = list(zip(result.frequencies_hz, result.damping_ratios, result.whirl, strict=True))
    if args.count < 1:
        raise ValueError(f"--count {args.count}: expected a number of modes >= 1")
    rows = rows[: args.count]
    if args.json:
        print(json.dumps([{"frequency_hz": float(f), "damping_ratio": float(z), "whirl": w}
                          for f, z, w in rows], indent=2))
        return 0
    print(f"standstill, {args.support_stiffness:g} N/m and {args.support_damping:g} N s/m "
          "at the AMB nodes")
    print(f"{'mode':>4} {'f_d (Hz)':>10} {'zeta':>8}  whirl")
    for k, (f, z, w) in enumerate(rows, 1):
        print(f"{k:>4} {f:>10.3f} {z:>8.4f}  {w}")
    return 0


def _physics(args: argparse.Namespace) -> int:
    from scenarios.runs.results_folder import OpenResultsFolder, set_aside_note
    from scenarios.studies.physics_report import write_physics_report

    model = load_model(args.model)
    t0 = time.perf_counter()
    with OpenResultsFolder(args.out, f"msds physics {model.source}", args.force) as folder:
        if folder.set_aside is not None:
            print(set_aside_note(folder.folder, folder.set_aside))
        summary = write_physics_report(model, args.out)
    u = summary["unbalance"]
    disk1 = str(model.rotor.disk("disk1").node)
    p = u["probes"][disk1]
    st = summary["stability"]
    amb = summary["amb"]
    print(f"model: {model.source}")
    print("modes at standstill (Hz): "
          + ", ".join(f"{m['frequency_hz']:.2f}" for m in summary["modes"]["modes"]))
    print(f"closed loop 100-400 rad/s: continuous stable={st['continuous']['stable']}, "
          f"sampled (h={st['sampled']['step_s']:g} s) stable={st['sampled']['explicit']['stable']}")
    eq4, nmcm = amb["eq4"], amb["nmcm"]
    print(f"AMB at centre: Eq.4 k_i={eq4['k_i_n_a']:.2f} N/A k_s={eq4['k_s_n_m']:.4g} N/m; "
          f"NMCM k_i={nmcm['k_i_n_a']:.2f} N/A k_s={nmcm['k_s_n_m']:.4g} N/m")
    td, fd = p["time_domain_m"], p["sampled_pid"]
    print(f"disk 1 at {u['omega_inner_rad_s']:g} rad/s: time domain x_fi={td['x_fi']:.4g} m, "
          f"x_fo={td['x_fo']:.4g} m; frequency domain (sampled PID) "
          f"x_fi={fd['x_fi']:.4g} m, x_fo={fd['x_fo']:.4g} m")
    print(f"wrote {args.out}/: modes.json stability.json amb.json unbalance.json "
          "capacity_curves.csv capacity_curves.png campbell.png disk1_time_history.png "
          f"({time.perf_counter() - t0:.1f} s)")
    return 0


def _run(args: argparse.Namespace) -> int:
    from scenarios.runs.interruption import StopRequest
    from scenarios.runs.run import run_scenario
    from scenarios.runs.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    out = args.out or Path("out") / scenario.info.name
    with StopRequest().handling_signals() as stop:
        runs = run_scenario(scenario, out, args.backend, show_progress=not args.no_progress,
                            realtime=args.realtime, stop=stop,
                            warn=lambda line: print(f"msds run: warning: {line}",
                                                    file=sys.stderr), force=args.force,
                            notify=lambda line: print(f"msds run: {line}", file=sys.stderr,
                                                      flush=True))
    status = 0
    for run in runs:
        s = run.summary
        verdict = s["verdict"]
        line = (f"{run.amb_model:>6} [{run.backend}]: {verdict['status']}"
                f"{' - ' + verdict['message'] if verdict['status'] != 'stable' else ''}; "
                f"{s['wall_time_s']:.1f} s wall, {s['macro_step_us']:.0f} us per step")
        print(line)
        _print_realtime_and_links(s)
        if "clamped_commands" in s:
            print(f"        warning: {s['clamped_commands']['message']}")
        a = s.get("analysis")
        if a:
            disk1 = a["probes"].get("disk1", {})
            steady = a["steady_state"]
            settled = (f"settled at {steady['settle_time_s']:.2f} s" if steady["settled"]
                       else f"NOT settled ({steady['reason']})")
            m = {k: "not determined" if disk1.get(k) is None else f"{disk1[k]:.3e} m"
                 for k in ("x_fi_m", "x_fo_m", "y_fi_m", "y_fo_m")}  # None: not determined
            print(f"        disk 1: x f_i {m['x_fi_m']}, f_o {m['x_fo_m']}; "
                  f"y f_i {m['y_fi_m']}, f_o {m['y_fo_m']} ({settled})")
        for name, reason in s.get("figures_skipped", {}).items():
            print(f"        warning: {name} not drawn ({reason})")
        machine = s.get("machine_stability")
        if machine and not machine["physical"]:
            print(f"        warning: {machine['note']}")
        if verdict["status"] in ("failed", "controller lost"):
            status = 1
    for run in runs:
        post = run.summary.get("post_processing", {})
        written, every = post.get("written", []), run.summary.get("timeseries", {}).get(
            "csv_every", 1)
        files = ", ".join(
            [f"timeseries.csv{f' (every {every}th row)' * (every > 1)}"] * (
                "timeseries.csv" in written) + ["summary.json", *run.summary.get("figures", [])])
        print(f"wrote {out}/{run.amb_model}/: {files}")
        if "timeseries.npz" in written:
            print(f"wrote {out}/{run.amb_model}/timeseries.npz (the whole record, "
                  f"{run.summary['timeseries']['rows']} rows)")
        if post.get("state") == "aborted":
            print(f"msds run: {post['aborted_by']}: post-processing of {run.amb_model} "
                  f"aborted; missing: {', '.join(post['missing'])} (the summary says so)",
                  file=sys.stderr)
    print(f"wrote {out}/summary.json ({len(runs)} of {len(scenario.info.amb_models)} AMB "
          "models run)")
    if stop.requested:
        reached = runs[-1].summary["simulated_time_s"] if runs else 0.0
        print(f"msds run: {stop.signal_name}: stopped at t = {reached:.6g} s; the recorded "
              f"part is in {out} (verdict interrupted), the models not started were "
              "skipped", file=sys.stderr)
        return stop.exit_status
    return status


def _print_realtime_and_links(summary: dict) -> None:
    """The real-time and UDP-link lines of a run's summary, if it has them."""
    from scenarios.cosim.realtime.pacer import RealTimeReport

    rt = summary.get("realtime")
    if rt:
        report = RealTimeReport(**{k: v for k, v in rt.items() if k != "figure"})
        print(f"        {report.summary_line()}")
        slow = report.slow_line()
        if slow:
            print(f"        {slow}")
    for name, link in summary.get("links", {}).items():
        rtt = link["round_trip_us"]
        times = " / ".join("-" if rtt[q] is None else f"{rtt[q]:.0f}" for q in rtt)
        print(f"        {name} over udp://{link['address']}: sent {link['sent']}, received "
              f"{link['received']}, timeouts {link['timeouts']}, stale {link['stale']}, "
              f"malformed {link['malformed']}, wrong MAC {link['bad_mac']}; round trip "
              f"median/p99/max {times} us")


def _controller_key(args: argparse.Namespace) -> int:
    from scenarios.cosim.udp.link_key import KEY_ENV, NEW_KEY_BYTES, write_key_file

    write_key_file(args.path)
    print(f"wrote {args.path}: a key of {NEW_KEY_BYTES} random bytes (hex), mode 0600; give "
          f"it to both ends (--key-file, udp_key_file, or {KEY_ENV}=\"$(cat {args.path})\")")
    return 0


def _controller_server(args: argparse.Namespace) -> int:
    import signal

    from scenarios.cosim.udp.controller_server import (
        IDLE_MAX_S,
        ControllerResponder,
        ControllerServer,
        ServerSettings,
        exposure_warning,
    )
    from scenarios.cosim.udp.link_key import resolve_key
    from scenarios.runs.scenario_file import load_scenario
    from scenarios.runs.units_setup import server_parameters

    if not 0 < args.idle_s <= IDLE_MAX_S:
        raise ValueError(f"--idle-s {args.idle_s:g}: expected a time in (0, {IDLE_MAX_S:g}] s")
    key = resolve_key(args.key_file, args.insecure, "--insecure")
    scenario = load_scenario(args.scenario)
    values = server_parameters(scenario)

    def log(line: str) -> None:
        print(f"msds controller-server: {line}", file=sys.stderr, flush=True)

    responder = ControllerResponder(values, key, args.idle_s, log)
    try:
        server = ControllerServer(responder, ServerSettings(args.host, args.port))
    except OSError as exc:
        raise ValueError(f"--host {args.host} --port {args.port}: cannot listen there: "
                         f"{exc.strerror or exc}") from None
    previous = {sig: signal.signal(sig, lambda *_: server.stop())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        host, port = server.address
        warning = exposure_warning(host, key is not None)
        if warning:
            log(f"warning: {warning}")
        if key is None:
            log("warning: --insecure: datagrams are not authenticated")
        print(f"msds controller-server: listening on udp://{host}:{port} with the PID of "
              f"{scenario.info.name} (kp {values['kp']:g}, ki {values['ki']:g} 1/s, kd "
              f"{values['kd']:g} s, T_s {values['sample_time']:g} s), "
              f"{'authenticated' if key is not None else 'NOT authenticated'}; Ctrl-C "
              "stops it", flush=True)
        server.serve()
    finally:
        server.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    print(f"msds controller-server: stopped after {responder.summary_line()}", flush=True)
    return 0


def _export_ssp(args: argparse.Namespace) -> int:
    from scenarios.cosim.ssp.engine_runs import read_ssp_info
    from scenarios.runs.scenario_file import load_scenario
    from scenarios.runs.ssp_export import export_ssp

    scenario = load_scenario(args.scenario)
    path = export_ssp(scenario, args.out, args.amb_model, standalone=args.standalone)
    info = read_ssp_info(path)
    amb_model = args.amb_model or scenario.info.amb_models[0]
    print(f"wrote {path}: {len(info.outputs)} components ({', '.join(info.outputs)}), "
          f"AMB model {amb_model}, step {info.step_s:g} s, stop {info.stop_time_s:g} s")
    return 0


def _masters(args: argparse.Namespace) -> int:
    from scenarios.runs.scenario_file import load_scenario
    from scenarios.studies.master_agreement import compare_masters

    scenario = load_scenario(args.scenario)
    models = (args.amb_model,) if args.amb_model else scenario.info.amb_models
    print(f"{scenario.info.name}: disk-1 amplitudes (um) and deviation from the first run")
    for amb_model in models:
        for run in compare_masters(scenario, amb_model, args.backend, args.force_coupling):
            amplitudes = ", ".join(
                f"{k[:-2]} {v * 1e6:.3f} ({run.deviation.get(k, 0.0) * 100:+.4f} %)"
                for k, v in run.amplitudes_m.items())
            print(f"  {amb_model:>6} {run.label:<22} {run.verdict:<17} {amplitudes}; rotor "
                  f"max |diff| {run.max_rotor_difference:.2e} of range, "
                  f"{run.macro_step_us:.0f} us per step")
    return 0


def _integrator(args: argparse.Namespace) -> int:
    from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE
    from scenarios.studies.integrator_check import integrator_check, table_rows

    overrides = {} if args.stop_time_s is None else {
        "simulation.stop_time_s": args.stop_time_s}
    found = integrator_check(args.scenario or DEFAULT_SCENARIO_FILE, overrides)
    print(json.dumps(found, indent=2) if args.json else "\n".join(table_rows(found)))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``msds`` console command."""
    from fmus.build import FMUBuildError
    from fmus.standalone.build import StandaloneBuildError
    from scenarios.cosim.handles.unit_handle import UnitCallError
    from scenarios.runs.results_folder import WRITE_ERRNOS

    args = build_parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # recorded in manifests
    from scenarios.cli.build_command import build_command
    from scenarios.cli.fem_commands import fem_command
    from scenarios.cli.sensitivity_command import sensitivity_command
    from scenarios.cli.sweep_commands import paper_command, sweep_command

    commands = {"run": _run, "build": build_command, "physics": _physics, "modes": _modes,
                "sweep": sweep_command, "paper": paper_command, "export-ssp": _export_ssp,
                "masters": _masters, "integrator": _integrator,
                "controller-server": _controller_server, "controller-key": _controller_key,
                "fem": fem_command, "sensitivity": sensitivity_command}
    with debug_logging(args.debug), _sigterm_as_interrupt():
        try:
            return commands[args.command](args)
        except (ModelFileError, ValueError) as exc:
            report_error(f"msds: error: {exc}", exc, args.debug)
            return 2
        except (FMUBuildError, StandaloneBuildError) as exc:
            report_error(f"msds: error: cannot build the FMUs: {exc}", exc, args.debug)
            return 2
        except UnitCallError as exc:
            report_error(f"msds: error: {exc}", exc, args.debug)
            return 1
        except OSError as exc:  # disk full, read-only file system: one line (D01, X15)
            if exc.errno not in WRITE_ERRNOS:
                raise
            where = f": {exc.filename}" if exc.filename else ""
            report_error(f"msds {args.command}: error: cannot write{where}: "
                         f"{exc.strerror or exc}", exc, args.debug)
            return 2
        except KeyboardInterrupt as exc:
            by = "SIGTERM" if isinstance(exc, _Terminated) else "SIGINT"
            if args.command in ("sweep", "paper"):
                print(f"msds {args.command}: stopped by {by}; every finished point is kept "
                      "in the output's points/ folder, run the same command again to resume",
                      file=sys.stderr)
            else:
                print(f"msds {args.command}: stopped by {by}", file=sys.stderr)
            return 143 if by == "SIGTERM" else 130


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the command is, as Ctrl-C would be."""


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM ends a command as Ctrl-C does (its ``finally`` blocks run: a results
    folder's manifest says it is not complete), exit 143; commands that handle signals
    themselves (``run``, ``build``, ``controller-server``) put their own handler in for
    their duration. Main thread only."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminated(_signum: int, _frame: object) -> None:
        raise _Terminated

    previous = signal.signal(signal.SIGTERM, terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
