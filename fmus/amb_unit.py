"""One radial AMB as a co-simulation unit (the AMB FMU, instantiated once per bearing).

Inputs: the journal position x, y relative to the bearing centre (m) and the
control currents i_x, i_y (A). Outputs: the force on the rotor fx, fy (N), the coil
currents of the pole pairs +x, -x, +y, -y (A) and their gap flux densities (T),
computed from the inputs of the step (no internal state: the force law is
algebraic), and the local affine law at that point per axis,
``f ≈ fx0 + dfx_dx x + dfx_dix i_x`` (:func:`amb_nmcm.force_law.local_affine_law`),
which a rotor unit applies at its own newer position (interface-Jacobian coupling,
:mod:`fmus.interface_coupling`). Parameters: ``model`` (``"nmcm"`` | ``"linear"``)
and every field of :class:`amb_nmcm.parameters.AMBParameters`, its geometry and its
steel, under the same names as the model file's ``[amb]`` table (``air_gap_m``,
``geometry.pole_height_m``, ``steel.power_exponent`` ...). The current and
displacement stiffness at the centre, k_i and k_s, are calculated parameters.
"""

from __future__ import annotations

import dataclasses
import re
import typing

from amb_nmcm.errors import ParameterError
from amb_nmcm.force_interface import ForceLaw
from amb_nmcm.force_law import linearize, local_affine_law, make_force_law
from amb_nmcm.parameters import AMBParameters, NMCMGeometry, SteelBHCurve
from fmus.model_data.amb_section import load_amb
from fmus.ports import CoSimUnit, Port, UnitParameterError, input_, output, parameter

__all__ = ["AMBUnit", "amb_parameter_values"]

#: Unit of a parameter from the suffix of its field name (longest suffix first).
_SUFFIX_UNITS = (("_a_m", "A/m"), ("_m2", "m2"), ("_rad", "rad"), ("_m", "m"), ("_a", "A"))
_PAIRS = ("xp", "xn", "yp", "yn")
_PAIR_TEXT = {"xp": "+x", "xn": "-x", "yp": "+y", "yn": "-y"}


def _attribute_docs(cls: type) -> dict[str, str]:
    """First sentence of each entry of a numpydoc ``Attributes`` section."""
    doc = cls.__doc__ or ""
    section = doc.split("Attributes\n", 1)[-1]
    found: dict[str, str] = {}
    for match in re.finditer(r"^    (\w[\w, ]*) : [^\n]+\n((?:        [^\n]*\n?)+)", section,
                             re.MULTILINE):
        text = " ".join(line.strip() for line in match.group(2).splitlines())
        for name in match.group(1).split(","):
            found[name.strip()] = text.split("; ")[0].rstrip(".")
    return found


def _unit_of(name: str) -> str:
    for suffix, unit in _SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit
    return "1"


def _record_ports(cls: type, default: object, prefix: str = "") -> list[Port]:
    docs = _attribute_docs(cls)
    ports: list[Port] = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        value = getattr(default, f.name)
        if dataclasses.is_dataclass(value):
            ports += _record_ports(type(value), value, f"{prefix}{f.name}.")
            continue
        kind = {bool: "Boolean", str: "String", int: "Integer"}.get(hints[f.name], "Real")
        start = float(value) if kind == "Real" else value
        ports.append(parameter(f"{prefix}{f.name}", _unit_of(f.name), docs.get(f.name, f.name),
                               start, kind))
    return ports


def _ports() -> tuple[Port, ...]:
    ports = [
        input_("x", "m", "journal x displacement from the bearing centre"),
        input_("y", "m", "journal y displacement from the bearing centre"),
        input_("i_x", "A", "control current of the x pole pairs (+x carries I_b + i_x)"),
        input_("i_y", "A", "control current of the y pole pairs (+y carries I_b + i_y)"),
        output("fx", "N", "bearing force on the rotor along x"),
        output("fy", "N", "bearing force on the rotor along y"),
    ]
    ports += [output(f"i_coil_{p}", "A", f"coil current of the {_PAIR_TEXT[p]} pole pair")
              for p in _PAIRS]
    ports += [output(f"b_{p}", "T", f"gap flux density under the {_PAIR_TEXT[p]} pole pair")
              for p in _PAIRS]
    for axis in ("x", "y"):
        ports += [
            output(f"f{axis}0", "N", f"force along {axis} of the local affine law at zero "
                   "displacement and current"),
            output(f"df{axis}_d{axis}", "N/m", f"derivative of f{axis} in {axis} at the "
                   "present operating point"),
            output(f"df{axis}_di{axis}", "N/A", f"derivative of f{axis} in i_{axis} at the "
                   "present operating point"),
        ]
    ports += [
        Port("k_i", "calculatedParameter", "N/A", "current stiffness at the centre", 0.0),
        Port("k_s", "calculatedParameter", "N/m",
             "displacement stiffness at the centre (> 0: negative stiffness)", 0.0),
    ]
    ports += _record_ports(AMBParameters, load_amb())
    return tuple(ports)


def amb_parameter_values(params: AMBParameters) -> dict[str, float | int | bool | str]:
    """The unit's parameter values (by port name) that reproduce ``params``."""
    values: dict[str, float | int | bool | str] = {}

    def walk(record: object, prefix: str) -> None:
        for f in dataclasses.fields(record):
            value = getattr(record, f.name)
            if dataclasses.is_dataclass(value):
                walk(value, f"{prefix}{f.name}.")
            else:
                values[f"{prefix}{f.name}"] = value

    walk(params, "")
    return values


class AMBUnit(CoSimUnit):
    """Memoryless AMB force law; see the module docstring."""

    ports = _ports()

    def __init__(self) -> None:
        super().__init__()
        vr = self.value_reference
        self._vr_in = tuple(vr(n) for n in ("x", "y", "i_x", "i_y"))
        self._vr_out = tuple(vr(n) for n in ("fx", "fy")) + tuple(
            vr(f"i_coil_{p}") for p in _PAIRS) + tuple(vr(f"b_{p}") for p in _PAIRS)
        self._vr_law = tuple(vr(n) for n in ("fx0", "fy0", "dfx_dx", "dfy_dy", "dfx_dix",
                                             "dfy_diy"))
        self.law: ForceLaw | None = None

    def amb_parameters(self) -> AMBParameters:
        """The bearing parameters set on the unit."""

        def build(cls: type, prefix: str) -> object:
            kwargs = {}
            for f in dataclasses.fields(cls):
                name = f"{prefix}{f.name}"
                if f.name == "geometry":
                    kwargs[f.name] = build(NMCMGeometry, f"{name}.")
                elif f.name == "steel":
                    kwargs[f.name] = build(SteelBHCurve, f"{name}.")
                else:
                    kwargs[f.name] = self.get(name)
            return cls(**kwargs)

        try:
            return typing.cast(AMBParameters, build(AMBParameters, ""))
        except ParameterError as exc:
            raise UnitParameterError(f"AMB {exc}") from None

    def initialise(self, start_time_s: float, resources_dir: str | None) -> None:
        """Build the force law; k_i, k_s at the centre; outputs from the present inputs."""
        self.law = make_force_law(self.amb_parameters())
        k_i, k_s = linearize(self.law)
        self.set("k_i", k_i)
        self.set("k_s", k_s)
        self._evaluate()

    def _evaluate(self) -> None:
        assert self.law is not None
        real = self.real
        x, y, ix, iy = (float(real[k]) for k in self._vr_in)
        state = self.law.state(x, y, ix, iy)
        for k, value in zip(self._vr_out, state, strict=True):
            real[k] = value
        affine = local_affine_law(self.law, x, y, ix, iy, state[0], state[1])
        for k, value in zip(self._vr_law, affine, strict=True):
            real[k] = value

    def do_step(self, time_s: float, step_s: float) -> None:
        """Forces and magnetic state from the inputs present at the step."""
        if self.law is None:
            raise RuntimeError("AMB: do_step before initialise")
        self._evaluate()
