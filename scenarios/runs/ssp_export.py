"""A scenario's whole system as an SSP 1.0 package (``msds export-ssp``).

The package (:mod:`scenarios.cosim.ssp.package`) holds, for one AMB model of the
scenario:

* one component per unit of the system description (with the scenario's
  replacements): the built-in FMUs from ``build/fmus`` (built if needed) and any
  replacement FMU, each file once under ``resources/``;
* the component ``operation``: ``OperationSignals.fmu`` (plain C,
  :func:`fmus.example_fmus.build_operation_signals`), the master's pseudo unit, with
  the scenario's speed, run-up and load ramp as parameters; its outputs feed the
  inputs the system description connects to ``operation.*``;
* per component the connected inputs, every Real output (the master records them
  all) and every parameter the master sets, by the FMU's own names and types;
* per component, as an inline ``ssv:ParameterSet``, exactly the values
  :func:`scenarios.runs.units_setup.open_units` sets (the role's values, then the
  explicit ones, through the variable mapping: :func:`unit_parameter_values`);
* one connection per (output, input) pair of the system description;
* the default experiment (start 0, stop = ``simulation.stop_time_s``) with the step
  (libcosim's fixed-step annotation and the project's own), the master's coupling and
  unit order (``simulation.order``, then ``operation``).

Refused with one line (:class:`SSPExportError`, exit 2 in ``msds``): a replacement FMU
that is missing or not FMI 2.0 co-simulation for linux64, a unit named ``operation``,
a connection to a variable the FMU lacks or that is not Real, an order that does not
name every unit, a parameter value SSP cannot hold, an output path that is a folder.
Not in the package (the master's, not the system's): the output interval (engines
record every step) and the supervision (touchdown, current saturation).
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

from fmus.model_data.records import ModelFileError
from scenarios.cosim.handles.unit_handle import VariableInfo
from scenarios.cosim.ssp.package import (
    SSD_FILE,
    SSPComponent,
    SSPConnection,
    SSPConnector,
    SSPError,
    SSPExperiment,
    SSPParameter,
    SSPSystem,
    SSPUnit,
    write_ssp,
)
from scenarios.cosim.system.description import (
    BASE_OPERATION_SIGNALS,
    SystemDescription,
    connection_pairs,
)
from scenarios.runs.results_manifest import check_writable
from scenarios.runs.run import master_settings, prepare
from scenarios.runs.scenario_file import Scenario
from scenarios.runs.units_setup import (
    fmu_variables,
    operation_signal_settings,
    standalone_fmus,
    unit_fmus,
    unit_parameter_values,
)

__all__ = ["SIGNALS_COMPONENT", "SSPExportError", "export_ssp", "ssp_system"]

#: Component name of the operation-signal generator (the master's pseudo unit).
SIGNALS_COMPONENT = "operation"
_AMB_MODELS = ("nmcm", "linear", "fem-map")


class SSPExportError(ModelFileError):
    """A scenario that cannot be written as an SSP 1.0 package; one line."""


def _signal_parameters(scenario: Scenario, model: Any) -> dict[str, Any]:
    """OperationSignals' parameters (its names) for the scenario's operation signals."""
    s = operation_signal_settings(scenario, model)
    if s.injection.axis:
        raise SSPExportError(f"{Path(scenario.source).name}: injection.axis: a sensitivity "
                             "test's injected sine is not part of the SSP export (OperationSignals "
                             "has no d_* outputs); remove [injection]")
    return {
        "omega_inner_0": s.omega_inner_rad_s, "speed_ratio": s.speed_ratio,
        "run_up": s.run_up_to_rad_s is not None,
        "run_up_to": 0.0 if s.run_up_to_rad_s is None else s.run_up_to_rad_s,
        "run_up_start": s.run_up_start_s, "run_up_time": s.run_up_time_s,
        "load_magnitude": s.load_force_n, "load_start": s.load_start_s,
        "load_ramp_time": s.load_ramp_time_s,
    }


def _variable(variables: dict[str, VariableInfo], unit: str, name: str, causality: str,
              where: str) -> VariableInfo:
    info = variables.get(name)
    if info is None or info.causality != causality or info.kind != "Real":
        have = sorted(v.name for v in variables.values()
                      if v.causality == causality and v.kind == "Real")
        raise SSPExportError(f"{where}: the FMU of unit {unit!r} has no Real {causality} "
                             f"{name!r}; its {causality}s are: {', '.join(have) or '-'}")
    return info


def _connections(system: SystemDescription, variables: dict[str, dict[str, VariableInfo]]
                 ) -> tuple[list[SSPConnection], dict[str, set[str]]]:
    """Every (output, input) pair by FMU names, and the connected inputs per unit."""
    source_file = Path(system.source).name
    connections, inputs = [], {unit: set() for unit in variables}

    def fmu_name(unit: str, var: str) -> str:
        return var if unit == SIGNALS_COMPONENT else system.units[unit].fmu_name(var)

    def exists(unit: str, var: str, causality: str) -> bool:
        info = variables[unit].get(fmu_name(unit, var))
        return info is not None and info.causality == causality and info.kind == "Real"

    for (unit, var), (end_unit, end_var) in connection_pairs(system, exists)[0]:
        name, end_name = fmu_name(unit, var), fmu_name(end_unit, end_var)
        _variable(variables[unit], unit, name, "output",
                  f"{source_file}: connection {unit}.{var}")
        _variable(variables[end_unit], end_unit, end_name, "input",
                  f"{source_file}: connection to {end_unit}.{end_var}")
        connections.append(SSPConnection(unit, name, end_unit, end_name))
        inputs[end_unit].add(end_name)
    return connections, inputs


def _connectors(variables: dict[str, VariableInfo], inputs: set[str], parameters: set[str],
                where: str) -> tuple[SSPConnector, ...]:
    """Connected inputs, every Real output and the set parameters, in the FMU's order."""
    found = []
    for v in variables.values():
        if (v.causality == "input" and v.name in inputs) or (
                v.causality == "output" and v.kind == "Real") or (
                v.causality == "parameter" and v.name in parameters):
            if v.kind not in ("Real", "Integer", "Boolean", "String"):
                raise SSPExportError(f"{where}: variable {v.name} is of type {v.kind}, which "
                                     "this export cannot write (Real, Integer, Boolean, "
                                     "String)")
            found.append(SSPConnector(v.name, v.causality, v.kind, v.unit))
    return tuple(found)


def _units(descriptions: list[Any], used: set[str]) -> tuple[SSPUnit, ...]:
    """The unit definitions (from the FMUs' model descriptions) the connectors use."""
    found: dict[str, SSPUnit] = {}
    for md in descriptions:
        for u in md.unitDefinitions:
            b = u.baseUnit
            if u.name in used and u.name not in found and b is not None:
                exponents = tuple(int(getattr(b, k)) for k in
                                  ("kg", "m", "s", "A", "K", "mol", "cd", "rad"))
                found[u.name] = SSPUnit(u.name, exponents, float(b.factor), float(b.offset))
    return tuple(found[name] for name in sorted(found))


def _resources(paths: dict[str, Path]) -> dict[str, str]:
    """``resources/<file>`` per component; a file name two different FMUs share is
    prefixed with the component's name."""
    by_name: dict[str, set[Path]] = {}
    for path in paths.values():
        by_name.setdefault(path.name, set()).add(path.resolve())
    return {unit: f"resources/{path.name}" if len(by_name[path.name]) == 1
            else f"resources/{unit}_{path.name}" for unit, path in paths.items()}


def _note(scenario: Scenario, model: Any) -> str:
    sim = scenario.simulation
    settings = master_settings(scenario, model)
    return (
        f"The project's master steps at h = {sim.step_s!r} s (t_k = t0 + k h) with "
        f"{sim.coupling} coupling in the order {', '.join(sim.order)}; it evaluates the "
        "operation signals at the start of each step. The component 'operation' outputs "
        "after doStep(t, h) the signals at t + h and after initialisation those at t0, "
        "so a Jacobi engine hands the rotor the master's values; a Gauss-Seidel engine "
        "should step it after the rotor (else the rotor gets them one step early). Not "
        f"in this package: the master's output interval ({sim.output_interval_s!r} s) and "
        f"its supervision (touchdown beyond {settings.clearance_m!r} m journal "
        f"displacement, current held at {settings.current_limit_a!r} A for "
        f"{settings.saturation_hold_s!r} s).")


def ssp_system(scenario: Scenario, amb_model: str | None = None,
               fmu_dir: Path | None = None, standalone: bool = False) -> SSPSystem:
    """The SSP description of a scenario's system for one AMB model.

    Parameters
    ----------
    scenario : Scenario
        Its system description, unit replacements, operation and simulation settings.
    amb_model : str, optional
        ``"nmcm"``, ``"linear"`` or ``"fem-map"``; default the scenario's first
        ``amb_models`` entry.
    fmu_dir : Path, optional
        Where the built-in FMUs and ``OperationSignals.fmu`` are built (default
        ``build/fmus``).
    standalone : bool
        Package the standalone compiled FMUs of the built-in units, built for the
        scenario's parameters (:func:`~scenarios.runs.units_setup.standalone_fmus`),
        instead of the pythonfmu ones: a package that needs no Python.

    Raises
    ------
    SSPExportError
        What cannot be written (see the module docstring), one line.
    """
    from fmpy import read_model_description

    from fmus.build import SIGNALS_FMU, build_fmus, default_dest

    amb_model = amb_model or scenario.info.amb_models[0]
    if amb_model not in _AMB_MODELS:
        raise SSPExportError(f"--amb-model: expected one of {', '.join(_AMB_MODELS)}, got "
                             f"{amb_model!r}")
    model, system = prepare(scenario)
    name = Path(scenario.source).name
    if SIGNALS_COMPONENT in system.units:
        raise SSPExportError(f"{Path(system.source).name}: units.{SIGNALS_COMPONENT}: the "
                             "name is taken by the operation signals in the SSP")
    order = scenario.simulation.order
    if sorted(order) != sorted(system.units):
        raise SSPExportError(f"{name}: simulation.order {list(order)} must name every unit "
                             f"of the system once: {', '.join(system.units)}")
    files = unit_fmus(system, scenario, fmu_dir)
    build_fmus(fmu_dir)
    if standalone:
        compiled = standalone_fmus(system, scenario, model, amb_model)
        for unit, spec in system.units.items():
            if spec.builtin:
                path = compiled[spec.fmu]
                files[unit] = (path, read_model_description(str(path), validate=False))
    signals_path = (default_dest() if fmu_dir is None else Path(fmu_dir)) / SIGNALS_FMU
    signals_md = read_model_description(str(signals_path), validate=False)
    descriptions = {unit: md for unit, (_, md) in files.items()}
    descriptions[SIGNALS_COMPONENT] = signals_md
    paths = {unit: path for unit, (path, _) in files.items()}
    paths[SIGNALS_COMPONENT] = signals_path
    variables = {unit: fmu_variables(md) for unit, md in descriptions.items()}
    # the injection signals (sensitivity tests) are optional connections, not in the SSP
    missing = [s for s in BASE_OPERATION_SIGNALS if s not in variables[SIGNALS_COMPONENT]]
    if missing:
        raise SSPExportError(f"{signals_path.name} has no output {', '.join(missing)}")
    connections, inputs = _connections(system, variables)
    values = {unit: unit_parameter_values(system.units[unit], model, scenario, amb_model,
                                          variables[unit]) for unit in order}
    values[SIGNALS_COMPONENT] = _signal_parameters(scenario, model)
    resources = _resources(paths)
    components = []
    for unit in (*order, SIGNALS_COMPONENT):
        where = f"{name}: units.{unit}"
        table = variables[unit]
        for key in values[unit]:
            if key not in table or table[key].causality != "parameter":
                raise SSPExportError(f"{where}: {paths[unit].name} has no parameter {key!r}")
        parameters = tuple(SSPParameter(key, table[key].kind, value)
                           for key, value in values[unit].items())
        spec = system.units.get(unit)
        renamed = {} if spec is None else {
            k: v for k, v in spec.variables.items() if v and v != k and v in table}
        what = "operation signals" if spec is None else f"role {spec.role}"
        components.append(SSPComponent(
            unit, paths[unit], resources[unit],
            _connectors(table, inputs[unit], set(values[unit]), where), parameters, renamed,
            f"{paths[unit].stem} ({what})"))
    used = {c.unit for comp in components for c in comp.connectors if c.unit}
    sim = scenario.simulation
    experiment = SSPExperiment(0.0, sim.stop_time_s, sim.step_s, (*order, SIGNALS_COMPONENT),
                               sim.coupling, _note(scenario, model))
    return SSPSystem(f"{scenario.info.name}_{amb_model}",
                     f"{scenario.info.description or scenario.info.name} (AMB model "
                     f"{amb_model})", tuple(components), tuple(connections), experiment,
                     _units(list(descriptions.values()), used))


def export_ssp(scenario: Scenario, out: str | Path, amb_model: str | None = None,
               fmu_dir: Path | None = None, standalone: bool = False) -> Path:
    """Write the scenario's system as an SSP 1.0 package (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        The scenario (:func:`~scenarios.runs.scenario_file.load_scenario`): its units,
        connections, the parameter values the master sets, the communication step and
        stop time (s).
    out : path
        The ``.ssp`` file to write (replaced atomically).
    amb_model : str, optional
        ``"nmcm"``, ``"linear"`` or ``"fem-map"``; default the scenario's first AMB model.
    fmu_dir : Path, optional
        Build folder of the FMUs (default ``build/fmus``; built there if out of date).
    standalone : bool
        Package the standalone compiled FMUs (no Python needed), see :func:`ssp_system`.

    Returns
    -------
    Path
        The package written (``out``).

    Examples
    --------
    >>> from scenarios import export_ssp, load_scenario
    >>> scenario = load_scenario("scenarios/fig9_unloaded.toml")
    >>> export_ssp(scenario, "fig9.ssp", "linear")  # doctest: +SKIP
    PosixPath('fig9.ssp')

    Raises
    ------
    SSPExportError
        One line naming the scenario field, the system description's connection or
        the output path.
    """
    out = Path(out)
    if out.is_dir():
        raise SSPExportError(f"--out {out} is a folder; give the .ssp file to write")
    if not out.parent.is_dir():
        raise SSPExportError(f"--out {out}: folder {out.parent} does not exist")
    if out.exists() and not _is_ssp(out):
        raise SSPExportError(f"--out {out}: is not an SSP package (no {SSD_FILE}); nothing "
                             "was touched; give a new .ssp file")
    try:
        check_writable(out.parent, named=out)  # a read-only file system: refused before the build
    except ValueError as exc:
        raise SSPExportError(str(exc)) from None
    try:
        system = ssp_system(scenario, amb_model, fmu_dir, standalone)
    except SSPExportError:
        raise
    except ModelFileError as exc:  # a bad model, system description or FMU: the same line
        raise SSPExportError(str(exc)) from None
    try:
        return write_ssp(system, out)
    except SSPError as exc:
        raise SSPExportError(f"{Path(scenario.source).name}: {exc}") from None
    except OSError as exc:  # disk full meanwhile: the earlier file stays as it was
        raise SSPExportError(f"--out {out}: cannot write: {exc.strerror or exc}; an earlier "
                             f"{out.name} is as it was") from None


def _is_ssp(path: Path) -> bool:
    """True if ``path`` is a zip archive holding an SSP system structure."""
    try:
        with zipfile.ZipFile(path) as archive:
            return SSD_FILE in archive.namelist()
    except (OSError, zipfile.BadZipFile):
        return False
