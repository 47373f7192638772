"""Frozen parameter records of the dual-rotor finite-element model.

All values are SI: lengths (m), masses (kg), densities (kg/m^3), stiffness (N/m),
damping (N s/m), angles (rad). Node numbers are the model's global node numbers,
1-based as in the paper (inner rotor nodes 1-5, outer rotor nodes 6-9); mesh
refinement adds interior FE nodes that have no model number.

Every record checks its values when it is built and raises ``ValueError`` naming the
parameter and the offending value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "InterShaftBearing",
    "OperatingPoint",
    "RigidDisk",
    "RotorModel",
    "Shaft",
    "ShaftMaterial",
    "Unbalance",
]


def _require_finite(name: str, value: float) -> None:
    if not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


def _require_positive(name: str, value: float) -> None:
    _require_finite(name, value)
    if value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")


def _require_non_negative(name: str, value: float) -> None:
    _require_finite(name, value)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")


@dataclass(frozen=True)
class ShaftMaterial:
    """Isotropic shaft material.

    Parameters
    ----------
    youngs_modulus_pa : float
        Young's modulus E (Pa).
    poisson_ratio : float
        Poisson's ratio nu (-), in (-1, 0.5).
    density_kg_m3 : float
        Density rho (kg/m^3).
    """

    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float

    def __post_init__(self) -> None:
        _require_positive("youngs_modulus_pa", self.youngs_modulus_pa)
        _require_finite("poisson_ratio", self.poisson_ratio)
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ValueError(f"poisson_ratio must be in (-1, 0.5), got {self.poisson_ratio!r}")
        _require_positive("density_kg_m3", self.density_kg_m3)


@dataclass(frozen=True)
class Shaft:
    """A hollow circular shaft between consecutive model nodes.

    Parameters
    ----------
    name : str
        ``"inner"`` or ``"outer"``: which rotor, and so which speed, the shaft has.
    outer_radius_m : float
        Outer radius r_o (m).
    inner_radius_m : float
        Bore radius r_i (m), 0 <= r_i < r_o.
    node_z_m : tuple of float
        Axial positions of the shaft's model nodes (m), strictly increasing, measured
        from the inner rotor's left end.
    first_node : int
        Global 1-based number of the shaft's first model node.
    """

    name: str
    outer_radius_m: float
    inner_radius_m: float
    node_z_m: tuple[float, ...]
    first_node: int

    def __post_init__(self) -> None:
        if self.name not in ("inner", "outer"):
            raise ValueError(f"shaft name must be 'inner' or 'outer', got {self.name!r}")
        p = f"{self.name}_shaft"
        _require_positive(f"{p}.outer_radius_m", self.outer_radius_m)
        _require_non_negative(f"{p}.inner_radius_m", self.inner_radius_m)
        if self.inner_radius_m >= self.outer_radius_m:
            raise ValueError(
                f"{p}.inner_radius_m must be < outer_radius_m = {self.outer_radius_m!r}, "
                f"got {self.inner_radius_m!r}"
            )
        object.__setattr__(self, "node_z_m", tuple(self.node_z_m))
        if len(self.node_z_m) < 2:
            raise ValueError(f"{p}.node_z_m needs at least 2 nodes, got {self.node_z_m!r}")
        for z in self.node_z_m:
            _require_finite(f"{p}.node_z_m", z)
        for k, (a, b) in enumerate(zip(self.node_z_m, self.node_z_m[1:], strict=False)):
            if b <= a:
                raise ValueError(
                    f"{p}.node_z_m must increase strictly: span {k + 1} has length "
                    f"{b - a!r} m (z = {a!r} -> {b!r})"
                )
        if not isinstance(self.first_node, int) or self.first_node < 1:
            raise ValueError(f"{p}.first_node must be an integer >= 1, got {self.first_node!r}")

    @property
    def nodes(self) -> tuple[int, ...]:
        """Global model node numbers of this shaft."""
        return tuple(range(self.first_node, self.first_node + len(self.node_z_m)))

    @property
    def length_m(self) -> float:
        """Shaft length (m)."""
        return self.node_z_m[-1] - self.node_z_m[0]


@dataclass(frozen=True)
class RigidDisk:
    """A rigid annular disk (or AMB rotor lamination stack) attached to one node.

    Parameters
    ----------
    name : str
        Label, e.g. ``"disk1"`` or ``"amb1"``.
    node : int
        Global model node it sits on.
    density_kg_m3 : float
        Density (kg/m^3).
    thickness_m : float
        Axial thickness t (m).
    outer_radius_m : float
        Outer radius R (m).
    bore_radius_m : float
        Bore radius r (m), 0 <= r < R.
    """

    name: str
    node: int
    density_kg_m3: float
    thickness_m: float
    outer_radius_m: float
    bore_radius_m: float

    def __post_init__(self) -> None:
        p = self.name
        if not isinstance(self.node, int) or self.node < 1:
            raise ValueError(f"{p}.node must be an integer >= 1, got {self.node!r}")
        _require_positive(f"{p}.density_kg_m3", self.density_kg_m3)
        _require_positive(f"{p}.thickness_m", self.thickness_m)
        _require_positive(f"{p}.outer_radius_m", self.outer_radius_m)
        _require_non_negative(f"{p}.bore_radius_m", self.bore_radius_m)
        if self.bore_radius_m >= self.outer_radius_m:
            raise ValueError(
                f"{p}.bore_radius_m must be < outer_radius_m = {self.outer_radius_m!r}, "
                f"got {self.bore_radius_m!r}"
            )

    @property
    def mass_kg(self) -> float:
        r"""Mass :math:`m = \rho \pi (R^2 - r^2) t` (kg)."""
        return (
            self.density_kg_m3
            * math.pi
            * (self.outer_radius_m**2 - self.bore_radius_m**2)
            * self.thickness_m
        )

    @property
    def polar_inertia_kg_m2(self) -> float:
        r"""Polar moment of inertia :math:`I_p = m (R^2 + r^2) / 2` (kg m^2)."""
        return self.mass_kg * (self.outer_radius_m**2 + self.bore_radius_m**2) / 2.0

    @property
    def diametral_inertia_kg_m2(self) -> float:
        r"""Diametral moment of inertia :math:`I_d = m (3 (R^2 + r^2) + t^2) / 12` (kg m^2)."""
        return (
            self.mass_kg
            * (3.0 * (self.outer_radius_m**2 + self.bore_radius_m**2) + self.thickness_m**2)
            / 12.0
        )


@dataclass(frozen=True)
class InterShaftBearing:
    """Linear spring-damper between two nodes, equal in x and y.

    Parameters
    ----------
    node_a, node_b : int
        Global model nodes it joins (one on each rotor).
    stiffness_n_m : float
        Radial stiffness (N/m).
    damping_ns_m : float
        Radial viscous damping (N s/m).
    """

    node_a: int
    node_b: int
    stiffness_n_m: float
    damping_ns_m: float

    def __post_init__(self) -> None:
        for name in ("node_a", "node_b"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"inter_shaft_bearing.{name} must be an integer >= 1, got {v!r}")
        if self.node_a == self.node_b:
            raise ValueError(f"inter_shaft_bearing.node_b must differ from node_a = {self.node_a}")
        _require_non_negative("inter_shaft_bearing.stiffness_n_m", self.stiffness_n_m)
        _require_non_negative("inter_shaft_bearing.damping_ns_m", self.damping_ns_m)


@dataclass(frozen=True)
class Unbalance:
    """Mass unbalance of a disk: its centre of mass off the axis by ``eccentricity_m``.

    The unbalance turns with the rotor the disk belongs to; ``phase_rad`` is its angle
    at t = 0 measured from +x towards +y.

    Parameters
    ----------
    disk : str
        Name of a disk of the model.
    eccentricity_m : float
        Mass eccentricity e (m), >= 0.
    phase_rad : float
        Angular position at t = 0 (rad).
    """

    disk: str
    eccentricity_m: float
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        _require_non_negative(f"unbalance[{self.disk}].eccentricity_m", self.eccentricity_m)
        _require_finite(f"unbalance[{self.disk}].phase_rad", self.phase_rad)


@dataclass(frozen=True)
class OperatingPoint:
    """Rotor speeds.

    Parameters
    ----------
    omega_inner_rad_s : float
        Inner rotor speed omega_i (rad/s).
    speed_ratio : float
        r_s = omega_o / omega_i (-); negative for counter-rotating rotors.
    """

    omega_inner_rad_s: float
    speed_ratio: float = 1.2

    def __post_init__(self) -> None:
        _require_finite("omega_inner_rad_s", self.omega_inner_rad_s)
        _require_finite("speed_ratio", self.speed_ratio)

    @property
    def omega_outer_rad_s(self) -> float:
        """Outer rotor speed omega_o = r_s omega_i (rad/s)."""
        return self.speed_ratio * self.omega_inner_rad_s


@dataclass(frozen=True)
class RotorModel:
    """Everything that defines the dual rotor's finite-element model.

    Parameters
    ----------
    material : ShaftMaterial
        Shaft material (both shafts).
    inner_shaft, outer_shaft : Shaft
        The two shafts; their model nodes must be numbered consecutively, inner first.
    disks : tuple of RigidDisk
        The disks (``disk1`` .. ``disk4`` in the reference model).
    journals : tuple of RigidDisk
        AMB rotor lamination stacks, one per AMB node.
    inter_shaft_bearing : InterShaftBearing
        Bearing joining the rotors.
    unbalances : tuple of Unbalance
        Disk unbalances.
    amb_nodes : tuple of int
        Model nodes of AMB 1, 2, 3 (where the AMB forces act and the sensors read).
    elements_per_span : int
        Shaft elements between consecutive model nodes (1 = the paper's 9-node mesh).
    rayleigh_alpha_1_s : float
        Mass-proportional structural damping alpha (1/s).
    rayleigh_beta_s : float
        Stiffness-proportional structural damping beta (s).
    """

    material: ShaftMaterial
    inner_shaft: Shaft
    outer_shaft: Shaft
    disks: tuple[RigidDisk, ...]
    journals: tuple[RigidDisk, ...]
    inter_shaft_bearing: InterShaftBearing
    unbalances: tuple[Unbalance, ...] = ()
    amb_nodes: tuple[int, ...] = (1, 5, 6)
    elements_per_span: int = 1
    rayleigh_alpha_1_s: float = 0.0
    rayleigh_beta_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("disks", "journals", "unbalances", "amb_nodes"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if self.outer_shaft.first_node != self.inner_shaft.nodes[-1] + 1:
            raise ValueError(
                "outer_shaft.first_node must follow the inner shaft's last node "
                f"{self.inner_shaft.nodes[-1]}, got {self.outer_shaft.first_node}"
            )
        n = self.n_model_nodes
        for d in self.disks + self.journals:
            if d.node > n:
                raise ValueError(f"{d.name}.node must be in 1..{n}, got {d.node}")
        for k, node in enumerate(self.amb_nodes):
            if not isinstance(node, int) or not 1 <= node <= n:
                raise ValueError(f"amb_nodes[{k}] must be a node in 1..{n}, got {node!r}")
        b = self.inter_shaft_bearing
        for name, node in (("node_a", b.node_a), ("node_b", b.node_b)):
            if node > n:
                raise ValueError(f"inter_shaft_bearing.{name} must be in 1..{n}, got {node}")
        names = [d.name for d in self.disks]
        if len(set(names)) != len(names):
            raise ValueError(f"disk names must be unique, got {names}")
        for u in self.unbalances:
            if u.disk not in names:
                raise ValueError(f"unbalance.disk must be one of {names}, got {u.disk!r}")
        if not isinstance(self.elements_per_span, int) or self.elements_per_span < 1:
            raise ValueError(
                f"elements_per_span must be an integer >= 1, got {self.elements_per_span!r}"
            )
        _require_non_negative("rayleigh_alpha_1_s", self.rayleigh_alpha_1_s)
        _require_non_negative("rayleigh_beta_s", self.rayleigh_beta_s)

    @property
    def n_model_nodes(self) -> int:
        """Number of model nodes (9 in the reference model)."""
        return len(self.inner_shaft.node_z_m) + len(self.outer_shaft.node_z_m)

    def shaft_of_node(self, node: int) -> Shaft:
        """The shaft a model node belongs to."""
        if node in self.inner_shaft.nodes:
            return self.inner_shaft
        if node in self.outer_shaft.nodes:
            return self.outer_shaft
        raise ValueError(f"node must be in 1..{self.n_model_nodes}, got {node!r}")

    def node_z_m(self, node: int) -> float:
        """Axial position of a model node (m)."""
        shaft = self.shaft_of_node(node)
        return shaft.node_z_m[node - shaft.first_node]

    def disk(self, name: str) -> RigidDisk:
        """The disk called ``name``."""
        for d in self.disks:
            if d.name == name:
                return d
        raise ValueError(f"disk must be one of {[d.name for d in self.disks]}, got {name!r}")
