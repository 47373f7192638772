"""The sensitivity study from Python: :func:`sensitivity` of the public API, which
``msds sensitivity`` calls.

It runs :func:`~scenarios.studies.sensitivity_run.run_sensitivity` (the linear models'
S of each control axis, and unless ``model_only`` the stepped-sine co-simulation) into
a results folder and returns a :class:`SensitivityResult`: the per-axis peaks (dB) and
ISO 14839-3 zones of the table ``sensitivity.json`` holds, the linear models'
sensitivity functions as numpy arrays, and the files written::

    from scenarios import SensitivitySettings, sensitivity

    found = sensitivity("scenarios/fig9_unloaded.toml", "out/fig9_sensitivity",
                        SensitivitySettings(axes=("x_amb1", "y_amb1")), model_only=True)
    found.zones()                          # {"x_amb1": "A", "y_amb1": "A"}
    f = found.frequency_hz("machine")      # Hz
    s = found.magnitude("x_amb1", "machine")  # |S|, -
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from controller.sensitivity import SensitivityFunctions
from scenarios.runs.results_manifest import listed_files
from scenarios.runs.scenario_file import DEFAULT_SCENARIO_FILE, load_scenario
from scenarios.studies.sensitivity_run import run_sensitivity
from scenarios.studies.sensitivity_study import SensitivitySettings

__all__ = ["MODELS", "SensitivityResult", "sensitivity"]

#: The peaks a :class:`SensitivityResult` gives, by the name the table uses: the three
#: linear models (``machine`` rates the axis) and the stepped-sine ``measured`` points.
MODELS = ("machine", "machine_delay", "cosim_model", "measured")


@dataclass(frozen=True)
class SensitivityResult:
    """What :func:`sensitivity` found and wrote.

    Attributes
    ----------
    out_dir : Path
        The results folder (``sensitivity.json``, ``sensitivity.png``, ``points/``).
    summary : dict
        ``sensitivity.json`` as written: the settings, the zone table, the closed-loop
        spectral radii, the linear models' S on their grid, the measured points, the
        wall times (SI units; dB for magnitudes, Hz for frequencies).
    functions : dict of str to SensitivityFunctions
        The linear models' sensitivity functions by name (``machine``,
        ``machine_delay``, ``cosim_model``): complex S of each axis over
        ``frequency_hz`` (Hz), the closed-loop poles and spectral radius.
    set_aside : Path or None
        Where ``force`` kept a folder of the user's.
    """

    out_dir: Path
    summary: dict[str, Any]
    functions: dict[str, SensitivityFunctions] = field(default_factory=dict)
    set_aside: Path | None = None

    @property
    def axes(self) -> tuple[str, ...]:
        """The control axes of the study, in order (``x_amb1`` ... ``y_amb3``)."""
        return tuple(row["axis"] for row in self.summary["table"])

    @property
    def table(self) -> list[dict[str, Any]]:
        """The zone table: per axis the peak |S| (``<model>_peak_db``, dB), its frequency
        (``<model>_peak_hz``, Hz) and zone (``<model>_zone``) for each of
        :data:`MODELS` that was computed, and ``zone``, the axis's rating."""
        return self.summary["table"]

    def _column(self, model: str, suffix: str) -> dict[str, Any]:
        if model not in MODELS:
            raise ValueError(f"model: expected one of {', '.join(MODELS)}, got {model!r}")
        key = f"{model}_{suffix}"
        return {row["axis"]: row[key] for row in self.table if row.get(key) is not None}

    def peaks_db(self, model: str = "machine") -> dict[str, float]:
        """Peak |S| of each axis (dB) from one of :data:`MODELS`; ``measured``: the
        largest measured point, only the axes with one (none with ``model_only``)."""
        return self._column(model, "peak_db")

    def peak_frequencies_hz(self, model: str = "machine") -> dict[str, float]:
        """The frequency of each axis's peak |S| (Hz) from one of :data:`MODELS`."""
        return self._column(model, "peak_hz")

    def zones(self, model: str = "machine") -> dict[str, str]:
        """The ISO 14839-3 zone (``"A"`` ... ``"D"``) of each axis's peak from one of
        :data:`MODELS`; the default, the machine's, is the axis's rating."""
        return self._column(model, "zone")

    def _functions(self, model: str) -> SensitivityFunctions:
        try:
            return self.functions[model]
        except KeyError:
            raise ValueError(f"model: expected one of {', '.join(self.functions)}, got "
                             f"{model!r}") from None

    def frequency_hz(self, model: str = "machine") -> np.ndarray:
        """The frequency grid of a linear model's S (Hz), increasing."""
        return self._functions(model).frequency_hz

    def magnitude(self, axis: str, model: str = "machine") -> np.ndarray:
        """|S| of one axis (-) over :meth:`frequency_hz` of the same linear model."""
        return np.abs(self._functions(model).axis(axis))

    def magnitude_db(self, axis: str, model: str = "machine") -> np.ndarray:
        """20 log10 |S| of one axis (dB) over :meth:`frequency_hz`."""
        return 20.0 * np.log10(self.magnitude(axis, model))

    @property
    def files(self) -> list[Path]:
        """Every file written (from the folder's manifest), as paths."""
        return listed_files(self.out_dir)


def sensitivity(scenario_file: str | Path | None = None, out_dir: str | Path | None = None,
                settings: SensitivitySettings | None = None, *, model_only: bool = False,
                workers: int | None = None, scheduler: Any = None, progress: bool = False,
                force: bool = False) -> SensitivityResult:
    """The sensitivity functions of a scenario's control axes and their ISO 14839-3 zones.

    The linear models (the machine behind a zero-order hold, the machine with one sample
    of delay, the co-simulation's Newmark model) and, unless ``model_only``, the
    stepped-sine co-simulation (one sweep point per axis and frequency), as
    ``msds sensitivity``; the folder is replaced whole when the study ends.

    Parameters
    ----------
    scenario_file : path, optional
        The scenario TOML (default: ``scenarios/fig10_loaded.toml``, paper Fig. 10).
    out_dir : path, optional
        The results folder (default: ``out/<scenario name>_sensitivity``).
    settings : SensitivitySettings, optional
        What is measured and how: ``axes``, ``frequencies_hz`` (Hz), ``amplitude_m``
        (m), ``amb_model``, ``omega_inner_rad_s`` (rad/s), ``backend`` ... (default:
        ``SensitivitySettings()``: all six axes, the default stepped-sine grid 10 Hz to
        4 kHz, 1e-7 m, the linear law, the scenario's speed).
    model_only : bool
        Only the linear models, no co-simulation (seconds instead of minutes).
    workers : int, optional
        Local worker processes of the measured points (default: one per core).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (or client) to run the points on instead.
    progress : bool
        A progress bar on stderr.
    force : bool
        Set a folder holding files msds did not write aside instead of refusing it.

    Returns
    -------
    SensitivityResult
        The peaks (dB), zones and linear sensitivity functions, and the folder.

    Raises
    ------
    ValueError
        One line, before anything runs: a bad scenario file, a frequency outside
        (0, Nyquist) of the controller's sample time, an amplitude that saturates the
        control current, a measured study of a scenario not coupled Gauss-Seidel, or an
        ``out_dir`` that is busy or holds files msds did not write (unless ``force``).

    Examples
    --------
    >>> from scenarios import SensitivitySettings, sensitivity
    >>> found = sensitivity("scenarios/fig9_unloaded.toml", "out/fig9_sensitivity",
    ...                     SensitivitySettings(axes=("x_amb1",)), model_only=True)
    >>> sorted(found.zones())
    ['x_amb1']
    >>> found.frequency_hz().shape == found.magnitude("x_amb1").shape
    True
    """
    scenario_file = Path(scenario_file) if scenario_file is not None else DEFAULT_SCENARIO_FILE
    settings = settings if settings is not None else SensitivitySettings()
    if not isinstance(settings, SensitivitySettings):
        raise TypeError(f"settings: expected a SensitivitySettings, got "
                        f"{type(settings).__name__}")
    if out_dir is None:
        out_dir = Path("out") / f"{load_scenario(scenario_file).info.name}_sensitivity"
    outcome = run_sensitivity(scenario_file, Path(out_dir), settings, workers=workers,
                              scheduler=scheduler, progress=progress, measure=not model_only,
                              force=force)
    return SensitivityResult(outcome.folder, outcome.summary, dict(outcome.linear),
                             outcome.set_aside)
