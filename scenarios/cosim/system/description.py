"""The system description: units, their connections and what the master supervises.

A TOML file (the shipped one is ``scenarios/systems/conventional_msds.toml``)::

    [units.<name>]       fmu = "DualRotor" | "AMB" | "Controller" | "<path>.fmu"
                         role = "rotor" | "amb" | "controller" | "none"
                         or, for an external controller over UDP (no fmu, no role):
                         udp = "<host>:<port>", udp_timeout_s, udp_on_timeout,
                         udp_max_timeouts, udp_init_timeout_s, udp_key_file
                         (relative to the file) or udp_insecure = true
    [[connections]]      from = "<unit>.<variable>", to = ["<unit>.<variable>", ...]
                         optional = true: left out where an FMU lacks the variable
    [recording]          exclude = ["<unit>.<variable pattern>", ...] (fnmatch)
    [supervision]        journals = [[x, y], ...] per AMB; currents = [[i_x, i_y], ...]

The pseudo unit ``operation`` offers the scenario's signals ``omega_inner``,
``omega_outer`` (rad/s) and ``load_force`` (N). Variable names are this
description's; a scenario may map them onto a replacement FMU's own names
(:class:`UnitSpec.variables`). The description is data, the master has no
connection in code, so the same file can later be exported as an SSP.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fmus.model_data.records import ModelFileError, read_toml
from scenarios.cosim.udp.link_settings import UDPControllerSettings, parse_address

__all__ = [
    "BUILTIN_FMUS",
    "DEFAULT_SYSTEM_FILE",
    "BASE_OPERATION_SIGNALS",
    "INJECTION_SIGNALS",
    "OPERATION_SIGNALS",
    "ROLES",
    "Connection",
    "SystemDescription",
    "UnitSpec",
    "connection_pairs",
    "load_system",
]

#: The shipped system description (``scenarios/systems/``).
DEFAULT_SYSTEM_FILE = Path(__file__).resolve().parents[2] / "systems" / "conventional_msds.toml"
#: Built-in FMUs (model identifiers of :mod:`fmus.build`).
BUILTIN_FMUS = ("DualRotor", "AMB", "Controller")
#: What the master sets on a unit from the model and scenario.
ROLES = ("rotor", "amb", "controller", "none")
#: Signals of the pseudo unit ``operation``, with their units.
BASE_OPERATION_SIGNALS = {"omega_inner": "rad/s", "omega_outer": "rad/s", "load_force": "N"}
#: The injected sine of a sensitivity test, one signal per controller axis (m).
INJECTION_SIGNALS = {f"d_{a}{n}": "m" for n in (1, 2, 3) for a in ("x_amb", "y_amb")}
#: Every signal of ``operation``: the base ones, then the injection ones.
OPERATION_SIGNALS = {**BASE_OPERATION_SIGNALS, **INJECTION_SIGNALS}


@dataclass(frozen=True)
class UnitSpec:
    """One unit of the system.

    Attributes
    ----------
    name : str
        Instance name.
    fmu : str
        A built-in FMU name or the absolute path of an ``.fmu`` file; ``""`` for a unit
        over UDP.
    role : str
        What the master sets on the unit before initialisation: ``"rotor"``, ``"amb"``
        or ``"controller"`` (that unit's values from the model and the scenario), or
        ``"none"`` (only the explicit ``parameters``).
    variables : dict
        Map from this description's variable names to the FMU's own names (only the
        names that differ).
    parameters : dict
        Explicit parameter values by the FMU's own names, set after the role's.
    udp : UDPControllerSettings, optional
        An external controller over UDP stands in for the unit
        (:mod:`scenarios.cosim.udp.controller_handle`); then ``fmu`` is ``""``.
    """

    name: str
    fmu: str
    role: str = "none"
    variables: dict[str, str] = field(default_factory=dict)
    parameters: dict[str, Any] = field(default_factory=dict)
    udp: UDPControllerSettings | None = None

    @property
    def builtin(self) -> bool:
        """True for a built-in FMU (also runnable natively)."""
        return self.fmu in BUILTIN_FMUS

    @property
    def fmu_file(self) -> bool:
        """True for a replacement FMU file (neither built-in nor over UDP)."""
        return not self.builtin and self.udp is None

    def fmu_name(self, variable: str) -> str:
        """The FMU's own name of a description variable."""
        return self.variables.get(variable, variable)


@dataclass(frozen=True)
class Connection:
    """One output feeding one or more inputs, ``(unit, variable)`` pairs.

    ``optional``: an endpoint whose FMU lacks the variable is left out (the inputs keep
    their start values) instead of being an error, e.g. the interface laws a vendor
    controller does not provide.
    """

    source: tuple[str, str]
    targets: tuple[tuple[str, str], ...]
    optional: bool = False
    #: False: connect variables of different declared units as they are
    convert: bool = True


@dataclass(frozen=True)
class SystemDescription:
    """Units, connections and supervision of a co-simulation."""

    units: dict[str, UnitSpec]
    connections: tuple[Connection, ...]
    journals: tuple[tuple[str, str], ...]
    currents: tuple[tuple[str, str], ...]
    source: str = "<memory>"
    #: ``unit.variable`` patterns (fnmatch) of outputs not recorded.
    unrecorded: tuple[str, ...] = ()
    #: inputs ``(unit, variable)`` left unconnected on purpose (``[inputs] unconnected``)
    unconnected: tuple[tuple[str, str], ...] = ()

    def replace_units(self, overrides: dict[str, UnitSpec]) -> SystemDescription:
        """A copy with some units replaced (by name).

        A variable a replacement maps to ``""`` (its FMU has no such variable) leaves
        the connections: a connection from it is dropped, and so is a target on it;
        the inputs it fed keep their start values.
        """
        units = dict(self.units)
        units.update(overrides)

        def kept(end: tuple[str, str]) -> bool:
            spec = units.get(end[0])
            return spec is None or spec.fmu_name(end[1]) != ""

        connections, unconnected = [], list(self.unconnected)
        for c in self.connections:
            targets = tuple(t for t in c.targets if kept(t))
            if kept(c.source) and targets:
                connections.append(Connection(c.source, targets, c.optional, c.convert))
            elif not kept(c.source):
                unconnected += targets  # left at their start values, as the docstring says
        return SystemDescription(units, tuple(connections), self.journals, self.currents,
                                 self.source, self.unrecorded, tuple(unconnected))


Endpoint = tuple[str, str]


def connection_pairs(system: SystemDescription,
                     exists: Callable[[str, str, str], bool]
                     ) -> tuple[list[tuple[Endpoint, Endpoint]], list[str]]:
    """The (source, target) pairs to make, by description names, and the skipped ones.

    ``exists(unit, variable, causality)`` says whether a unit's FMU has that Real
    ``"output"`` or ``"input"`` (description name; the caller maps it). An optional
    connection is left out where an endpoint is missing (``skipped`` names them); a
    non-optional one is returned whatever ``exists`` says, for the caller to refuse.
    """
    pairs: list[tuple[Endpoint, Endpoint]] = []
    skipped: list[str] = []
    for c in system.connections:
        if c.optional and not exists(*c.source, "output"):
            skipped.append(".".join(c.source))
            continue
        for target in c.targets:
            if c.optional and not exists(*target, "input"):
                skipped.append(".".join(target))
            else:
                pairs.append((c.source, target))
    return pairs, skipped


def _endpoint(text: Any, where: str, units: dict[str, UnitSpec]) -> tuple[str, str]:
    if not isinstance(text, str) or "." not in text:
        raise ModelFileError(f"{where}: expected \"<unit>.<variable>\", got {text!r}")
    unit, variable = text.split(".", 1)
    if unit != "operation" and unit not in units:
        raise ModelFileError(
            f"{where}: unknown unit {unit!r}; expected operation or one of {', '.join(units)}")
    if unit == "operation" and variable not in OPERATION_SIGNALS:
        raise ModelFileError(
            f"{where}: operation has no signal {variable!r}; it has "
            f"{', '.join(OPERATION_SIGNALS)}")
    return unit, variable


#: The keys of a unit over UDP, with the setting each one fills.
_UDP_KEYS = {"udp": "", "udp_timeout_s": "timeout_s", "udp_on_timeout": "on_timeout",
             "udp_max_timeouts": "max_timeouts", "udp_init_timeout_s": "init_timeout_s",
             "udp_key_file": "key_file", "udp_insecure": "insecure"}
#: The type and its description of the keys that are not numbers.
_UDP_TYPES = {"on_timeout": (str, "\"hold\" or \"zero\""), "key_file": (str, "a file path"),
              "insecure": (bool, "true or false")}


def _udp_spec(name: str, table: dict[str, Any], where: str, base_dir: Path) -> UnitSpec:
    """A unit over UDP from its table (one-line errors naming the field); a relative
    ``udp_key_file`` is resolved from ``base_dir``."""
    for key in table:
        if key not in _UDP_KEYS:
            raise ModelFileError(
                f"{where}.{key}: not with udp (the external controller holds its own "
                f"parameters and names); expected one of {', '.join(_UDP_KEYS)}")
    text = table["udp"]
    if not isinstance(text, str):
        raise ModelFileError(f"{where}.udp: expected \"host:port\", got {text!r}")
    try:
        host, port = parse_address(text)
    except ValueError as exc:
        raise ModelFileError(f"{where}.udp: {exc}") from None
    values = {_UDP_KEYS[k]: v for k, v in table.items() if k != "udp"}
    for key, value in values.items():
        kind, wanted = _UDP_TYPES.get(key, ((int, float), "a number"))
        if not isinstance(value, kind) or (isinstance(value, bool) and kind is not bool):
            raise ModelFileError(f"{where}.udp_{key}: expected {wanted}, got {value!r}")
    if "key_file" in values:
        values["key_file"] = (base_dir / values["key_file"]).resolve()
    try:
        settings = UDPControllerSettings(host, port, **values)
    except ValueError as exc:
        raise ModelFileError(f"{where}.{exc}") from None
    return UnitSpec(name, "", "none", udp=settings)


def unit_spec(name: str, table: dict[str, Any], where: str, base_dir: Path) -> UnitSpec:
    """Read one ``[units.<name>]`` table; a relative FMU path is resolved from ``base_dir``.

    A table with ``udp`` is an external controller over UDP (:func:`_udp_spec`).
    """
    if "udp" in table:
        if "fmu" in table:
            raise ModelFileError(f"{where}.fmu: give either fmu or udp, not both")
        return _udp_spec(name, table, where, base_dir)
    allowed = ("fmu", "role", "variables", "parameters")
    for key in table:
        if key not in allowed:
            raise ModelFileError(
                f"{where}.{key}: unknown key; expected one of {', '.join(allowed)}")
    fmu = table.get("fmu")
    if not isinstance(fmu, str) or not fmu:
        raise ModelFileError(f"{where}.fmu: expected a built-in FMU name "
                             f"({', '.join(BUILTIN_FMUS)}), a path to an .fmu file, or "
                             "udp = \"host:port\" instead of fmu")
    if fmu not in BUILTIN_FMUS:
        path = (base_dir / fmu).resolve()
        if path.suffix != ".fmu":
            raise ModelFileError(f"{where}.fmu: {fmu!r} is neither a built-in FMU "
                                 f"({', '.join(BUILTIN_FMUS)}) nor an .fmu file")
        fmu = str(path)
    role = table.get("role", "none")
    if role not in ROLES:
        raise ModelFileError(f"{where}.role: expected one of {', '.join(ROLES)}, got {role!r}")
    variables = table.get("variables", {})
    if not isinstance(variables, dict) or not all(
            isinstance(v, str) for v in variables.values()):
        raise ModelFileError(f"{where}.variables: expected a table of strings")
    parameters = table.get("parameters", {})
    if not isinstance(parameters, dict):
        raise ModelFileError(f"{where}.parameters: expected a table")
    return UnitSpec(name, fmu, role, dict(variables), dict(parameters))


def load_system(path: str | Path | None = None) -> SystemDescription:
    """Read a system description; ``None`` reads the shipped conventional MSDS.

    Raises
    ------
    ModelFileError
        One line naming the file and the field.
    """
    path = Path(path) if path is not None else DEFAULT_SYSTEM_FILE
    data = read_toml(path, "system description")
    name = path.name
    for key in data:
        if key not in ("units", "connections", "supervision", "recording", "inputs"):
            raise ModelFileError(f"{name}: {key}: unknown section; expected units, connections, "
                                 "supervision, recording, inputs")
    units = {n: unit_spec(n, t, f"{name}: units.{n}", path.parent)
             for n, t in data.get("units", {}).items()}
    if not units:
        raise ModelFileError(f"{name}: units: at least one unit is required")
    connections = []
    fed: dict[tuple[str, str], str] = {}
    for k, table in enumerate(data.get("connections", [])):
        where = f"{name}: connections[{k}]"
        extra = set(table) - {"from", "to", "optional", "convert"}
        if extra:
            raise ModelFileError(f"{where}.{sorted(extra)[0]}: unknown key; expected from, to, "
                                 "optional, convert")
        optional, convert = table.get("optional", False), table.get("convert", True)
        for key, flag in (("optional", optional), ("convert", convert)):
            if not isinstance(flag, bool):
                raise ModelFileError(f"{where}.{key}: expected true or false, got {flag!r}")
        source = _endpoint(table.get("from"), f"{where}.from", units)
        targets = table.get("to")
        if not isinstance(targets, list) or not targets:
            raise ModelFileError(f"{where}.to: expected a non-empty array of \"<unit>.<variable>\"")
        ends = tuple(_endpoint(t, f"{where}.to[{j}]", units) for j, t in enumerate(targets))
        for end in ends:
            if end[0] == "operation":
                raise ModelFileError(f"{where}.to: operation signals cannot be inputs")
            if end in fed:
                raise ModelFileError(f"{where}.to: {'.'.join(end)} is already fed by {fed[end]}")
            fed[end] = ".".join(source)
        connections.append(Connection(source, ends, optional, convert))
    sup = data.get("supervision", {})
    pairs = {}
    for key in ("journals", "currents"):
        value = sup.get(key, [])
        if not isinstance(value, list) or not all(
                isinstance(p, list) and len(p) == 2 for p in value):
            raise ModelFileError(f"{name}: supervision.{key}: expected an array of [x, y] pairs")
        pairs[key] = tuple(
            (".".join(_endpoint(p[0], f"{name}: supervision.{key}", units)),
             ".".join(_endpoint(p[1], f"{name}: supervision.{key}", units))) for p in value)
    recording = data.get("recording", {})
    if not isinstance(recording, dict) or set(recording) - {"exclude"}:
        raise ModelFileError(f"{name}: recording: expected a table with the key exclude")
    exclude = recording.get("exclude", [])
    if not isinstance(exclude, list) or not all(isinstance(e, str) and "." in e
                                                for e in exclude):
        raise ModelFileError(f"{name}: recording.exclude: expected an array of "
                             "\"<unit>.<variable pattern>\" strings")
    inputs = data.get("inputs", {})
    listed = inputs.get("unconnected", []) if isinstance(inputs, dict) else None
    if not isinstance(listed, list) or set(inputs) - {"unconnected"}:
        raise ModelFileError(f"{name}: inputs: expected a table with the key unconnected "
                             "(an array of \"<unit>.<variable>\")")
    unconnected = tuple(_endpoint(e, f"{name}: inputs.unconnected[{j}]", units)
                        for j, e in enumerate(listed))
    return SystemDescription(units, tuple(connections), pairs["journals"], pairs["currents"],
                             str(path), tuple(exclude), unconnected)
