"""One scenario, end to end: open the units, run the master, judge, write the results.

For each AMB model of the scenario, :func:`run_scenario` writes into
``<out>/<amb_model>/``:

- ``timeseries.csv``: every recorded channel (``unit.variable (unit)``), every row up
  to :data:`~scenarios.runs.post_processing.CSV_ROW_LIMIT` rows, every k-th row of a
  longer record (``timeseries`` in the summary says k);
- ``timeseries.npz``: the whole record, binary (:mod:`scenarios.runs.post_processing`);
- ``summary.json``: settings, verdict, steady-state amplitudes, the disk-1
  components m f_o ± n f_i, current peaks, k_i and k_s of each AMB, wall time, the
  ISO 14839-2 zone of each AMB (``iso14839_2``: peak displacement over the steady
  window against the touchdown clearance C_min, and over the whole run beside it);
  whether the scenario's machine is stable, behind the board's hold and with one
  sample of delay, and whether the run is stable for that reason
  (``machine_stability``, :mod:`scenarios.runs.machine_stability`);
- the figures of :func:`scenarios.analysis.run_figures.write_run_figures`;
- with ``realtime``: ``realtime_latency.png`` and the pacing figures in the summary
  (``realtime``: steps, misses, computation and lateness percentiles, the set-up step);

and ``<out>/summary.json`` with one entry per model. A unit over UDP adds its link
counters and round-trip times to the summary (``links``); an external controller's
commands beyond the current limit, clamped by the master, are counted and named
(``clamped_commands``). What was computed before
a touchdown, a failure or an interruption is written too. The summaries are written
first (what ran, the verdict, ``stopped_by_signal``), before the analysis; then the
post-processing, which a signal aborts at once (the second Ctrl-C of an interrupted
run): the summary then says ``post_processing.state = "aborted"`` and which steps are
``missing``. The folder is replaced whole at the end (never a mix of two runs).
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from amb_nmcm.capacity import BearingCapacityCurves
from fmus.model_data.model import MSDSModel, load_model
from scenarios.cosim.master.co_simulation import CoSimulation, MasterResult, MasterSettings
from scenarios.cosim.realtime.pacer import (
    RealTimePacer,
    RealTimeReport,
    RealTimeSettings,
    paused_gc,
)
from scenarios.cosim.system.description import SystemDescription, load_system
from scenarios.cosim.udp.controller_handle import UDPControllerHandle
from scenarios.runs.interruption import PostProcessingAborted, StopRequest
from scenarios.runs.machine_stability import machine_stability
from scenarios.runs.post_processing import CSV_ROW_LIMIT, PostProcessingLog, write_timeseries
from scenarios.runs.results_folder import (
    WRITE_ERRNOS,
    ResultsFolder,
    set_aside_note,
    write_failure,
)
from scenarios.runs.run_summary import add_analysis, base_summary, summarise
from scenarios.runs.scenario_digest import scenario_digest
from scenarios.runs.scenario_file import Scenario
from scenarios.runs.units_setup import (
    build_needed_fmus,
    check_fmu_files,
    check_udp_addresses,
    close_all,
    controller_parameters,
    open_units,
    operation_signals,
)

__all__ = ["ModelOutcome", "ModelRun", "add_analysis", "base_summary", "prepare", "run_model",
           "run_scenario", "simulate", "summarise"]


@dataclass(frozen=True)
class ModelRun:
    """A finished run of one AMB model."""

    amb_model: str
    backend: str
    result: MasterResult
    summary: dict[str, Any]


def prepare(scenario: Scenario) -> tuple[MSDSModel, SystemDescription]:
    """The model and the system description (with the scenario's unit replacements)."""
    model = load_model(scenario.model_path())
    system = load_system(scenario.system_path()).replace_units(scenario.units)
    return model, system


def master_settings(scenario: Scenario, model: MSDSModel) -> MasterSettings:
    """The master's settings for a scenario."""
    sim = scenario.simulation
    return MasterSettings(
        step_s=sim.step_s, n_steps=sim.n_steps, record_every=sim.record_every,
        coupling=sim.coupling, order=sim.order,
        clearance_m=sim.touchdown_clearance_ratio * model.amb.air_gap_m,
        current_limit_a=controller_parameters(model, scenario).current_limit_a,
        saturation_hold_s=sim.saturation_hold_s,
    )


def _stiffness(handles: dict[str, Any], system: SystemDescription) -> dict[str, dict[str, float]]:
    found = {}
    for name, spec in system.units.items():
        if spec.role != "amb":
            continue
        handle = handles[name]
        if "k_i" in handle.variables and "k_s" in handle.variables:
            found[name] = {"k_i_n_a": float(handle.get_value("k_i")),
                           "k_s_n_m": float(handle.get_value("k_s"))}
    return found


@dataclass(frozen=True)
class ModelOutcome:
    """What one run of an AMB model gives besides the series.

    Attributes
    ----------
    result : MasterResult
    stiffness : dict
        k_i (N/A) and k_s (N/m) at the centre of each AMB unit that reports them.
    links : dict
        Per unit over UDP: its counters and round-trip times (µs), JSON-ready.
    realtime : RealTimeReport or None
        The pacing of a real-time run.
    pacer : RealTimePacer or None
        Its per-step records (computation, lateness).
    """

    result: MasterResult
    stiffness: dict[str, dict[str, float]]
    links: dict[str, dict[str, Any]]
    realtime: RealTimeReport | None = None
    pacer: RealTimePacer | None = None


def simulate(scenario: Scenario, amb_model: str, backend: str, model: MSDSModel,
             system: SystemDescription, progress: Any = None, fmu_dir: Path | None = None,
             realtime: RealTimeSettings | None = None,
             stop: StopRequest | None = None) -> ModelOutcome:
    """Run one AMB model, paced to the wall clock if ``realtime``; the units are always
    freed.

    Parameters
    ----------
    realtime : RealTimeSettings, optional
        Pace the steps (:class:`~scenarios.cosim.realtime.pacer.RealTimePacer`); the cyclic
        garbage collector is paused for the run.
    stop : StopRequest, optional
        A stop request (a signal) ends the run after the present step, verdict
        ``interrupted``.
    """
    handles = open_units(system, scenario, model, amb_model, backend, fmu_dir)
    pacer = None if realtime is None else RealTimePacer(realtime, scenario.simulation.n_steps)
    try:
        cosim = CoSimulation(system, handles, operation_signals(scenario, model),
                             master_settings(scenario, model))
        watch = contextlib.ExitStack()
        if stop is not None:
            watch.enter_context(stop.watching(cosim.request_stop))
            if pacer is not None:
                watch.enter_context(stop.watching(pacer.request_stop))
        with watch, paused_gc() if pacer is not None else contextlib.nullcontext():
            result = cosim.run(progress, pacer)
        stiffness = _stiffness(handles, system) if result.verdict.status != "failed" else {}
        links = {name: h.report() for name, h in handles.items()
                 if isinstance(h, UDPControllerHandle)}
    finally:
        close_all(handles)
    return ModelOutcome(result, stiffness, links, None if pacer is None else pacer.report(),
                        pacer)


def run_model(scenario: Scenario, amb_model: str, backend: str, model: MSDSModel,
              system: SystemDescription, progress: Any = None,
              fmu_dir: Path | None = None) -> tuple[MasterResult, dict[str, dict[str, float]]]:
    """Run one AMB model (:func:`simulate`, not paced); the units are always freed.

    Returns
    -------
    result : MasterResult
    stiffness : dict
        k_i (N/A) and k_s (N/m) at the centre of each AMB unit that reports them.
    """
    outcome = simulate(scenario, amb_model, backend, model, system, progress, fmu_dir)
    return outcome.result, outcome.stiffness


def run_scenario(scenario: Scenario, out_dir: Path, backend: str | None = None,
                 show_progress: bool = True, fmu_dir: Path | None = None,
                 realtime: bool = False, stop: StopRequest | None = None,
                 warn: Callable[[str], None] | None = None,
                 force: bool = False,
                 notify: Callable[[str], None] | None = None) -> list[ModelRun]:
    """Run every AMB model of a scenario and write the results (see module docstring).

    The run is written aside and replaces ``out_dir`` whole at the end
    (:class:`~scenarios.runs.results_folder.ResultsFolder`). Per model the summary is
    written first, then the time series and the figures (a figure that cannot be
    drawn is skipped with a warning, named in the summary's ``figures_skipped``).
    ``realtime``: pace each run's steps to the wall clock at h (one run after the
    other). ``stop``: a signal ends the present run after its step (verdict
    ``interrupted``, what was computed is written) and starts no further one.
    ``warn``: called with each line of
    :func:`~scenarios.runs.plausibility.plausibility_warnings` before the runs; an
    analysis window too short for the scenario's speeds is refused before them
    (:func:`~scenarios.runs.plausibility.check_before_run`), and so is a controller
    ``current_limit`` parameter other than ``controller.current_limit_a``.
    ``force``: write even if ``out_dir`` holds files msds did not write (else
    :class:`~scenarios.runs.results_folder.ForeignFolderError` before anything runs);
    that folder is then kept, renamed, and ``warn`` says where.

    Raises
    ------
    ValueError
        Before anything runs: ``out_dir`` foreign, busy (another command writes it), a
        file, the current folder or not writable. After:
        :class:`~scenarios.runs.results_folder.ResultsWriteError` if the results could
        not be written (disk full, read-only); an earlier run in ``out_dir`` stays.
    ``notify``: called with one line when a run's post-processing starts after an
    interruption or on a record longer than
    :data:`~scenarios.runs.post_processing.CSV_ROW_LIMIT` rows (a second signal then
    aborts it: the summary says so and what is missing).
    """
    from amb_nmcm.capacity import bearing_capacity_curves
    from scenarios.runs.plausibility import check_before_run, plausibility_warnings

    backend = backend or scenario.simulation.backend
    digest = scenario_digest(scenario.source) if Path(scenario.source).is_file() else None
    # a folder of the user's, or one another command writes, is refused before anything
    folder = ResultsFolder(out_dir, f"msds run {scenario.source}", force, digest)
    runs: list[ModelRun] = []
    try:
        model, system = prepare(scenario)
        check_before_run(scenario, model)  # a too-short window, a second current limit
        for line in plausibility_warnings(scenario, model) if warn is not None else ():
            warn(line)
        build_needed_fmus(system, backend, fmu_dir)
        check_fmu_files(system, scenario)  # a bad FMU is refused before anything is written
        check_udp_addresses(system, scenario, warn)  # and so is a bad UDP address (or key)
        setting = _RunSetting(scenario, model, system, backend, show_progress, fmu_dir,
                              RealTimeSettings(scenario.simulation.step_s) if realtime
                              else None, stop, bearing_capacity_curves(model.amb),
                              notify)
        for amb_model in scenario.info.amb_models:
            if stop is not None and stop.requested:
                break
            runs.append(_run_one(setting, amb_model, folder.work, runs))
    except BaseException as exc:
        if isinstance(exc, OSError) and exc.errno in WRITE_ERRNOS:
            folder.discard()  # a half-written run is no record: the old folder stays
            raise write_failure(out_dir, exc, "nothing was replaced (an earlier run there "
                                "is as it was)") from exc
        if not runs:
            folder.discard()
            raise
        _commit(folder, warn)  # the finished models are a true record of their own
        raise
    _commit(folder, warn)
    return runs


def _commit(folder: ResultsFolder, warn: Callable[[str], None] | None) -> None:
    folder.commit()
    note = set_aside_note(folder.final, folder.set_aside)
    if note is not None and warn is not None:
        warn(note)


@dataclass(frozen=True)
class _RunSetting:
    """What every AMB model's run of one :func:`run_scenario` call shares."""

    scenario: Scenario
    model: MSDSModel
    system: SystemDescription
    backend: str
    show_progress: bool
    fmu_dir: Path | None
    pacing: RealTimeSettings | None
    stop: StopRequest | None
    curves: BearingCapacityCurves  # of the model's AMB, drawn in force_current.png
    notify: Callable[[str], None] | None = None  # a line when a long post-processing starts


def _run_one(setting: _RunSetting, amb_model: str, out_dir: Path,
             done: list[ModelRun]) -> ModelRun:
    """One AMB model into ``out_dir/<amb_model>``: the summary first (what ran, the
    verdict, the signal that stopped it), then the post-processing, abortable by a
    signal (:meth:`~scenarios.runs.interruption.StopRequest.aborting_post_processing`),
    then the summary again with how the post-processing went."""
    from scenarios.runs.progress import progress_bar

    scenario, model, backend, stop = setting.scenario, setting.model, setting.backend, \
        setting.stop
    pacing = setting.pacing
    label = f"{scenario.info.name} [{amb_model}, {backend}{', real time' * bool(pacing)}]"
    with progress_bar(scenario.simulation.n_steps, label, setting.show_progress) as bar:
        outcome = simulate(scenario, amb_model, backend, model, setting.system, bar.update_to,
                           setting.fmu_dir, pacing, stop)
        bar.update_to(outcome.result.steps)
    signals_so_far = len(stop.received) if stop is not None else 0
    result = outcome.result
    summary = base_summary(scenario, model, amb_model, backend, result, outcome.stiffness)
    if stop is not None and stop.requested:
        summary["stopped_by_signal"] = stop.signal_name
    folder = out_dir / amb_model
    folder.mkdir(parents=True, exist_ok=True)
    if outcome.links:
        summary["links"] = outcome.links
    if outcome.realtime is not None:
        summary["realtime"] = outcome.realtime.to_dict()
    summary["figures"] = []
    run = ModelRun(amb_model, backend, result, summary)
    steps = ["analysis", "machine_stability", *(["realtime_figure"] * bool(outcome.pacer)),
             "timeseries", "figures"]
    log = PostProcessingLog(summary, steps)
    _write_summaries(folder, out_dir, [*done, run])  # before anything else
    if setting.notify is not None and (stop is not None and stop.requested
                                       or result.series.t_s.size > CSV_ROW_LIMIT):
        setting.notify(f"post-processing {amb_model} ({result.series.t_s.size} rows; "
                       f"{folder / 'summary.json'} written; Ctrl-C again aborts it)")
    watch = (stop.aborting_post_processing(signals_so_far) if stop is not None
             else contextlib.nullcontext())
    try:
        with watch:
            _post_process(setting, outcome, summary, folder, log,
                          lambda: _write_summaries(folder, out_dir, [*done, run]))
    except PostProcessingAborted as abort:
        log.aborted(abort.signal_name, folder)
    else:
        log.complete(folder)
    _write_summaries(folder, out_dir, [*done, run])
    return run


def _post_process(setting: _RunSetting, outcome: ModelOutcome, summary: dict[str, Any],
                  folder: Path, log: PostProcessingLog,
                  write_summaries: Callable[[], None]) -> None:
    """The steps of :func:`_run_one` after the first summary, each logged when done."""
    from scenarios.analysis.realtime_figure import FIGURE_NAME, plot_realtime_latency
    from scenarios.analysis.run_figures import write_run_figures

    scenario, model, result = setting.scenario, setting.model, outcome.result
    analysis = add_analysis(summary, scenario, model, result)
    log.finished("analysis")
    write_summaries()  # the numbers before the files
    summary["machine_stability"] = machine_stability(scenario, model)
    log.finished("machine_stability")
    skipped: dict[str, str] = {}
    if outcome.realtime is not None and outcome.pacer is not None:
        paced = slice(len(outcome.realtime.setup_us), outcome.pacer.steps)
        try:
            plot_realtime_latency(outcome.pacer.computation_ns[paced],
                                  outcome.pacer.lateness_ns[paced], outcome.realtime,
                                  folder / FIGURE_NAME)
            summary["realtime"]["figure"] = FIGURE_NAME
            summary["figures"].append(FIGURE_NAME)
        except (ValueError, OverflowError) as exc:
            skipped[FIGURE_NAME] = f"{type(exc).__name__}: {exc}"
        log.finished("realtime_figure")
    summary["timeseries"] = write_timeseries(result.series, folder)
    log.finished("timeseries")
    if analysis is not None:
        figures = write_run_figures(
            result.series, analysis, folder, capacity_curves=setting.curves,
            clearance_m=scenario.simulation.touchdown_clearance_ratio * model.amb.air_gap_m,
            current_limit_a=summary["controller"]["current_limit_a"], skipped=skipped)
        summary["figures"] = [p.name for p in figures] + summary["figures"]
    log.finished("figures")
    if skipped:
        summary["figures_skipped"] = skipped


def _write_summaries(folder: Path, out_dir: Path, runs: list[ModelRun]) -> None:
    """The model's ``summary.json`` and the scenario's (every model run so far)."""
    (folder / "summary.json").write_text(json.dumps(runs[-1].summary, indent=2))
    combined = {r.amb_model: r.summary for r in runs}
    (out_dir / "summary.json").write_text(json.dumps(combined, indent=2))
