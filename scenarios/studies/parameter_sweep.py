"""One scenario field swept over values, for every AMB model: ``msds sweep`` and
:func:`sweep` of the public API.

Each point (a value, an AMB model) is a run reduced to a record
(:func:`~scenarios.sweeps.point.run_point`) written to ``out_dir/points/<key>.json`` as
soon as it ends, so a sweep resumes where it stopped; then ``results.csv``,
``results.json`` and the waterfall and component figures
(:func:`~scenarios.studies.paper_results.sweep_figures`). The folder is an
:class:`~scenarios.runs.results_folder.OpenResultsFolder`: a folder of the user's is
refused, a second sweep into it at once too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from scenarios.runs.results_folder import OpenResultsFolder
from scenarios.runs.scenario_file import load_scenario
from scenarios.studies.paper_results import sweep_figures, sweep_table_columns
from scenarios.studies.paper_tasks import paper_task
from scenarios.sweeps.engine import PointSpec, run_points, write_results_json, write_results_table
from scenarios.sweeps.point import point_key, point_payload, scenario_digest, scenario_with

__all__ = ["SweepResult", "sweep"]


@dataclass(frozen=True)
class SweepResult:
    """What :func:`sweep` did.

    Attributes
    ----------
    out_dir : Path
        The sweep's folder.
    records : dict of str to dict
        Every point's record by key (``"<param>=<value>__<model>"``), in sweep order:
        ``status`` (``ok`` / ``failed``), ``payload`` (the overrides, model), ``result``
        (verdict, amplitudes in m, components, current peaks in A) or ``error``.
    ran, skipped : int
        Points run now, and taken from ``points/`` on disk.
    failed : list of str
        Keys of the failed points.
    earlier : int
        Points of an earlier version of the scenario or code, set aside.
    figures : list of Path
        The figures written.
    set_aside : Path or None
        Where ``force`` kept a folder of the user's.
    """

    out_dir: Path
    records: dict[str, dict[str, Any]]
    ran: int
    skipped: int
    failed: list[str]
    earlier: int
    figures: list[Path] = field(default_factory=list)
    set_aside: Path | None = None

    @property
    def table(self) -> Path:
        """``results.csv``: one row per point."""
        return self.out_dir / "results.csv"


def sweep(scenario_file: str | Path, param: str, values: Sequence[Any], *,
          models: Sequence[str] | None = None, out_dir: str | Path | None = None,
          workers: int | None = None, scheduler: Any = None, backend: str = "native",
          progress: bool = False, force: bool = False, command: str = "") -> SweepResult:
    """Sweep the scenario field ``param`` over ``values`` for each AMB model.

    Parameters
    ----------
    scenario_file : path
        The scenario TOML.
    param : str
        A dotted scenario field, e.g. ``"load.force_n"`` (N), ``"controller.kp"``.
    values : sequence
        Its values, in the field's SI unit.
    models : sequence of str, optional
        AMB models (default: the scenario's ``amb_models``).
    out_dir : path, optional
        Default ``out/sweep_<scenario>_<param>``.
    workers : int, optional
        Local worker processes (default: one per core).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (or client) to run the points on instead.
    backend : {"native", "fmu"}
        How each point's units run: in process (default) or as the pythonfmu FMUs.
    progress : bool
        A progress bar on stderr.
    force : bool
        Set a folder holding files msds did not write aside instead of refusing it.
    command : str
        The command line recorded in the folder's manifest.

    Returns
    -------
    SweepResult
        Every point's record (amplitudes in m, currents in A), the counts of points
        run, resumed and failed, ``results.csv`` and the figures.

    Raises
    ------
    ValueError
        One line, before any point runs: a bad field name or value, an output folder
        that is a file, busy, not writable, or holds files msds did not write.

    Examples
    --------
    The static load on disk 1 from 0 to 300 N, 4 values, the scenario's AMB models:

    >>> from scenarios import sweep
    >>> done = sweep("scenarios/fig10_loaded.toml", "load.force_n", [0, 100, 200, 300],
    ...              out_dir="out/load_sweep")  # doctest: +SKIP
    >>> done.table  # doctest: +SKIP
    PosixPath('out/load_sweep/results.csv')
    """
    scenario = load_scenario(scenario_file)
    values = list(values)
    for v in values:  # refuse a bad name or value before anything runs
        scenario_with(scenario, {param: v})
    models = tuple(models or scenario.info.amb_models)
    digest = scenario_digest(scenario_file)
    points = []
    for m in models:
        for v in values:
            payload = point_payload(scenario_file, {param: v}, m, backend, digest=digest)
            payload["kind"] = "point"
            points.append(PointSpec(point_key({param: v}, m), payload))
    out = Path(out_dir) if out_dir is not None else \
        Path("out") / f"sweep_{scenario.info.name}_{param}"
    folder = OpenResultsFolder(out, command or f"msds sweep {scenario_file} --param {param}",
                               force, folders=("points",), scenario_digest=digest)
    with folder:
        outcome = run_points(points, paper_task, out, workers=workers, scheduler=scheduler,
                             progress=progress, label=f"sweep {param}")
        records = {p.key: outcome.records[p.key] for p in points}
        write_results_table(records, out / "results.csv", sweep_table_columns)
        write_results_json(records, out / "results.json")
        figures = sweep_figures(list(records.values()), param, models, out)
    return SweepResult(out, records, outcome.ran, outcome.skipped, list(outcome.failed),
                       outcome.earlier, list(figures), folder.set_aside)
