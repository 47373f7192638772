"""Run an exported SSP in libcosim (Open Simulation Platform) through libcosimpy.

libcosim reads the package with its own SSP loader
(:meth:`libcosimpy.CosimExecution.CosimExecution.from_ssp_file`): the components,
the connections, the first parameter set of each component's ``ParameterBindings``
(its "initial values", set in the instantiated state, before
``fmi2SetupExperiment``) and the fixed-step algorithm with the step of the
``com.opensimulationplatform`` annotation of the default experiment. Its fixed-step
algorithm (``fixed_step_algorithm.cpp``):

* initialisation: initial values, ``setupExperiment`` + ``enterInitializationMode``
  for all, then as many passes as there are components of "set the inputs, read the
  outputs, copy along the connections" in initialisation mode, then
  ``exitInitializationMode`` for all and one more copy: every unit's first step sees
  the others' outputs after initialisation;
* each step: every component ``doStep(t_k, h)`` (in parallel on a thread pool, here
  one worker on two cores), then all outputs copied to the inputs: **Jacobi**;
* time is an integer count of nanoseconds: h = 1e-4 s is exact, t_k = k h is
  converted to seconds per call (it can differ from the master's ``t0 + k * h`` by
  an ulp; the units and ``OperationSignals`` take their sample instants from the
  grid, so this does not enter).

The record: a time-series observer on every output connector, steps 1 … n (libcosimpy
0.0.6 drops the last sample of a request that starts at step 0, so step 0 is not
asked for), named like the master's channels; the bound parameters are read back
from the instances after the run through a last-value observer.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from scenarios.cosim.ssp.engine_runs import EngineRun, read_ssp_info, series_from_columns
from scenarios.cosim.ssp.package import SSPError

__all__ = ["run_libcosim"]


def run_libcosim(ssp: str | Path, stop_time_s: float | None = None,
                 log_level: str = "ERROR") -> EngineRun:
    """Run a package in libcosim's fixed-step (Jacobi) algorithm.

    Parameters
    ----------
    ssp : path
        A package written by :func:`scenarios.cosim.ssp.package.write_ssp`.
    stop_time_s : float, optional
        Stop time (s); default the package's default experiment.
    log_level : str
        libcosim's log output level (``TRACE`` … ``FATAL``).

    Returns
    -------
    EngineRun
        Every output connector at t0 + k h, k = 1 … n, and the bound parameters read
        back.

    Raises
    ------
    SSPError
        libcosim refuses the package or a step fails (with libcosim's message).
    """
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    path = Path(ssp).resolve()
    info = read_ssp_info(path)
    stop = info.stop_time_s if stop_time_s is None else float(stop_time_s)
    h, t0 = info.step_s, info.start_time_s
    n = int(round((stop - t0) / h))
    if n < 1:
        raise SSPError(f"{path.name}: stop time {stop!r} s leaves no step of {h!r} s")
    log_output_level(CosimLogLevel[log_level])
    started = time.perf_counter()
    try:
        execution = CosimExecution.from_ssp_file(str(path))
    except AssertionError:
        raise SSPError(f"libcosim refuses {path.name}: {get_last_error_message()}") from None
    # sized to the run: libcosim's default buffer keeps the last 10,000 samples only
    series_observer = CosimObserver.create_time_series(buffer_size=n + 1)
    last_values = CosimObserver.create_last_value()
    execution.add_observer(series_observer)
    execution.add_observer(last_values)
    slaves, references, kinds = {}, {}, {}
    for component in info.outputs:
        index = execution.slave_index_from_instance_name(component)
        if index is None:
            raise SSPError(f"libcosim has no instance {component!r} of {path.name}")
        slaves[component] = index
        for v in execution.slave_variables(index):
            references[component, v.name.decode()] = v.reference
            kinds[component, v.name.decode()] = CosimVariableType(v.type)
    wanted = [(c, v) for c, outputs in info.outputs.items() for v in outputs]
    for c, v in wanted:
        series_observer.start_time_series(slaves[c], references[c, v], CosimVariableType.REAL)
    if not execution.step(1):
        raise SSPError(f"libcosim: initialisation or step 1 failed: {get_last_error_message()}")
    stepping = time.perf_counter()
    if n > 1 and not execution.step(n - 1):
        raise SSPError(f"libcosim: a step failed: {get_last_error_message()}")
    done = time.perf_counter()
    per_step = (done - stepping) / max(n - 1, 1)
    columns = {}
    for c, v in wanted:
        times, steps, values = series_observer.time_series_real_samples(
            slaves[c], references[c, v], from_step=1, sample_count=n)
        if list(steps) != list(range(1, n + 1)):
            raise SSPError(f"libcosim recorded steps {steps[:1]}…{steps[-1:]} of {c}.{v}, "
                           f"expected 1…{n}")
        columns[c, v] = np.asarray(values, dtype=float)
    getters = {CosimVariableType.REAL: last_values.last_real_values,
               CosimVariableType.INTEGER: last_values.last_integer_values,
               CosimVariableType.BOOLEAN: last_values.last_boolean_values,
               CosimVariableType.STRING: last_values.last_string_values}
    read_back = {}
    for c, bound in info.parameters.items():
        for name in bound:
            kind = kinds[c, name]
            value = getters[kind](slaves[c], [references[c, name]])[0]
            read_back[f"{c}.{name}"] = value.decode() if isinstance(value, bytes) else value
    del execution  # frees the instances (before their observers)
    del series_observer, last_values
    wall = time.perf_counter() - started
    return EngineRun("libcosim", series_from_columns(info, columns), n, wall, per_step * n,
                     read_back)
