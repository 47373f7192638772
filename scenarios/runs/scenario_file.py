"""Scenario files: what to run, for how long, with what coupling, and how to judge it.

A scenario (TOML, e.g. ``scenarios/fig10_loaded.toml``, the default) has the tables

``[scenario]``    name, description, the model file, the system description, the AMB
                  models to run (each is one run);
``[operation]``   speed (a constant or a linear run-up) and speed ratio;
``[load]``        the static disk load and its ramp;
``[controller]``  overrides of the model's PID gains and the sample time;
``[simulation]``  communication step, stop time, output interval, coupling, order,
                  rotor sub-steps, Newmark settings, touchdown and saturation limits;
``[analysis]``    steady-state judgement and fit (:class:`SteadyStateSettings`);
``[injection]``   a sine injected at one controller axis's summing point (ISO 14839-3
                  sensitivity measurement, :class:`InjectionSettings`); none by default;
``[units.<name>]`` optional replacements of the system's units (another FMU, a
                  variable-name mapping, explicit parameters).

Every key is checked: an unknown key, a wrong type or a bad value is one line
naming the file and the field (:class:`~fmus.model_data.records.ModelFileError`).
Paths are relative to the scenario file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from amb_nmcm.parameters import MODELS
from fmus.model_data.records import ModelFileError, build_record, read_toml
from scenarios.analysis.steady_state import SteadyStateSettings
from scenarios.cosim.system.description import UnitSpec, unit_spec

__all__ = [
    "DEFAULT_SCENARIO_FILE",
    "ControllerSettings",
    "InjectionSettings",
    "LoadSettings",
    "OperationSettings",
    "Scenario",
    "ScenarioInfo",
    "SimulationSettings",
    "load_scenario",
]

#: The default scenario (``scenarios/fig10_loaded.toml``, paper Fig. 10).
DEFAULT_SCENARIO_FILE = Path(__file__).resolve().parents[1] / "fig10_loaded.toml"


def _positive(owner: object, *names: str) -> None:
    for name in names:
        value = getattr(owner, name)
        if value is not None and (not math.isfinite(value) or value <= 0.0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class ScenarioInfo:
    """``[scenario]``: identity and composition.

    Parameters
    ----------
    name : str
        Short name, used in output paths.
    description : str
        One line for people.
    model : str
        Model data file, relative to the scenario; empty = the reference model.
    system : str
        System description, relative to the scenario; empty = the shipped one.
    amb_models : tuple of str
        AMB force-law models to run, one run each (``"nmcm"``, ``"linear"``,
        ``"fem-map"``).
    """

    name: str
    description: str = ""
    model: str = ""
    system: str = ""
    amb_models: tuple[str, ...] = ("nmcm",)

    def __post_init__(self) -> None:
        if not self.amb_models or any(m not in MODELS for m in self.amb_models):
            raise ValueError(f"amb_models must list models of {MODELS}, got {self.amb_models}")
        if len(set(self.amb_models)) != len(self.amb_models):
            raise ValueError(f"amb_models lists a model twice: {self.amb_models}")


@dataclass(frozen=True)
class OperationSettings:
    """``[operation]``: rotor speeds.

    Parameters
    ----------
    omega_inner_rad_s : float, optional
        Inner-rotor speed (rad/s); default the model's.
    speed_ratio : float, optional
        r_s = omega_o / omega_i (-); default the model's.
    run_up_to_rad_s : float, optional
        End speed of a linear run-up of omega_i (rad/s); none = constant speed.
    run_up_start_s, run_up_time_s : float
        Start and duration of the run-up (s).
    """

    omega_inner_rad_s: float | None = None
    speed_ratio: float | None = None
    run_up_to_rad_s: float | None = None
    run_up_start_s: float = 0.0
    run_up_time_s: float = 0.0

    def __post_init__(self) -> None:
        if self.run_up_to_rad_s is not None:
            _positive(self, "run_up_time_s")
        if self.run_up_start_s < 0.0:
            raise ValueError(f"run_up_start_s must be >= 0, got {self.run_up_start_s!r}")


@dataclass(frozen=True)
class LoadSettings:
    """``[load]``: static load on a disk, ramped by a half cosine.

    Parameters
    ----------
    disk : int
        Disk 1-4.
    force_n : float
        Magnitude (N), >= 0.
    direction_rad : float
        From +x towards +y (rad); -pi/2 = downward.
    ramp_time_s, start_time_s : float
        Ramp duration and start (s).
    """

    disk: int = 1
    force_n: float = 0.0
    direction_rad: float = -0.5 * math.pi
    ramp_time_s: float = 0.2
    start_time_s: float = 0.0

    def __post_init__(self) -> None:
        if self.disk not in (1, 2, 3, 4):
            raise ValueError(f"disk must be 1, 2, 3 or 4, got {self.disk!r}")
        if not math.isfinite(self.force_n) or self.force_n < 0.0:
            raise ValueError(f"force_n must be a finite number >= 0, got {self.force_n!r}")
        if self.ramp_time_s < 0.0 or self.start_time_s < 0.0:
            raise ValueError("ramp_time_s and start_time_s must be >= 0")


@dataclass(frozen=True)
class ControllerSettings:
    """``[controller]``: overrides of the model's PID (:class:`PIDParameters` fields); a
    key not given keeps the model file's ``[controller]`` value.

    Parameters
    ----------
    kp : float, optional
        Proportional gain K_p on the sensor voltage (V/V).
    ki_1_s : float, optional
        Integral gain K_i (1/s).
    kd_s : float, optional
        Derivative gain K_d (s).
    derivative_filter_time_constant_s : float, optional
        Time constant tau of the derivative's first-order filter (s); its cut-off
        1/(2 pi tau) must lie below the Nyquist frequency 1/(2 T_s).
    sensor_gain_v_m : float, optional
        Displacement sensor gain A_s (V/m).
    amplifier_gain_a_v : float, optional
        Power amplifier gain A_a (A/V).
    current_limit_a : float, optional
        Control current limit i_max (A).
    sample_time_s : float, optional
        Controller sample period T_s (s); none = the model's ``[controller]
        sample_time_s``. A whole multiple of ``simulation.step_s`` (the controller
        samples at communication points).
    """

    kp: float | None = None
    ki_1_s: float | None = None
    kd_s: float | None = None
    derivative_filter_time_constant_s: float | None = None
    sensor_gain_v_m: float | None = None
    amplifier_gain_a_v: float | None = None
    current_limit_a: float | None = None
    sample_time_s: float | None = None

    def __post_init__(self) -> None:
        _positive(self, "sample_time_s")

    def overrides(self) -> dict[str, float]:
        """The PIDParameters fields given."""
        names = ("kp", "ki_1_s", "kd_s", "derivative_filter_time_constant_s",
                 "sensor_gain_v_m", "amplifier_gain_a_v", "current_limit_a", "sample_time_s")
        return {n: getattr(self, n) for n in names if getattr(self, n) is not None}


@dataclass(frozen=True)
class SimulationSettings:
    """``[simulation]``: the master algorithm.

    Parameters
    ----------
    step_s : float
        Communication step h (s); default 2.5e-5 (the reference model's 40 kHz
        controller board samples once per step).
    stop_time_s : float
        End time (s).
    output_interval_s : float
        Recording interval (s), a whole multiple of ``step_s``.
    coupling : {"gauss-seidel", "jacobi"}
        Gauss-Seidel steps the units in ``order``, each with the newest outputs;
        Jacobi steps all with the outputs of the previous communication point.
    order : tuple of str
        Unit order (Gauss-Seidel and initialisation).
    rotor_substeps : int
        Newmark steps per communication step.
    newmark_gamma, newmark_beta : float
        Newmark parameters of the rotor (-); default 1/2, 1/4 (average acceleration, no
        numerical damping).
    touchdown_clearance_ratio : float
        Touchdown when a journal's radial displacement exceeds this fraction of g0 (-).
    saturation_hold_s : float
        A control current at its limit for longer than this (s) is a saturation.
    backend : {"fmu", "standalone", "native"}
        Default backend (the command line may override it): the pythonfmu FMUs, the
        standalone compiled FMUs, or the units in process.
    """

    step_s: float = 2.5e-5
    stop_time_s: float = 3.0
    output_interval_s: float = 1.0e-4
    coupling: Literal["gauss-seidel", "jacobi"] = "gauss-seidel"
    order: tuple[str, ...] = ("rotor", "controller", "amb1", "amb2", "amb3")
    rotor_substeps: int = 1
    newmark_gamma: float = 0.5
    newmark_beta: float = 0.25
    touchdown_clearance_ratio: float = 0.5
    saturation_hold_s: float = 0.02
    backend: Literal["fmu", "standalone", "native"] = "fmu"

    def __post_init__(self) -> None:
        _positive(self, "step_s", "stop_time_s", "output_interval_s", "newmark_gamma",
                  "newmark_beta", "touchdown_clearance_ratio", "saturation_hold_s")
        ratio = self.output_interval_s / self.step_s
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ValueError(f"output_interval_s = {self.output_interval_s!r} must be a whole "
                             f"multiple of step_s = {self.step_s!r}")
        if self.touchdown_clearance_ratio >= 1.0:
            raise ValueError("touchdown_clearance_ratio must be < 1 (a fraction of the gap), "
                             f"got {self.touchdown_clearance_ratio!r}")
        if self.rotor_substeps < 1:
            raise ValueError(f"rotor_substeps must be >= 1, got {self.rotor_substeps!r}")
        if self.newmark_gamma < 0.5:
            raise ValueError(f"newmark_gamma must be >= 0.5 (below it Newmark-beta is unstable), "
                             f"got {self.newmark_gamma!r}")
        if self.step_s > self.stop_time_s:
            raise ValueError(f"step_s = {self.step_s!r} is longer than stop_time_s = "
                             f"{self.stop_time_s!r}; expected step_s <= stop_time_s")
        if self.output_interval_s > self.stop_time_s:
            raise ValueError(f"output_interval_s = {self.output_interval_s!r} is longer than "
                             f"stop_time_s = {self.stop_time_s!r}: nothing would be recorded")
        if len(set(self.order)) != len(self.order):
            raise ValueError(f"order names a unit twice: {self.order}")

    @property
    def n_steps(self) -> int:
        """Communication steps to the stop time."""
        return int(round(self.stop_time_s / self.step_s))

    @property
    def record_every(self) -> int:
        """Communication steps per recorded sample."""
        return int(round(self.output_interval_s / self.step_s))


#: Controller axes a sine can be injected on (the Controller's ``d_<axis>`` inputs).
INJECTION_AXES = ("x_amb1", "y_amb1", "x_amb2", "y_amb2", "x_amb3", "y_amb3")


@dataclass(frozen=True)
class InjectionSettings:
    """``[injection]``: a sine added at one controller axis's input summing point.

    The operation signal ``d_<axis>`` (m) is ``amplitude_m sin(2 pi f (t - t_start))``
    from ``start_time_s`` on (0 before and on the other axes), connected to the
    Controller's disturbance input of that axis: the ISO 14839-3 sensitivity test.

    Parameters
    ----------
    axis : str
        ``x_amb1`` ... ``y_amb3``; ``""`` = no injection.
    amplitude_m : float
        Amplitude (m, displacement equivalent), > 0.
    frequency_hz : float
        Frequency (Hz), in (0, 1/(2 h)) (checked against the step when the run starts).
    start_time_s : float
        Start of the sine (s), >= 0.
    """

    axis: str = ""
    amplitude_m: float = 1.0e-7
    frequency_hz: float = 100.0
    start_time_s: float = 0.0

    def __post_init__(self) -> None:
        if self.axis not in ("", *INJECTION_AXES):
            raise ValueError(f"axis: unknown axis {self.axis!r}; expected one of "
                             f"{', '.join(INJECTION_AXES)} (or \"\" for none)")
        _positive(self, "amplitude_m", "frequency_hz")
        if not math.isfinite(self.start_time_s) or self.start_time_s < 0.0:
            raise ValueError(f"start_time_s must be a finite number >= 0, "
                             f"got {self.start_time_s!r}")

    def check_step(self, step_s: float, where: str) -> None:
        """A frequency at or above Nyquist (1/(2 h)) is a :class:`ModelFileError`."""
        nyquist = 0.5 / step_s
        if self.axis and self.frequency_hz >= nyquist:
            raise ModelFileError(f"{where}: injection.frequency_hz: {self.frequency_hz:g} Hz "
                                 f"is outside (0, {nyquist:g}) Hz, the Nyquist range of "
                                 f"h = {step_s:g} s")


@dataclass(frozen=True)
class Scenario:
    """A whole scenario file: one attribute per table (see the module docstring).

    Read one with :func:`load_scenario`; change a field with
    :func:`dataclasses.replace` (or :func:`scenarios.sweeps.point.scenario_with` and a
    dotted name such as ``"load.force_n"``). Every number is in SI units, named in its
    field (``force_n`` N, ``omega_inner_rad_s`` rad/s, ``step_s`` s ...).

    Parameters
    ----------
    info : ScenarioInfo
        ``[scenario]``: name, description, model file, system description, AMB models.
    operation : OperationSettings
        ``[operation]``: speed (rad/s, constant or a linear run-up) and speed ratio.
    load : LoadSettings
        ``[load]``: the static disk load (N, rad) and its ramp (s).
    controller : ControllerSettings
        ``[controller]``: overrides of the model's PID gains and sample time (s).
    simulation : SimulationSettings
        ``[simulation]``: communication step and stop time (s), coupling, order,
        Newmark settings, touchdown and saturation limits, backend.
    analysis : SteadyStateSettings
        ``[analysis]``: the steady-state judgement and fit.
    injection : InjectionSettings
        ``[injection]``: a sine (m, Hz) at one controller axis's input; none by default.
    units : dict of str to UnitSpec
        ``[units.<name>]``: replacements of the system's units (another FMU, a
        variable-name mapping, explicit parameters).
    source : str
        The file it was read from (``"<memory>"``: built in code); relative paths in it
        are resolved from its folder.
    """

    info: ScenarioInfo
    operation: OperationSettings = OperationSettings()
    load: LoadSettings = LoadSettings()
    controller: ControllerSettings = ControllerSettings()
    simulation: SimulationSettings = SimulationSettings()
    analysis: SteadyStateSettings = SteadyStateSettings()
    injection: InjectionSettings = InjectionSettings()
    units: dict[str, UnitSpec] = field(default_factory=dict)
    source: str = "<memory>"

    @property
    def base_dir(self) -> Path:
        """Folder relative paths are resolved from."""
        return Path(self.source).parent if self.source != "<memory>" else Path.cwd()

    def model_path(self) -> Path | None:
        """The model file (None = the reference)."""
        return (self.base_dir / self.info.model).resolve() if self.info.model else None

    def system_path(self) -> Path | None:
        """The system description (None = the shipped one)."""
        return (self.base_dir / self.info.system).resolve() if self.info.system else None


_TABLES: dict[str, type] = {
    "scenario": ScenarioInfo, "operation": OperationSettings, "load": LoadSettings,
    "controller": ControllerSettings, "simulation": SimulationSettings,
    "analysis": SteadyStateSettings, "injection": InjectionSettings,
}
_FIELDS = {"scenario": "info"}


def _check_finite(value: Any, where: str) -> None:
    """A NaN or infinite number anywhere in a table is one error naming its key."""
    if isinstance(value, dict):
        for key, item in value.items():
            _check_finite(item, f"{where}.{key}")
    elif isinstance(value, list):
        for k, item in enumerate(value):
            _check_finite(item, f"{where}[{k}]")
    elif isinstance(value, float) and not math.isfinite(value):
        raise ModelFileError(f"{where}: expected a finite number, got {value!r}")


def parse_scenario(data: dict[str, Any], source: Path) -> Scenario:
    """Build a :class:`Scenario` from parsed TOML (``source`` names it in errors)."""
    name = source.name
    allowed = (*_TABLES, "units")
    for key in data:
        if key not in allowed:
            raise ModelFileError(f"{name}: {key}: unknown section; expected {', '.join(allowed)}")
    if "scenario" not in data:
        raise ModelFileError(f"{name}: scenario: missing section (needs at least name)")
    kwargs: dict[str, Any] = {}
    for key, cls in _TABLES.items():
        if key in data:
            if not isinstance(data[key], dict):
                raise ModelFileError(f"{name}: {key}: expected a table")
            _check_finite(data[key], f"{name}: {key}")
            kwargs[_FIELDS.get(key, key)] = build_record(cls, data[key], f"{name}: {key}")
    units = data.get("units", {})
    if not isinstance(units, dict):
        raise ModelFileError(f"{name}: units: expected tables [units.<name>]")
    kwargs["units"] = {n: unit_spec(n, t, f"{name}: units.{n}", source.parent)
                       for n, t in units.items()}
    scenario = Scenario(**kwargs, source=str(source))
    scenario.injection.check_step(scenario.simulation.step_s, name)
    return scenario


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Read a scenario file; ``None`` reads the default (paper Fig. 10).

    Parameters
    ----------
    path : path, optional
        The scenario TOML (default: ``scenarios/fig10_loaded.toml``).

    Returns
    -------
    Scenario
        Every table checked (types, ranges, unknown keys), SI units.

    Examples
    --------
    >>> from scenarios import load_scenario
    >>> scenario = load_scenario("scenarios/fig9_unloaded.toml")
    >>> scenario.info.name, scenario.simulation.step_s
    ('fig9_unloaded', 2.5e-05)

    Raises
    ------
    ModelFileError
        One line naming the file and the field.
    """
    path = Path(path) if path is not None else DEFAULT_SCENARIO_FILE
    data = read_toml(path, "scenario file")
    return parse_scenario(data, path.resolve())
