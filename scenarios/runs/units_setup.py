"""Open the units of a system for one run: FMUs through fmpy, or the unit classes natively.

The role of a unit (system description) decides which parameters the master sets
from the model and the scenario; a scenario's explicit ``parameters`` come last.
Names are the system description's and go through the unit's variable mapping, so
a replacement FMU with other names receives the same values. An FMU that is
missing, not FMI 2.0 or not co-simulation is refused with one line naming the
scenario field; so is a unit over UDP (``udp = "host:port"``, an external
controller) whose address cannot be resolved or connected to.

What the master sets is computed in one place, :func:`unit_parameter_values` (the
role's values, then the explicit ones, by the FMU's own names) and
:func:`operation_signal_settings` (the operation signals); :func:`open_units` and the
SSP export (:mod:`scenarios.runs.ssp_export`) both use them.
"""

from __future__ import annotations

import contextlib
import ipaddress
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fmus.amb_unit import AMBUnit, amb_parameter_values
from fmus.controller_unit import ControllerUnit
from fmus.dual_rotor_unit import DualRotorUnit, rotor_unbalance
from fmus.model_data.model import MSDSModel, load_model
from fmus.model_data.records import ModelFileError
from fmus.ports import CoSimUnit
from scenarios.cosim.fmi.fmu_handle import FMUHandle
from scenarios.cosim.handles.unit_handle import NativeHandle, UnitHandle, VariableInfo
from scenarios.cosim.master.operation_signals import (
    INJECTION_NONE,
    operation_parameters,
    operation_values,
)
from scenarios.cosim.system.description import SystemDescription, UnitSpec
from scenarios.cosim.udp.controller_handle import UDPControllerHandle
from scenarios.cosim.udp.link_key import LinkKeyError
from scenarios.runs.scenario_file import INJECTION_AXES, InjectionSettings, Scenario

__all__ = ["OperationSignalSettings", "build_needed_fmus", "check_fmu_files",
           "check_udp_addresses", "close_all", "fmu_variables", "open_units",
           "operation_signal_settings", "operation_signals", "role_parameters",
           "server_parameters", "start_speeds", "unit_fmus", "unit_parameter_values"]

_NATIVE: dict[str, type[CoSimUnit]] = {
    "DualRotor": DualRotorUnit, "AMB": AMBUnit, "Controller": ControllerUnit,
}


def role_parameters(role: str, model: MSDSModel, scenario: Scenario,
                    amb_model: str) -> dict[str, Any]:
    """Parameter values (system-description names) of a unit with this role."""
    sim = scenario.simulation
    if role == "rotor":
        rotor = model.rotor
        values: dict[str, Any] = {
            "model_file": str(scenario.model_path() or ""),
            "load_disk": scenario.load.disk,
            "load_direction": scenario.load.direction_rad,
            "newmark_gamma": sim.newmark_gamma,
            "newmark_beta": sim.newmark_beta,
            "substeps": sim.rotor_substeps,
        }
        for inner, prefix in ((True, "unbalance_inner"), (False, "unbalance_outer")):
            u = rotor_unbalance(rotor, inner)
            values[f"{prefix}_eccentricity"] = 0.0 if u is None else u.eccentricity_m
            values[f"{prefix}_phase"] = 0.0 if u is None else u.phase_rad
        return values
    if role == "amb":
        values = amb_parameter_values(model.amb)
        values["model"] = amb_model
        return values
    if role == "controller":
        pid = controller_parameters(model, scenario)
        return {
            "kp": pid.kp, "ki": pid.ki_1_s, "kd": pid.kd_s,
            "derivative_filter": pid.derivative_filter_time_constant_s,
            "sensor_gain": pid.sensor_gain_v_m, "amplifier_gain": pid.amplifier_gain_a_v,
            "current_limit": pid.current_limit_a,
            "sample_time": pid.sample_time_s,
        }
    return {}


def server_parameters(scenario: Scenario) -> dict[str, Any]:
    """The built-in Controller's parameters for ``scenario`` behind the UDP link
    (:mod:`scenarios.cosim.udp.controller_server`; names of :class:`ControllerUnit`:
    ``kp``, ``ki``, ``kd``, ..., ``sample_time`` in s)."""
    model = load_model(scenario.model_path())
    return role_parameters("controller", model, scenario, "nmcm")


def controller_parameters(model: MSDSModel, scenario: Scenario) -> Any:
    """The model's PID and board with the scenario's overrides (a
    :class:`~controller.parameters.PIDParameters`).

    Raises
    ------
    ModelFileError
        A value the PID refuses, or a sample period T_s that is not a whole multiple of
        the communication step h (the controller samples at communication points): one
        line naming ``controller.sample_time_s`` and the scenario file.
    """
    import dataclasses

    name = Path(scenario.source).name
    try:
        pid = dataclasses.replace(model.controller, **scenario.controller.overrides())
    except ValueError as exc:
        raise ModelFileError(f"{name}: controller: {exc}") from None
    h, ts = scenario.simulation.step_s, pid.sample_time_s
    ratio = ts / h
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
        whose = "" if scenario.controller.sample_time_s is not None else " (the model's)"
        raise ModelFileError(
            f"{name}: controller.sample_time_s: T_s = {ts:g} s{whose} is not a whole multiple "
            f"of simulation.step_s = {h:g} s; expected T_s = n h (n = 1, 2, ...), e.g. "
            f"{h:g} or {2 * h:g} s")
    return pid


def start_speeds(scenario: Scenario, model: MSDSModel) -> tuple[float, float]:
    """(omega_inner, speed ratio) at t0: the scenario's, or the model's where not given."""
    op = scenario.operation
    wi = op.omega_inner_rad_s if op.omega_inner_rad_s is not None else \
        model.operation.omega_inner_rad_s
    ratio = op.speed_ratio if op.speed_ratio is not None else model.operation.speed_ratio
    return wi, ratio


@dataclass(frozen=True)
class OperationSignalSettings:
    """What the operation signals of a scenario are made of.

    Attributes
    ----------
    omega_inner_rad_s : float
        Inner-rotor speed (rad/s): constant, or before the run-up.
    speed_ratio : float
        r_s = omega_outer / omega_inner (-).
    run_up_to_rad_s : float or None
        End speed of a linear run-up (rad/s); None = constant speed.
    run_up_start_s, run_up_time_s : float
        Start and duration of the run-up (s).
    load_force_n : float
        Static disk load once ramped up (N).
    load_start_s, load_ramp_time_s : float
        Start and duration of the half-cosine load ramp (s).
    injection : InjectionSettings
        The sine of a sensitivity test (``axis = ""``: none).
    """

    omega_inner_rad_s: float
    speed_ratio: float
    run_up_to_rad_s: float | None
    run_up_start_s: float
    run_up_time_s: float
    load_force_n: float
    load_start_s: float
    load_ramp_time_s: float
    injection: InjectionSettings = InjectionSettings()


def operation_signal_settings(scenario: Scenario, model: MSDSModel) -> OperationSignalSettings:
    """The operation signals' settings: the scenario's, the model's speeds where not given."""
    op, load = scenario.operation, scenario.load
    w0, ratio = start_speeds(scenario, model)
    scenario.injection.check_step(scenario.simulation.step_s, Path(scenario.source).name)
    return OperationSignalSettings(w0, ratio, op.run_up_to_rad_s, op.run_up_start_s,
                                   op.run_up_time_s, load.force_n, load.start_time_s,
                                   load.ramp_time_s, scenario.injection)


class OperationSignals:
    """The signal source: omega_inner(t), omega_outer(t) (rad/s), load_force(t) (N) and
    the injected sine d_<axis>(t) (m).

    Called as ``signals(t, out)``; :attr:`params` are the compiled
    :func:`scenarios.cosim.master.operation_signals.operation_values`'s (the record
    :data:`~scenarios.cosim.master.operation_signals.OPERATION_PARAMETERS`), which both
    the master's loops evaluate.
    """

    def __init__(self, settings: OperationSignalSettings) -> None:
        s, injection = settings, settings.injection
        run_up = s.run_up_to_rad_s is not None
        axis = INJECTION_AXES.index(injection.axis) if injection.axis else INJECTION_NONE
        self.params = operation_parameters(
            omega_inner_rad_s=s.omega_inner_rad_s, speed_ratio=s.speed_ratio,
            run_up=1.0 if run_up else 0.0, run_up_to_rad_s=s.run_up_to_rad_s if run_up else 0.0,
            run_up_start_s=s.run_up_start_s, run_up_time_s=s.run_up_time_s,
            load_force_n=s.load_force_n, load_start_s=s.load_start_s,
            load_ramp_time_s=s.load_ramp_time_s, injection_axis=axis,
            injection_amplitude_m=injection.amplitude_m,
            injection_frequency_hz=injection.frequency_hz,
            injection_start_s=injection.start_time_s)

    def __call__(self, t: float, out: Any) -> None:
        operation_values(t, self.params, out)


def operation_signals(scenario: Scenario, model: MSDSModel) -> OperationSignals:
    """The scenario's signal source (:class:`OperationSignals`)."""
    return OperationSignals(operation_signal_settings(scenario, model))


def _check_fmu(spec: UnitSpec, path: Path, where: str) -> Any:
    """The FMU's model description, after checking it is FMI 2.0 co-simulation for linux64."""
    import zipfile
    from xml.etree import ElementTree

    from fmpy import read_model_description

    if not path.is_file():
        raise ModelFileError(f"{where}.fmu: FMU file not found: {path}")
    try:
        with zipfile.ZipFile(path) as archive:
            root = ElementTree.fromstring(archive.read("modelDescription.xml"))
            names = set(archive.namelist())
    except (zipfile.BadZipFile, KeyError, ElementTree.ParseError, OSError) as exc:
        todo = ("build it again: msds build --force" if spec.builtin
                else "replace it with a complete copy")
        raise ModelFileError(f"{where}.fmu: {path.name} is not a readable FMU (no valid "
                             f"modelDescription.xml: {exc}); {todo}") from None
    version = root.get("fmiVersion", "?")
    if version != "2.0":
        raise ModelFileError(f"{where}.fmu: {path.name} is FMI {version}; expected FMI 2.0")
    cosim = root.find("CoSimulation")
    if cosim is None:
        raise ModelFileError(f"{where}.fmu: {path.name} is not a co-simulation FMU "
                             "(no CoSimulation element); expected FMI 2.0 co-simulation")
    binary = f"binaries/linux64/{cosim.get('modelIdentifier', '?')}.so"
    if binary not in names:
        raise ModelFileError(f"{where}.fmu: {path.name} has no binary for this platform "
                             f"(expected {binary})")
    try:
        return read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises plain exceptions for malformed descriptions
        raise ModelFileError(f"{where}.fmu: {path.name}: bad model description: {exc}") from None


def build_needed_fmus(system: SystemDescription, backend: str,
                      fmu_dir: Path | None = None) -> None:
    """Build the project's FMUs if the run needs them: the FMU backend, or a replacement
    FMU from the build folder (the example ``PIDBoard.fmu``); a no-op when up to date.
    The standalone FMUs are built for the scenario's parameters when the units open
    (:func:`standalone_fmus`)."""
    from fmus.build import build_fmus, default_dest

    folder = (default_dest() if fmu_dir is None else Path(fmu_dir)).resolve()
    external = [Path(s.fmu).parent for s in system.units.values() if s.fmu_file]
    if backend == "fmu" or folder in external:
        build_fmus(fmu_dir)


def check_fmu_files(system: SystemDescription, scenario: Scenario) -> None:
    """Check every replacement FMU of the system before anything runs or is written.

    Raises
    ------
    ModelFileError
        One line naming the scenario field (``units.<name>.fmu``) and the file.
    """
    scenario_name = Path(scenario.source).name
    for name, spec in system.units.items():
        if spec.fmu_file:
            _check_fmu(spec, Path(spec.fmu), f"{scenario_name}: units.{name}")


def _udp_handle(spec: UnitSpec, where: str, capacity: int) -> UDPControllerHandle:
    """The handle of a unit over UDP; a bad address is one line naming ``<where>.udp``, no
    usable key one naming ``<where>.udp_key_file`` (or the environment variable)."""
    assert spec.udp is not None
    try:
        return UDPControllerHandle(spec.name, spec.udp, capacity)
    except LinkKeyError as exc:
        field = ".udp_key_file" if spec.udp.key_file is not None else ""
        raise ModelFileError(f"{where}{field}: {exc}") from None
    except OSError as exc:
        raise ModelFileError(f"{where}.udp: cannot resolve or connect to {spec.udp.address!r}: "
                             f"{exc.strerror or exc}") from None


def check_udp_addresses(system: SystemDescription, scenario: Scenario,
                        warn: Callable[[str], None] | None = None) -> None:
    """Open and close the socket of every unit over UDP, its key read, before anything
    runs or is written: :class:`ModelFileError` naming ``units.<name>.udp`` (or the key's
    file or variable) if it cannot be. ``warn`` is called with one line per link without
    a key (``udp_insecure = true``)."""
    scenario_name = Path(scenario.source).name
    for name, spec in system.units.items():
        if spec.udp is not None:
            where = f"{scenario_name}: units.{name}"
            handle = _udp_handle(spec, where, 1)
            try:
                peer = handle.peer_host
            finally:
                handle.close()
            if spec.udp.insecure and warn is not None:
                who = "any process on this machine" if ipaddress.ip_address(peer).is_loopback \
                    else "anyone who can reach the network path"
                warn(f"{where}.udp_insecure: the link to {spec.udp.address} is not "
                     f"authenticated: {who} can send the plant its currents")


def fmu_variables(model_description: Any) -> dict[str, VariableInfo]:
    """The variables of an FMU by name, as the master sees them (fmpy model description)."""
    return {v.name: VariableInfo(v.name, v.valueReference, v.type, v.causality, v.unit or "")
            for v in model_description.modelVariables}


#: Python types a parameter of each FMI type takes from a TOML file, and their name.
_PARAMETER_TYPES: dict[str, tuple[type | tuple[type, ...], str]] = {
    "Real": ((int, float), "a number"), "Integer": (int, "an integer"),
    "Enumeration": (int, "an integer"), "Boolean": (bool, "true or false"),
    "String": (str, "a string")}


def _mapped_parameters(spec: UnitSpec, values: dict[str, Any],
                       variables: Mapping[str, VariableInfo], where: str,
                       explicit: bool) -> dict[str, Any]:
    """``values`` by the FMU's own names, checked against its variables."""
    mapped: dict[str, Any] = {}
    for name, value in values.items():
        fmu_name = spec.fmu_name(name)
        if fmu_name == "":
            continue  # mapped away: the replacement has no such parameter
        info = variables.get(fmu_name)
        if info is None or info.causality != "parameter":
            have = sorted(v.name for v in variables.values() if v.causality == "parameter")
            field = f"parameters.{name}" if explicit else f"variables.{name}"
            raise ModelFileError(f"{where}.{field}: the FMU of unit {spec.name!r} has no "
                                 f"parameter {fmu_name!r}; its parameters are: {', '.join(have)}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ModelFileError(f"{where}: parameter {name} is {value}")
        accepted, text = _PARAMETER_TYPES.get(info.kind, (object, "a value"))
        if not isinstance(value, accepted) or (isinstance(value, bool)
                                               and info.kind != "Boolean"):
            field = f"parameters.{name}" if explicit else f"variables.{name}"
            raise ModelFileError(f"{where}.{field}: the FMU's {info.kind} parameter "
                                 f"{fmu_name!r} needs {text}, got {value!r}")
        mapped[fmu_name] = value
    return mapped


def unit_parameter_values(spec: UnitSpec, model: MSDSModel, scenario: Scenario, amb_model: str,
                          variables: Mapping[str, VariableInfo]) -> dict[str, Any]:
    """The parameter values the master sets on one unit, by the FMU's own names.

    The role's values (:func:`role_parameters`) through the unit's variable mapping,
    then the explicit ``parameters`` (which win for a name given twice); a name
    mapped to ``""`` is left out. The value is the one the master passes to the FMU's
    setter of the variable's type (``variables[name].kind``).

    Parameters
    ----------
    spec : UnitSpec
        The unit (its role, mapping and explicit parameters).
    amb_model : {"nmcm", "linear"}
        The AMB force law of the run.
    variables : mapping of str to VariableInfo
        The FMU's variables by name (:func:`fmu_variables`).

    Raises
    ------
    ModelFileError
        A name the FMU lacks or that is no parameter, a value that is not finite: one
        line naming the scenario field.
    """
    where = f"{Path(scenario.source).name}: units.{spec.name}"
    values = _mapped_parameters(spec, role_parameters(spec.role, model, scenario, amb_model),
                                variables, where, explicit=False)
    values.update(_mapped_parameters(spec, spec.parameters, variables, where, explicit=True))
    return values


def unit_fmus(system: SystemDescription, scenario: Scenario,
              fmu_dir: Path | None = None) -> dict[str, tuple[Path, Any]]:
    """Every unit's FMU file and model description, checked (built-in ones built if needed).

    Replacement FMUs from outside the build folder are checked first, before anything
    is built (the build folder's own, e.g. ``PIDBoard.fmu``, after the build).

    Raises
    ------
    ModelFileError
        A replacement FMU that is missing, not FMI 2.0 co-simulation or without a
        linux64 binary (one line naming ``units.<name>.fmu``).
    """
    from fmus.build import build_fmus, default_dest

    scenario_name = Path(scenario.source).name
    folder = (default_dest() if fmu_dir is None else Path(fmu_dir)).resolve()

    def built_here(spec: UnitSpec) -> bool:
        return spec.builtin or Path(spec.fmu).resolve().parent == folder

    for name, spec in system.units.items():
        if spec.udp is not None:
            raise ModelFileError(f"{scenario_name}: units.{name}.udp: an external controller "
                                 "over UDP is no FMU (give the unit an fmu)")

    found: dict[str, tuple[Path, Any]] = {}

    def check(names: list[str], paths: dict[str, Path]) -> None:
        for name in names:
            spec = system.units[name]
            path = paths[spec.fmu] if spec.builtin else Path(spec.fmu)
            found[name] = (path, _check_fmu(spec, path, f"{scenario_name}: units.{name}"))

    # replacements from elsewhere first, before anything is built
    check([n for n, s in system.units.items() if not built_here(s)], {})
    later = [n for n, s in system.units.items() if built_here(s)]
    if later:
        check(later, build_fmus(fmu_dir))
    found = {name: found[name] for name in system.units}
    return found


def standalone_fmus(system: SystemDescription, scenario: Scenario, model: MSDSModel,
                    amb_model: str, root: Path | None = None) -> dict[str, Path]:
    """The standalone FMUs computed for the parameters the built-in units of ``system``
    take in ``scenario`` (built once per distinct set, :mod:`fmus.standalone.build`).

    Raises
    ------
    ModelFileError
        Two units of one FMU that need different values of a parameter the standalone
        FMU fixes at build time (one line naming both and the parameter).
    """
    from fmus.standalone.build import (
        baked_parameters,
        build_standalone_fmus,
        parameters_dest,
    )

    wanted: dict[str, dict[str, Any]] = {}
    owner: dict[tuple[str, str], str] = {}
    for name, spec in system.units.items():
        if not spec.builtin or spec.udp is not None:
            continue
        values = {**role_parameters(spec.role, model, scenario, amb_model), **spec.parameters}
        values = {spec.fmu_name(k): v for k, v in values.items() if spec.fmu_name(k)}
        for key, value in baked_parameters({spec.fmu: values}).get(spec.fmu, {}).items():
            table = wanted.setdefault(spec.fmu, {})
            if key in table and table[key] != value:
                raise ModelFileError(
                    f"{Path(scenario.source).name}: units {owner[spec.fmu, key]} and {name} "
                    f"need {key} = {table[key]!r} and {value!r}: a standalone {spec.fmu} FMU "
                    "fixes it at build time (use the fmu backend)")
            table[key] = value
            owner[spec.fmu, key] = name
    return build_standalone_fmus(parameters_dest(wanted, root), parameters=wanted)


def open_units(system: SystemDescription, scenario: Scenario, model: MSDSModel, amb_model: str,
               backend: str, fmu_dir: Path | None = None) -> dict[str, UnitHandle]:
    """Instantiate, parameterise and start (initialisation mode) every unit.

    Parameters
    ----------
    system : SystemDescription
        With the scenario's unit replacements applied.
    backend : {"fmu", "standalone", "native"}
        ``fmu``: the built-in units as the pythonfmu FMUs; ``standalone``: as the
        standalone compiled FMUs (:mod:`fmus.standalone`); ``native``: in process. A
        replaced (external) FMU always runs as an FMU, a unit over UDP always over UDP.
    fmu_dir : Path, optional
        Where the built-in FMUs are built (default ``build/fmus``, standalone:
        ``build/fmus-standalone``).
    """
    handles: dict[str, UnitHandle] = {}
    paths: dict[str, Path] | None = None
    scenario_name = Path(scenario.source).name
    try:
        for name, spec in system.units.items():
            where = f"{scenario_name}: units.{name}"
            if spec.udp is not None:
                handle: UnitHandle = _udp_handle(spec, where, scenario.simulation.n_steps)
            elif spec.builtin and backend == "native":
                handle = NativeHandle(name, _NATIVE[spec.fmu]())
            else:
                if spec.builtin:
                    if paths is None and backend == "standalone":
                        paths = standalone_fmus(system, scenario, model, amb_model, fmu_dir)
                    elif paths is None:
                        from fmus.build import build_fmus

                        paths = build_fmus(fmu_dir)
                    path = paths[spec.fmu]
                else:
                    path = Path(spec.fmu)
                md = _check_fmu(spec, path, where)
                handle = FMUHandle(name, path, md)
            handles[name] = handle
            handle.set_parameters(_mapped_parameters(
                spec, role_parameters(spec.role, model, scenario, amb_model), handle.variables,
                where, explicit=False))
            handle.set_parameters(_mapped_parameters(spec, spec.parameters, handle.variables,
                                                     where, explicit=True))
            handle.start(0.0)
    except BaseException:
        close_all(handles)
        raise
    return handles


def close_all(handles: dict[str, UnitHandle]) -> None:
    """Free every unit (FMU instances and their extracted folders)."""
    for handle in handles.values():
        with contextlib.suppress(Exception):
            handle.close()
