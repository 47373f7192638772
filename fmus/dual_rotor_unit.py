"""The FE dual rotor as a co-simulation unit (the DualRotor FMU's behaviour).

Inputs over a communication step ``[t, t + h]`` are held (zero-order hold): the
three AMB forces, the two rotor speeds and the magnitude of a static load on one
disk. The unit advances :class:`rotor_fe.transient.DualRotorStepper` by
``substeps`` Newmark steps of ``h / substeps`` and outputs x, y of every probe
(the three AMB sensor locations, the four disks and both ends of the inter-shaft
bearing) and the two rotor angles at ``t + h``.

AMB coupling (parameter ``amb_coupling``): ``"jacobian"`` (the default) applies the
AMBs' and the controller's interface laws at the rotor's own state, the AMB stiffness
implicitly (:mod:`fmus.interface_coupling`), which keeps a Jacobi master stable and gives
the Gauss-Seidel answer under both; ``"force"`` applies the AMB force inputs ``fx_amb*``,
``fy_amb*`` as given (any AMB unit, no laws). A ``"jacobian"`` rotor whose law inputs
are all still 0 while a force input is not (the forces connected, the laws not) fails
the step with one line instead of running without AMB forces.

The speeds given over a step are taken as the speeds at its end (the stepper
integrates the angle by the trapezoid), so a run-up lags its ramp by one step.
The model comes from the model file (parameter ``model_file``; empty = the
reference model shipped with the unit); the unbalance of each rotor, the load's
disk and direction and the Newmark settings are parameters.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from fmus.interface_coupling import LAWS_CONNECTED, LAWS_MISSING, InterfaceCoupling, coupling_ports
from fmus.model_data.records import reference_model_file
from fmus.model_data.rotor_section import load_rotor
from fmus.ports import CoSimUnit, Port, UnitParameterError, input_, output, parameter
from fmus.rotor_unit_kernel import (
    LAWS_NOT_CONNECTED,
    OK,
    STATUS_TEXT,
    rotor_unit_start,
    rotor_unit_step,
)
from rotor_fe.assembly import RotorSystem, assemble
from rotor_fe.newmark import DEFAULT_BETA, DEFAULT_GAMMA
from rotor_fe.parameters import RotorModel, Unbalance
from rotor_fe.transient import DualRotorStepper

__all__ = ["PROBES", "DualRotorUnit", "probe_nodes", "rotor_unbalance"]

#: Probe names, in output order.
PROBES = ("amb1", "amb2", "amb3", "disk1", "disk2", "disk3", "disk4", "isb_inner", "isb_outer")
_PROBE_TEXT = {
    "amb1": "AMB 1 journal (sensor location)", "amb2": "AMB 2 journal (sensor location)",
    "amb3": "AMB 3 journal (sensor location)", "disk1": "disk 1", "disk2": "disk 2",
    "disk3": "disk 3", "disk4": "disk 4",
    "isb_inner": "inter-shaft bearing, inner-rotor end",
    "isb_outer": "inter-shaft bearing, outer-rotor end",
}


def rotor_unbalance(rotor: RotorModel, inner: bool) -> Unbalance | None:
    """The first unbalance of the model on a disk of the inner (or outer) rotor, if any;
    the one the unit's ``unbalance_inner_*`` (``unbalance_outer_*``) parameters replace."""
    nodes = rotor.inner_shaft.nodes if inner else rotor.outer_shaft.nodes
    return next((u for u in rotor.unbalances if rotor.disk(u.disk).node in nodes), None)


def _reference_unbalance(inner: bool) -> tuple[float, float]:
    """(eccentricity_m, phase_rad) of the reference model's unbalance on one rotor."""
    u = rotor_unbalance(load_rotor(), inner)
    return (0.0, 0.0) if u is None else (u.eccentricity_m, u.phase_rad)


def _ports() -> tuple[Port, ...]:
    ports = []
    for k in (1, 2, 3):
        for axis in ("x", "y"):
            ports.append(input_(f"f{axis}_amb{k}", "N",
                                f"AMB {k} force on the rotor along {axis}"))
    ports += [
        input_("omega_inner", "rad/s", "inner-rotor speed (signed)"),
        input_("omega_outer", "rad/s", "outer-rotor speed (signed; r_s = omega_outer/omega_inner)"),
        input_("load_force", "N", "magnitude of the static load on disk load_disk"),
        *coupling_ports(),
    ]
    for probe in PROBES:
        for axis in ("x", "y"):
            ports.append(output(f"{axis}_{probe}", "m",
                                f"{axis} displacement of the {_PROBE_TEXT[probe]}"))
    ports += [
        output("angle_inner", "rad", "inner-rotor angle, in [-2 pi, 2 pi)"),
        output("angle_outer", "rad", "outer-rotor angle, in [-2 pi, 2 pi)"),
    ]
    e_i, p_i = _reference_unbalance(True)
    e_o, p_o = _reference_unbalance(False)
    ports += [
        parameter("model_file", "1", "model data file (TOML); empty = the shipped reference",
                  "", "String"),
        parameter("unbalance_inner_eccentricity", "m",
                  "mass eccentricity of the inner rotor's unbalanced disk", e_i),
        parameter("unbalance_inner_phase", "rad", "phase of the inner rotor's unbalance", p_i),
        parameter("unbalance_outer_eccentricity", "m",
                  "mass eccentricity of the outer rotor's unbalanced disk", e_o),
        parameter("unbalance_outer_phase", "rad", "phase of the outer rotor's unbalance", p_o),
        parameter("load_disk", "1", "disk (1-4) the load_force input acts on", 1, "Integer"),
        parameter("load_direction", "rad", "direction of the load from +x towards +y",
                  -0.5 * math.pi),
        parameter("newmark_gamma", "1", "Newmark gamma (1/2: average acceleration, no "
                  "numerical damping; > 1/2 damps high modes)", DEFAULT_GAMMA),
        parameter("newmark_beta", "1", "Newmark beta", DEFAULT_BETA),
        parameter("substeps", "1", "Newmark steps per communication step", 1, "Integer"),
        parameter("speed_tolerance", "rad/s",
                  "speed change that rebuilds the Newmark operator (0 = any)", 0.0),
        parameter("amb_coupling", "1", "AMB coupling: force (the fx/fy inputs as given) or "
                  "jacobian (the AMB and controller laws at the rotor's state: stable and "
                  "equal under Jacobi and Gauss-Seidel masters)", "jacobian", "String"),
        parameter("compiled", "1", "the compiled kernels (false: the Python reference "
                  "path, the same numbers)", True, "Boolean"),
    ]
    return tuple(ports)


def probe_nodes(rotor: RotorModel) -> tuple[int, ...]:
    """Model nodes of :data:`PROBES` in a rotor model."""
    disks = [rotor.disk(f"disk{k}").node for k in (1, 2, 3, 4)]
    isb = rotor.inter_shaft_bearing
    return tuple(rotor.amb_nodes) + tuple(disks) + (isb.node_a, isb.node_b)


class DualRotorUnit(CoSimUnit):
    """FE dual rotor with Newmark-beta; see the module docstring."""

    ports = _ports()

    def __init__(self) -> None:
        super().__init__()
        vr = self.value_references
        self._in_forces = vr([f"f{a}_amb{k}" for k in (1, 2, 3) for a in ("x", "y")])
        self._vr_wi, self._vr_wo, self._vr_load = vr(["omega_inner", "omega_outer", "load_force"])
        self._out = vr([f"{a}_{p}" for p in PROBES for a in ("x", "y")])
        self._vr_angles = vr(["angle_inner", "angle_outer"])
        self.system: RotorSystem | None = None
        self.stepper: DualRotorStepper | None = None
        self._forces = np.zeros(6)
        self._load = np.zeros(0)
        self._load_dofs = (0, 0)
        self._substeps = 1
        self._step_s = math.nan
        self.coupling = InterfaceCoupling(self)
        self._jacobian = False
        self._laws_seen = True  # a jacobian rotor has seen a non-zero AMB law input
        self._compiled = True

    def _model(self, resources_dir: str | None) -> RotorModel:
        path = str(self.get("model_file")) or reference_model_file(resources_dir)
        rotor = load_rotor(path)
        unbalances = []
        for inner in (True, False):
            prefix = "unbalance_inner" if inner else "unbalance_outer"
            e = self.real_parameter(f"{prefix}_eccentricity", 0.0)
            phase = self.real_parameter(f"{prefix}_phase")
            modelled = rotor_unbalance(rotor, inner)
            if modelled is None and e > 0.0:
                raise UnitParameterError(
                    f"DualRotor: parameter {prefix}_eccentricity: the model has no unbalanced "
                    "disk on that rotor")
            if modelled is not None:
                unbalances.append(Unbalance(modelled.disk, e, phase))
        return dataclasses.replace(rotor, unbalances=tuple(unbalances))

    def initialise(self, start_time_s: float, resources_dir: str | None) -> None:
        """Assemble the rotor; outputs = the centred rotor (0) and the start angles."""
        rotor = self._model(resources_dir)
        self.system = assemble(rotor)
        disk = int(self.get("load_disk"))
        if disk not in (1, 2, 3, 4):
            raise UnitParameterError(f"DualRotor: parameter load_disk must be 1-4, got {disk}")
        self._substeps = int(self.get("substeps"))
        if self._substeps < 1:
            raise UnitParameterError(
                f"DualRotor: parameter substeps must be >= 1, got {self._substeps}")
        for name in ("newmark_gamma", "newmark_beta"):
            self.real_parameter(name, 0.0, exclusive=True)
        self.real_parameter("speed_tolerance", 0.0)
        coupling = str(self.get("amb_coupling"))
        if coupling not in ("force", "jacobian"):
            raise UnitParameterError(f"DualRotor: parameter amb_coupling must be 'force' or "
                                     f"'jacobian', got {coupling!r}")
        self._jacobian = coupling == "jacobian"
        self._laws_seen = not self._jacobian
        self._compiled = bool(self.get("compiled"))
        self.coupling.compiled = self._compiled
        self._nodes = probe_nodes(rotor)
        self._load = np.zeros(self.system.n_dof)
        self._load_dofs = self.system.translation_dofs(rotor.disk(f"disk{disk}").node)
        self._load_dof_array = np.array(self._load_dofs, dtype=np.intp)
        self._load_values = np.zeros(2)
        direction = self.real_parameter("load_direction")
        self._load_cos, self._load_sin = math.cos(direction), math.sin(direction)
        self.real[self._out] = 0.0
        self.real[self._vr_angles] = 0.0
        self.stepper = None

    def _start(self, step_s: float) -> None:
        """Build the stepper at the first step, when h and the start speeds are known."""
        assert self.system is not None
        self._step_s = step_s
        self.stepper = DualRotorStepper(
            self.system, step_s / self._substeps, output_nodes=self._nodes,
            omega_inner0_rad_s=float(self.real[self._vr_wi]),
            omega_outer0_rad_s=float(self.real[self._vr_wo]),
            gamma=float(self.real[self.value_reference("newmark_gamma")]),
            beta=float(self.real[self.value_reference("newmark_beta")]),
            speed_tolerance_rad_s=float(self.real[self.value_reference("speed_tolerance")]),
            amb_stiffness_n_m=self.coupling.take_nominal_stiffness() if self._jacobian else None,
            compiled=self._compiled,
        )
        if self._compiled:
            self._kernel_args = self._prepare_kernel()
            self._start_args = self._prepare_start(step_s)
            status = rotor_unit_start(*self._start_args)
            if status != OK:
                raise UnitParameterError(f"DualRotor: {STATUS_TEXT[status]}")

    def _prepare_start(self, step_s: float) -> tuple:
        """The argument tuple of :func:`fmus.rotor_unit_kernel.rotor_unit_start` (the
        compiled path's start: the state the stepper was built with, from the kernel)."""
        assert self.stepper is not None and self.system is not None
        a = self.stepper.kernel_arrays()
        real = self.real
        vr = self.value_reference
        return (real, self._kernel_args[1], self._jacobian, self.coupling._force_idx[1].copy(),
                self.coupling.nominal_stiffness_n_m, np.ascontiguousarray(self.system.K),
                a["amb_dofs"], a["x"], a["mats"], a["index"], a["op_state"], a["held"], a["f"],
                a["work"], a["inner"], a["outer"], *a["unbalances"], self._counters,
                float(step_s), self._substeps, float(real[vr("newmark_gamma")]),
                float(real[vr("newmark_beta")]), float(real[vr("speed_tolerance")]),
                np.zeros(1))

    def _prepare_kernel(self) -> tuple:
        """The argument tuple of :func:`fmus.rotor_unit_kernel.rotor_unit_step` (all
        arrays, views into the unit's and the stepper's state)."""
        stepper, coupling = self.stepper, self.coupling
        assert stepper is not None
        a = stepper.kernel_arrays()
        #: [Newmark steps, 1 once an AMB law input was seen (jacobian)]
        self._counters = np.array([stepper.step_count, 0], dtype=np.int64)
        scalars = np.array([self._vr_wi, self._vr_wo, self._vr_load, *self._vr_angles],
                           dtype=np.intp)
        return (self.real, scalars, self._in_forces, self._out, self._jacobian,
                coupling._current_idx, coupling._force_idx, coupling._limit,
                coupling.nominal_stiffness_n_m, a["x"], a["mats"], a["index"], a["op_state"],
                a["f"], a["work"], a["held"], self._counters, stepper.step_s, self._substeps,
                a["inner"], a["outer"], *a["unbalances"], a["amb_dofs"],
                self._load_dof_array, np.array([self._load_cos, self._load_sin]),
                a["out_dofs"], a["output"], self._forces, np.zeros(len(self._forces)),
                np.zeros(len(self._forces)), self._load_values)

    def do_step(self, time_s: float, step_s: float) -> None:
        """Advance the rotor over one communication step with the inputs held."""
        if self.system is None:
            raise RuntimeError("DualRotor: do_step before initialise")
        if self.stepper is None:
            self._start(step_s)
        elif not math.isclose(step_s, self._step_s, rel_tol=1e-9):
            # masters step h = t_(n+1) - t_n with t_n = t0 + n h: round-off of a few ulps
            raise UnitParameterError(
                f"DualRotor: communication step changed from {self._step_s!r} to {step_s!r} s; "
                "this unit needs a fixed step")
        if not self._laws_seen and not self._compiled:  # compiled: in the kernel
            self._check_laws()
        if self._compiled:
            self._step_compiled()
            return
        real = self.real
        np.take(real, self._in_forces, out=self._forces)
        wi, wo = float(real[self._vr_wi]), float(real[self._vr_wo])
        load = float(real[self._vr_load])
        external = None
        if load != 0.0:
            if self._compiled:  # only the two loaded DOFs
                self._load_values[0] = load * self._load_cos
                self._load_values[1] = load * self._load_sin
                external = (self._load_dof_array, self._load_values)
            else:
                self._load[self._load_dofs[0]] = load * self._load_cos
                self._load[self._load_dofs[1]] = load * self._load_sin
                external = self._load
        stepper = self.stepper
        if self._jacobian:
            currents = self.coupling.currents(stepper.amb_displacements)
        for _ in range(self._substeps):
            if self._jacobian:
                self.coupling.forces(stepper.amb_displacements, currents, self._forces)
            out = stepper.advance(self._forces, wi, wo, external)
        real[self._out] = out
        real[self._vr_angles[0]], real[self._vr_angles[1]] = stepper.angles_rad

    def _check_laws(self) -> None:
        """Refuse a step with the force inputs set but the AMB laws not (jacobian)."""
        laws = self.coupling.laws_status(self._in_forces)
        if laws == LAWS_CONNECTED:
            self._laws_seen = True
        elif laws == LAWS_MISSING:
            raise UnitParameterError(f"DualRotor: {STATUS_TEXT[LAWS_NOT_CONNECTED]}")

    def _step_compiled(self) -> None:
        """:meth:`do_step` through :func:`fmus.rotor_unit_kernel.rotor_unit_step`."""
        status = rotor_unit_step(*self._kernel_args)
        if status == LAWS_NOT_CONNECTED:
            raise UnitParameterError(f"DualRotor: {STATUS_TEXT[status]}")
        if status != OK:
            raise ValueError(f"speeds must be finite, got omega_inner="
                             f"{float(self.real[self._vr_wi])!r}, omega_outer="
                             f"{float(self.real[self._vr_wo])!r}")
        self.stepper.integrator.step_count = int(self._counters[0])
