"""SSP 1.0 packages of a co-simulation: write one, read back what the engines need.

An SSP (System Structure and Parameterization, Modelica Association, version 1.0) is
a zip holding ``SystemStructure.ssd`` and the FMUs under ``resources/``. The SSD
written by :func:`write_ssp` has

* one ``ssd:Component`` per unit (``source="resources/<file>.fmu"``) with its
  ``ssd:Connectors`` (kind and type Real/Integer/Boolean/String as in the FMU's model
  description, the unit where the FMU defines it) and an inline ``ssv:ParameterSet``
  in its ``ssd:ParameterBindings``: the values the project's master sets;
* one ``ssd:Connection`` per (output, input) pair;
* ``ssd:Units`` for the units the connectors name;
* ``ssd:DefaultExperiment`` (start and stop time) with the Open Simulation
  Platform's annotation (``com.opensimulationplatform``: a fixed-step algorithm with
  the communication step, read by libcosim);
* a vendor annotation (:data:`ANNOTATION_TYPE`) with the step, the master's coupling
  and unit order, and per component the system description's variable names where
  the FMU's differ (so engine results are named like the master's; read back by
  :mod:`scenarios.cosim.ssp.engine_runs`).

The XML prefixes are the conventional ``ssd``, ``ssc``, ``ssv`` (libcosim matches
them literally). Nothing here knows the MSDS: :mod:`scenarios.runs.ssp_export` fills
an :class:`SSPSystem` from a scenario.
"""

from __future__ import annotations

import math
import os
import uuid
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "ANNOTATION_TYPE",
    "SSD_FILE",
    "SSPComponent",
    "SSPConnection",
    "SSPConnector",
    "SSPError",
    "SSPExperiment",
    "SSPParameter",
    "SSPSystem",
    "SSPUnit",
    "ssv_value",
    "system_structure_xml",
    "write_ssp",
]

#: The system structure description in the package.
SSD_FILE = "SystemStructure.ssd"
#: The XML namespaces, by the prefixes written (libcosim matches the prefixes).
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
    "msds": "urn:msds-cosim:ssp-annotations:1.0",
}
#: Type of the project's vendor annotations (root and components).
ANNOTATION_TYPE = "org.msds-cosim"
_KINDS = ("input", "output", "parameter")
_TYPES = ("Real", "Integer", "Boolean", "String")
_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class SSPError(ValueError):
    """Something that cannot be written as (or read from) an SSP 1.0 package; one line."""


@dataclass(frozen=True)
class SSPConnector:
    """A connector: a variable of the component's FMU, by the FMU's own name.

    Parameters
    ----------
    name : str
        The FMU's variable name.
    kind : {"input", "output", "parameter"}
        SSP kind (= the FMI causality).
    type : {"Real", "Integer", "Boolean", "String"}
        FMI type.
    unit : str
        Unit of a Real ("" = none given).
    """

    name: str
    kind: str
    type: str
    unit: str = ""


@dataclass(frozen=True)
class SSPParameter:
    """A parameter value bound to a component (FMU name, FMI type, value)."""

    name: str
    type: str
    value: float | int | bool | str


@dataclass(frozen=True)
class SSPComponent:
    """One FMU instance.

    Parameters
    ----------
    name : str
        Instance name.
    fmu : Path
        The FMU file packed into ``resources/``.
    resource : str
        Its path in the package (``resources/<file>.fmu``).
    connectors : tuple of SSPConnector
    parameters : tuple of SSPParameter
        The values to set before initialisation.
    variables : dict
        The system description's names of the connectors whose FMU name differs
        (system name -> FMU name).
    description : str
        One line for people.
    """

    name: str
    fmu: Path
    resource: str
    connectors: tuple[SSPConnector, ...]
    parameters: tuple[SSPParameter, ...] = ()
    variables: dict[str, str] = field(default_factory=dict)
    description: str = ""


@dataclass(frozen=True)
class SSPConnection:
    """An output of one component feeding an input of another (FMU names)."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str


@dataclass(frozen=True)
class SSPUnit:
    """A unit definition: name and SI base-unit exponents (kg, m, s, A, K, mol, cd, rad)."""

    name: str
    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class SSPExperiment:
    """Default experiment and the master's recommendations.

    Parameters
    ----------
    start_time_s, stop_time_s : float
        Start and stop time (s).
    step_s : float
        Communication step (s).
    order : tuple of str
        Recommended unit order for a Gauss-Seidel engine.
    coupling : str
        The project master's coupling for this scenario.
    note : str
        What an engine should know (one paragraph).
    """

    start_time_s: float
    stop_time_s: float
    step_s: float
    order: tuple[str, ...]
    coupling: str
    note: str = ""


@dataclass(frozen=True)
class SSPSystem:
    """Everything of an SSP package."""

    name: str
    description: str
    components: tuple[SSPComponent, ...]
    connections: tuple[SSPConnection, ...]
    experiment: SSPExperiment
    units: tuple[SSPUnit, ...] = ()


def _number(value: float) -> str:
    """Shortest text that reads back as the same double (xs:double)."""
    if not math.isfinite(value):
        raise SSPError(f"{value!r} is not a finite number")
    return repr(float(value))


def ssv_value(type_: str, value: object, where: str) -> str:
    """``value`` as the text of an ``ssv:<type_> value`` attribute, exactly.

    Raises
    ------
    SSPError
        A value the type cannot hold (naming ``where``).
    """
    if type_ == "Real" and isinstance(value, int | float | np.floating | np.integer):
        if math.isfinite(float(value)):
            return _number(float(value))
    elif type_ == "Integer" and isinstance(value, int | np.integer | float) \
            and float(value).is_integer() and abs(value) < 2**31:
        return str(int(value))
    elif type_ == "Boolean" and isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    elif type_ == "String" and isinstance(value, str):
        return value
    raise SSPError(f"{where}: {value!r} cannot be written as an SSP {type_} parameter")


def _element(tag: str, parent=None, **attributes: object):
    from lxml import etree

    prefix, name = tag.split(":")
    qname = f"{{{NS[prefix]}}}{name}"
    text = {k.rstrip("_"): str(v) for k, v in attributes.items() if v is not None}
    if parent is None:
        return etree.Element(qname, text, nsmap=NS)
    return etree.SubElement(parent, qname, text)


def _annotation(parent, type_: str):
    annotations = _element("ssd:Annotations", parent)
    return _element("ssc:Annotation", annotations, type=type_)


def _component(elements, c: SSPComponent, units: set[str]) -> None:
    comp = _element("ssd:Component", elements, name=c.name, source=c.resource,
                    type="application/x-fmu-sharedlibrary", implementation="CoSimulation",
                    description=c.description or None)
    if c.connectors:
        connectors = _element("ssd:Connectors", comp)
        for con in c.connectors:
            if con.kind not in _KINDS or con.type not in _TYPES:
                raise SSPError(f"component {c.name}: connector {con.name}: kind {con.kind!r} "
                               f"and type {con.type!r} are not SSP 1.0 ({_KINDS}, {_TYPES})")
            element = _element("ssd:Connector", connectors, name=con.name, kind=con.kind)
            unit = con.unit if con.type == "Real" and con.unit in units else None
            _element(f"ssc:{con.type}", element, unit=unit)
    if c.parameters:
        bindings = _element("ssd:ParameterBindings", comp)
        binding = _element("ssd:ParameterBinding", bindings)
        values = _element("ssd:ParameterValues", binding)
        pset = _element("ssv:ParameterSet", values, version="1.0", name=c.name)
        parameters = _element("ssv:Parameters", pset)
        for p in c.parameters:
            parameter = _element("ssv:Parameter", parameters, name=p.name)
            _element(f"ssv:{p.type}", parameter,
                     value=ssv_value(p.type, p.value, f"component {c.name}: parameter {p.name}"))
    unit = _element("msds:Unit", _annotation(comp, ANNOTATION_TYPE), fmu=c.fmu.name)
    for system_name, fmu_name in c.variables.items():
        _element("msds:Variable", unit, system=system_name, fmu=fmu_name)


def system_structure_xml(system: SSPSystem) -> bytes:
    """The ``SystemStructure.ssd`` of a system (UTF-8 XML).

    Raises
    ------
    SSPError
        A connector or a value SSP 1.0 cannot express.
    """
    from lxml import etree

    root = _element("ssd:SystemStructureDescription", None, version="1.0", name=system.name,
                    description=system.description or None, generationTool="msds-cosim")
    sys_element = _element("ssd:System", root, name=system.name)
    elements = _element("ssd:Elements", sys_element)
    unit_names = {u.name for u in system.units}
    for component in system.components:
        _component(elements, component, unit_names)
    if system.connections:
        connections = _element("ssd:Connections", sys_element)
        for c in system.connections:
            _element("ssd:Connection", connections, startElement=c.start_element,
                     startConnector=c.start_connector, endElement=c.end_element,
                     endConnector=c.end_connector)
    if system.units:
        units = _element("ssd:Units", root)
        for u in system.units:
            unit = _element("ssc:Unit", units, name=u.name)
            exponents = {k: e for k, e in zip(_BASE, u.exponents, strict=True) if e}
            _element("ssc:BaseUnit", unit, **exponents,
                     factor=None if u.factor == 1.0 else _number(u.factor),
                     offset=None if u.offset == 0.0 else _number(u.offset))
    e = system.experiment
    experiment = _element("ssd:DefaultExperiment", root, startTime=_number(e.start_time_s),
                          stopTime=_number(e.stop_time_s))
    algorithm = _element("osp:Algorithm", _annotation(experiment, "com.opensimulationplatform"))
    _element("osp:FixedStepAlgorithm", algorithm, baseStepSize=_number(e.step_s))
    master = _element("msds:Master", _annotation(root, ANNOTATION_TYPE), stepSize=_number(e.step_s),
                      coupling=e.coupling, order=" ".join(e.order))
    if e.note:
        _element("msds:Note", master).text = e.note
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def write_ssp(system: SSPSystem, out: str | Path) -> Path:
    """Write the package: ``SystemStructure.ssd`` and each FMU once under ``resources/``.

    Written under a temporary name next to ``out`` and renamed into place.

    Raises
    ------
    SSPError
        ``out`` is a folder, its folder does not exist, an FMU is missing, two
        components give one resource path different files, or the system cannot be
        expressed (see :func:`system_structure_xml`).
    """
    out = Path(out)
    if out.is_dir():
        raise SSPError(f"--out {out} is a folder; give the .ssp file to write")
    if not out.parent.is_dir():
        raise SSPError(f"--out {out}: folder {out.parent} does not exist")
    xml = system_structure_xml(system)
    resources: dict[str, Path] = {}
    for c in system.components:
        if not c.fmu.is_file():
            raise SSPError(f"component {c.name}: FMU file not found: {c.fmu}")
        known = resources.setdefault(c.resource, c.fmu)
        if known.resolve() != c.fmu.resolve():
            raise SSPError(f"component {c.name}: {c.resource} is already {known}")
    partial = out.with_name(f".{out.name}.{uuid.uuid4().hex}.tmp")
    try:
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr(SSD_FILE, xml)
            for resource, fmu in resources.items():
                archive.write(fmu, resource, compress_type=zipfile.ZIP_STORED)
        os.replace(partial, out)
    finally:
        partial.unlink(missing_ok=True)
    return out
