"""What the engine runners share: a package's experiment and names, and the recorded run.

:func:`read_ssp_info` reads from a package written by
:func:`scenarios.cosim.ssp.package.write_ssp` the default experiment, the
communication step (the Open Simulation Platform's fixed-step annotation, else the
project's own), every component's output connectors and the system description's
names of the connectors whose FMU names differ, so each runner
(:mod:`scenarios.cosim.ssp.fmpy_engine`, :mod:`scenarios.cosim.ssp.libcosim_engine`)
returns an :class:`EngineRun` whose channels are named like the master's
(``unit.variable``).
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenarios.cosim.master.recorder import TimeSeries
from scenarios.cosim.ssp.package import NS, SSD_FILE, SSPError

__all__ = ["EngineRun", "SSPInfo", "read_ssp_info", "series_from_columns", "typed_value"]


def typed_value(type_: str, text: str) -> float | int | bool | str:
    """The value of an ``ssv`` parameter's text (Real, Integer, Boolean, String)."""
    if type_ == "Real":
        return float(text)
    if type_ == "Integer":
        return int(text)
    if type_ == "Boolean":
        return text.strip() in ("true", "1")
    return text


@dataclass(frozen=True)
class EngineRun:
    """Recorded outputs of an exported system run in another engine.

    Attributes
    ----------
    engine : str
        Which engine.
    series : TimeSeries
        Every output connector at t0 + k h, k = 1 ... n (s), named ``unit.variable``
        with the system description's names.
    steps : int
        Communication steps taken.
    wall_time_s : float
        Wall time of the whole run (s): loading, instantiation (the FMUs start their
        Python), initialisation, stepping, freeing.
    stepping_time_s : float
        Wall time of the steps alone (s), from the end of the initialisation.
    parameters : dict
        The bound parameters as read back from the instances (``unit.name`` -> value),
        to check the engine applied the package's bindings.
    """

    engine: str
    series: TimeSeries
    steps: int
    wall_time_s: float
    stepping_time_s: float
    parameters: dict[str, float | int | bool | str]

    @property
    def macro_step_us(self) -> float:
        """Stepping wall time per communication step (µs)."""
        return 1e6 * self.stepping_time_s / max(self.steps, 1)


@dataclass(frozen=True)
class SSPInfo:
    """What the engine runners read from an SSD (see :func:`read_ssp_info`).

    Attributes
    ----------
    start_time_s, stop_time_s, step_s : float
        The default experiment and the step (s).
    outputs : dict
        Per component, its output connectors (FMU names), in SSD order.
    system_names : dict
        Per component, FMU name -> the system description's name (where different).
    units : dict
        Unit of each (component, connector) that has one.
    parameters : dict
        Per component, the bound parameters: name -> (FMI type, value).
    """

    start_time_s: float
    stop_time_s: float
    step_s: float
    outputs: dict[str, tuple[str, ...]]
    system_names: dict[str, dict[str, str]]
    units: dict[tuple[str, str], str]
    parameters: dict[str, dict[str, tuple[str, float | int | bool | str]]]

    def channel(self, component: str, connector: str) -> str:
        """The master's channel name ``unit.variable`` of a component's connector."""
        return f"{component}.{self.system_names[component].get(connector, connector)}"

    @property
    def n_steps(self) -> int:
        """Communication steps from start to stop."""
        return int(round((self.stop_time_s - self.start_time_s) / self.step_s))


def read_ssp_info(ssp: str | Path) -> SSPInfo:
    """Experiment, output connectors and name mapping of a package written here.

    Raises
    ------
    SSPError
        Not a readable SSP, or without the step (neither the OSP nor our annotation).
    """
    from lxml import etree

    path = Path(ssp)
    try:
        with zipfile.ZipFile(path) as archive:
            root = etree.fromstring(archive.read(SSD_FILE))
    except (OSError, KeyError, zipfile.BadZipFile, etree.XMLSyntaxError) as exc:
        raise SSPError(f"{path.name}: not a readable SSP ({exc})") from None
    experiment = root.find("ssd:DefaultExperiment", NS)
    step = root.find(".//osp:FixedStepAlgorithm", NS)
    master = root.find(".//msds:Master", NS)
    text = step.get("baseStepSize") if step is not None else (
        master.get("stepSize") if master is not None else None)
    if experiment is None or text is None:
        raise SSPError(f"{path.name}: {SSD_FILE} has no DefaultExperiment with a step size")
    outputs, names, units, parameters = {}, {}, {}, {}
    for comp in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        name = comp.get("name")
        connectors = list(comp.iterfind("ssd:Connectors/ssd:Connector", NS))
        outputs[name] = tuple(c.get("name") for c in connectors if c.get("kind") == "output")
        for c in connectors:
            real = c.find("ssc:Real", NS)
            if real is not None and real.get("unit"):
                units[name, c.get("name")] = real.get("unit")
        parameters[name] = {}
        for p in comp.iterfind(".//ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS):
            value = p[0]
            type_ = etree.QName(value).localname
            parameters[name][p.get("name")] = (type_, typed_value(type_, value.get("value")))
        names[name] = {v.get("fmu"): v.get("system")
                       for v in comp.iterfind(".//msds:Unit/msds:Variable", NS)}
    return SSPInfo(float(experiment.get("startTime", "0")), float(experiment.get("stopTime")),
                   float(text), outputs, names, units, parameters)


def series_from_columns(info: SSPInfo, columns: dict[tuple[str, str], np.ndarray]
                        ) -> TimeSeries:
    """A :class:`TimeSeries` at t0 + k h (k = 1 ... n) of (component, connector) columns,
    named like the master's channels."""
    n = next(iter(columns.values())).size if columns else 0
    t = info.start_time_s + info.step_s * np.arange(1, n + 1)
    keys = list(columns)
    values = np.column_stack([columns[k] for k in keys]) if keys else np.zeros((n, 0))
    names = tuple(info.channel(c, v) for c, v in keys)
    unit_names = tuple(info.units.get(k, "1") for k in keys)
    return TimeSeries(t, names, values, unit_names)
