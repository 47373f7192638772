"""Run an exported SSP in fmpy's SSP engine, :func:`fmpy.ssp.simulation.simulate_ssp`.

What fmpy 0.3 does (``fmpy/ssp/simulation.py``):

* reads the SSD (validated against the SSP 1.0 schema), instantiates the components
  in SSD order: ``instantiate``, ``setupExperiment(start)``, the ``parameter_set``
  *argument* (names ``<component>.<variable>``), ``enterInitializationMode``,
  ``exitInitializationMode`` straight away, with no input set and no output read;
* sets every connector's value to 0.0, then per step, for each component in SSD
  order: sets its input connectors, ``doStep(time, step)``, reads its output
  connectors; only after all components have stepped it copies outputs to inputs
  along the connections: **Jacobi**, order irrelevant;
* ``time += step`` (accumulated, not t0 + k h), ``while time < stop``, one row per
  step at the step's *start* time holding the outputs at its end.

What it does not do, and this runner adds (two fmpy functions wrapped for the call,
restored after; the wrapper of ``instantiate_fmu`` also notes when the stepping
starts):

* the SSD's ``ParameterBindings`` are parsed (:func:`fmpy.ssp.ssd.read_ssd`) but never
  applied: the runner passes them as the ``parameter_set`` argument;
* ``set_value`` raises for String variables: String parameters (the AMB law
  ``model``, the rotor's ``model_file`` …) are set with ``setString``;
* no initialisation pass: every input is 0.0 in the first step (the rotor would start
  at standstill and without AMB laws). With ``initial_outputs=True`` (default) each
  component's outputs are read after its initialisation and copied along the
  connections, as libcosim and the project's master do; ``False`` runs fmpy as it is.

The run's steps are ``round((stop - start) / h)``; the record is every output
connector at t0 + k h, k = 1 … n, named like the master's channels.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from scenarios.cosim.ssp.engine_runs import (
    EngineRun,
    read_ssp_info,
    series_from_columns,
    typed_value,
)
from scenarios.cosim.ssp.package import SSPError

__all__ = ["bound_parameters", "run_fmpy_ssp"]


def bound_parameters(ssd: object) -> object:
    """The SSD's parameter bindings as one fmpy ``ParameterSet`` (``<component>.<name>``).

    ``ssd`` is what :func:`fmpy.ssp.ssd.read_ssd` returns; the values are converted to
    their types (fmpy keeps the XML text).
    """
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components

    parameters = []
    for component in find_components(ssd.system):
        for binding in component.parameterBindings:
            prefix = binding.prefix or ""
            for parameter_set in binding.parameterValues:
                for p in parameter_set.parameters:
                    parameters.append(Parameter(name=f"{component.name}.{prefix}{p.name}",
                                                type=p.type, value=typed_value(p.type, p.value)))
    return ParameterSet(name="bindings", parameters=parameters)


@contextlib.contextmanager
def _fmpy_completed(initial_outputs: bool, clock: list[float],
                    read_back: dict[str, object]) -> Iterator[None]:
    """fmpy.ssp with String parameters and (optionally) initial outputs propagated;
    ``clock[0]`` is set to the time the last component was initialised, ``read_back``
    receives the parameter connectors' values after initialisation."""
    import fmpy.ssp.simulation as sim
    from fmpy.ssp.ssd import get_connections

    set_value, instantiate = sim.set_value, sim.instantiate_fmu

    def set_any_value(component, name, value):
        variable = component.variables[name]
        if variable.type == "String":
            component.fmu.setString([variable.valueReference], [str(value)])
        else:
            set_value(component, name, value)

    def get_any_value(component, name):
        variable = component.variables[name]
        if variable.type == "String":
            return component.fmu.getString([variable.valueReference])[0].decode()
        return sim.get_value(component, name)

    def instantiate_and_publish(component, *args, **kwargs):
        instantiate(component, *args, **kwargs)
        for connector in component.connectors:
            if connector.kind == "parameter":
                read_back[f"{component.name}.{connector.name}"] = get_any_value(
                    component, connector.name)
        clock[0] = time.perf_counter()
        if not initial_outputs:
            return
        for connector in component.connectors:
            if connector.kind == "output":
                connector.value = sim.get_value(component, connector.name)
        root = component.parent
        while root.parent is not None:
            root = root.parent
        for start, end in get_connections(root):
            end.value = start.value
        clock[0] = time.perf_counter()

    sim.set_value, sim.instantiate_fmu = set_any_value, instantiate_and_publish
    try:
        yield
    finally:
        sim.set_value, sim.instantiate_fmu = set_value, instantiate


def run_fmpy_ssp(ssp: str | Path, stop_time_s: float | None = None,
                 initial_outputs: bool = True) -> EngineRun:
    """Run a package in :func:`fmpy.ssp.simulate_ssp` (Jacobi, see the module docstring).

    Parameters
    ----------
    ssp : path
        A package written by :func:`scenarios.cosim.ssp.package.write_ssp`.
    stop_time_s : float, optional
        Stop time (s); default the package's default experiment.
    initial_outputs : bool
        Copy the outputs after initialisation along the connections before the first
        step (default); False: fmpy's own behaviour (every input 0.0 in step 1).

    Returns
    -------
    EngineRun
        Every output connector at t0 + k h, k = 1 … n.
    """
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import find_components, read_ssd

    path = Path(ssp)
    info = read_ssp_info(path)
    stop = info.stop_time_s if stop_time_s is None else float(stop_time_s)
    h, t0 = info.step_s, info.start_time_s
    n = int(round((stop - t0) / h))
    if n < 1:
        raise SSPError(f"{path.name}: stop time {stop!r} s leaves no step of {h!r} s")
    started = time.perf_counter()
    ssd = read_ssd(str(path))
    names = [c.name for c in find_components(ssd.system)]
    clash = [(a, b) for a in names for b in names if a != b and b.startswith(a)]
    if clash:  # fmpy assigns parameters by name prefix
        raise SSPError(f"{path.name}: component name {clash[0][0]!r} is a prefix of "
                       f"{clash[0][1]!r}; fmpy.ssp would mix their parameters")
    clock, read_back = [started], {}
    with _fmpy_completed(initial_outputs, clock, read_back):
        rows = simulate_ssp(str(path), start_time=t0, stop_time=t0 + (n - 0.5) * h,
                            step_size=h, parameter_set=bound_parameters(ssd))
    done = time.perf_counter()
    if rows.size != n:
        raise SSPError(f"fmpy.ssp took {rows.size} steps, expected {n}")
    columns = {(c, v): np.asarray(rows[f"{c}.{v}"], dtype=float)
               for c, outputs in info.outputs.items() for v in outputs}
    return EngineRun("fmpy.ssp", series_from_columns(info, columns), n, done - started,
                     done - clock[0], read_back)
