"""A scenario run as Python sees it: :func:`run` and the :class:`RunResult` it returns.

``msds run`` from Python::

    from scenarios import load_scenario, run

    result = run(load_scenario("scenarios/fig9_unloaded.toml"), "out/fig9")
    nmcm = result["nmcm"]
    print(nmcm.summary["verdict"]["status"])
    x = nmcm.channel("rotor.x_disk1")          # m, a numpy array
    t = nmcm.t_s                               # s
    frame = nmcm.to_pandas()                   # if pandas is installed

The folder is written as by ``msds run`` (summaries first, then the time series and the
figures; the manifest of :mod:`scenarios.runs.results_manifest`); :attr:`RunResult.files`
lists what was written.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.cosim.master.recorder import TimeSeries
from scenarios.runs.interruption import StopRequest
from scenarios.runs.results_manifest import listed_files
from scenarios.runs.run import ModelRun, run_scenario
from scenarios.runs.scenario_file import Scenario, load_scenario

__all__ = ["ModelResult", "RunResult", "run"]


@dataclass(frozen=True)
class ModelResult:
    """The run of one AMB model: its summary and its record.

    Attributes
    ----------
    amb_model : str
        ``"nmcm"``, ``"linear"`` or ``"fem-map"``.
    backend : str
        ``"native"``, ``"fmu"`` or ``"standalone"``.
    summary : dict
        The model's ``summary.json`` (verdict, settings, analysis; SI units).
    series : TimeSeries
        Every recorded channel (``"<unit>.<variable>"``, SI units in ``series.units``).
    """

    amb_model: str
    backend: str
    summary: dict[str, Any]
    series: TimeSeries

    @property
    def t_s(self) -> np.ndarray:
        """Sample times (s)."""
        return self.series.t_s

    @property
    def channels(self) -> tuple[str, ...]:
        """The recorded channels' names, e.g. ``"rotor.x_disk1"`` (m)."""
        return self.series.names

    def channel(self, name: str) -> np.ndarray:
        """The samples of channel ``name`` (SI unit: ``unit(name)``); ``KeyError`` lists
        the recorded ones."""
        return self.series.channel(name)

    def unit(self, name: str) -> str:
        """The SI unit of channel ``name`` (``"m"``, ``"A"``, ``"N"`` ...)."""
        self.series.channel(name)  # a KeyError naming the recorded channels
        return self.series.units[self.series.names.index(name)]

    def to_pandas(self) -> Any:
        """The record as a ``pandas.DataFrame`` indexed by ``t_s``, one column per channel.

        pandas is not a dependency: it is imported here, and its absence is one
        ``ImportError`` line saying so.
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("ModelResult.to_pandas needs pandas, which msds does not "
                              "install: pip install pandas") from None
        frame = pd.DataFrame(self.series.values, columns=list(self.series.names),
                             index=pd.Index(self.series.t_s, name="t_s"))
        frame.attrs["units"] = dict(zip(self.series.names, self.series.units, strict=True))
        return frame


@dataclass(frozen=True)
class RunResult:
    """What :func:`run` did: each AMB model's result and the folder it wrote.

    Attributes
    ----------
    out_dir : Path
        The results folder.
    models : dict of str to ModelResult
        By AMB model, in the order they ran (a model not started after an interrupt is
        absent).
    interrupted : bool
        True if a signal (or ``stop``) ended the run early.
    """

    out_dir: Path
    models: dict[str, ModelResult]
    interrupted: bool = False

    def __getitem__(self, amb_model: str) -> ModelResult:
        """The run of ``amb_model``; a ``KeyError`` line names the models that ran."""
        try:
            return self.models[amb_model]
        except KeyError:
            raise KeyError(f"no run of AMB model {amb_model!r}; ran: "
                           f"{', '.join(self.models) or 'none'}") from None

    def __iter__(self) -> Iterator[ModelResult]:
        """The models' results, in the order they ran."""
        return iter(self.models.values())

    @property
    def summary(self) -> dict[str, dict[str, Any]]:
        """The folder's ``summary.json``: each model's summary by AMB model."""
        return {name: m.summary for name, m in self.models.items()}

    @property
    def files(self) -> list[Path]:
        """Every file written (from the folder's manifest), as paths."""
        return listed_files(self.out_dir)


def _model_result(run_: ModelRun) -> ModelResult:
    return ModelResult(run_.amb_model, run_.backend, run_.summary, run_.result.series)


def run(scenario: Scenario | str | Path | None, out_dir: str | Path | None = None, *,
        backend: str | None = None, progress: bool = False, force: bool = False,
        stop: StopRequest | None = None) -> RunResult:
    """Run every AMB model of a scenario and write its results folder, as ``msds run``.

    Parameters
    ----------
    scenario : Scenario, path or None
        A scenario (:func:`~scenarios.runs.scenario_file.load_scenario`), its file, or
        None for the default (paper Fig. 10).
    out_dir : path, optional
        The results folder (default ``out/<scenario name>``); refused in one
        ``ValueError`` line if it holds files msds did not write, unless ``force``.
    backend : str, optional
        How the units run: ``"fmu"``, ``"standalone"`` or ``"native"`` (default: the
        scenario's ``simulation.backend``).
    progress : bool
        Show a progress bar on stderr.
    force : bool
        Write even into a folder holding files msds did not write (it is kept, renamed).
    stop : StopRequest, optional
        Lets the caller (a signal handler, another thread) end the run after a step.

    Returns
    -------
    RunResult
        Each AMB model's summary and record (time in s, channels in SI units) and the
        folder; ``interrupted`` if ``stop`` ended it early.

    Raises
    ------
    ModelFileError, ValueError
        One line, before anything runs: a bad scenario or model file, an output
        folder that is a file, busy, not writable, or holds files msds did not write.
    FMUBuildError
        The FMUs of the ``fmu`` backend cannot be built.

    Examples
    --------
    A run of paper Fig. 9 (3 s simulated per AMB model), disk 1's horizontal
    displacement (m) over time (s):

    >>> from scenarios import run
    >>> result = run("scenarios/fig9_unloaded.toml", "out/fig9")  # doctest: +SKIP
    >>> nmcm = result["nmcm"]  # doctest: +SKIP
    >>> t, x = nmcm.t_s, nmcm.channel("rotor.x_disk1")  # doctest: +SKIP
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    out = Path(out_dir) if out_dir is not None else Path("out") / scenario.info.name
    runs = run_scenario(scenario, out, backend, show_progress=progress, stop=stop,
                        force=force)
    return RunResult(out, {r.amb_model: _model_result(r) for r in runs},
                     interrupted=stop is not None and stop.requested)
