"""Assembly of the dual rotor's global matrices from a :class:`RotorModel`.

FE node numbering (0-based): the inner shaft's FE nodes from left to right, then the
outer shaft's. Each span between consecutive model nodes is split into
``model.elements_per_span`` equal shaft elements; the extra interior FE nodes have no
model number. Global DOF ``4 n + k`` is DOF ``k`` of FE node ``n`` with
``k = 0, 1, 2, 3 -> x, y, theta_x, theta_y`` (see :mod:`rotor_fe.elements` for the
sign conventions). The inner rotor's DOFs therefore come first.

Equation of motion (signed speeds; negative omega_o = counter-rotating outer rotor)::

    M q'' + (C + omega_i G_inner + omega_o G_outer) q' + K q = f
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from rotor_fe.elements import (
    DOFS_PER_NODE,
    BearingElement,
    DiskElement,
    RotorElement,
    ShaftElement,
)
from rotor_fe.parameters import RotorModel, Shaft

__all__ = ["GlobalMatrices", "RotorSystem", "assemble", "assemble_elements"]


@dataclass(frozen=True)
class GlobalMatrices:
    """Global matrices of a set of elements (all n_dof x n_dof).

    ``G_inner`` / ``G_outer`` collect the gyroscopic matrices (per unit speed,
    kg m^2) of the elements of each rotor.
    """

    M: NDArray[np.float64]
    K: NDArray[np.float64]
    C: NDArray[np.float64]
    G_inner: NDArray[np.float64]
    G_outer: NDArray[np.float64]


def assemble_elements(elements: Iterable[RotorElement], n_dof: int) -> GlobalMatrices:
    """Add the elements' local matrices into global ones with ``np.ix_``.

    Parameters
    ----------
    elements : iterable of RotorElement
        Any mix of shaft, disk and bearing elements.
    n_dof : int
        Number of global DOFs.
    """
    M, K, C, Gi, Go = (np.zeros((n_dof, n_dof)) for _ in range(5))
    for element in elements:
        d = element.dofs()
        if d.max() >= n_dof:
            raise ValueError(f"element DOF {int(d.max())} out of range for n_dof = {n_dof}")
        idx = np.ix_(d, d)
        M[idx] += element.M()
        K[idx] += element.K()
        C[idx] += element.C()
        if element.rotor == "inner":
            Gi[idx] += element.G()
        elif element.rotor == "outer":
            Go[idx] += element.G()
    return GlobalMatrices(M=M, K=K, C=C, G_inner=Gi, G_outer=Go)


@dataclass(frozen=True)
class _UnbalanceDof:
    dof_x: int
    dof_y: int
    mass_eccentricity_kg_m: float
    phase_rad: float
    rotor: str


@dataclass(frozen=True)
class RotorSystem:
    """Assembled linear dual-rotor model.

    Attributes
    ----------
    model : RotorModel
        The parameters it was built from.
    n_dof : int
        Number of DOFs, 4 per FE node.
    M, K : ndarray (n_dof, n_dof)
        Mass (kg...) and stiffness (N/m...) matrices, including the inter-shaft bearing.
    C : ndarray (n_dof, n_dof)
        Non-rotating damping: inter-shaft bearing + alpha M + beta K (N s/m...).
    G_inner, G_outer : ndarray (n_dof, n_dof)
        Gyroscopic matrices per unit speed of each rotor (kg m^2); the velocity matrix
        is ``C + omega_i G_inner + omega_o G_outer``.
    fe_node_z_m : ndarray (n_fe_nodes,)
        Axial position of every FE node (m).
    fe_node_rotor : tuple of str
        ``"inner"`` or ``"outer"`` for every FE node.
    model_node_fe_index : dict
        Model node number (1-based) -> FE node index (0-based).
    mass_kg : dict
        Total mass of each rotor (kg): shafts, disks and journals.
    """

    model: RotorModel
    n_dof: int
    M: NDArray[np.float64]
    K: NDArray[np.float64]
    C: NDArray[np.float64]
    G_inner: NDArray[np.float64]
    G_outer: NDArray[np.float64]
    fe_node_z_m: NDArray[np.float64]
    fe_node_rotor: tuple[str, ...]
    model_node_fe_index: dict[int, int]
    mass_kg: dict[str, float]
    _unbalances: tuple[_UnbalanceDof, ...] = field(repr=False, default=())

    @property
    def n_fe_nodes(self) -> int:
        """Number of FE nodes."""
        return len(self.fe_node_z_m)

    def velocity_matrix(self, omega_inner_rad_s: float, omega_outer_rad_s: float) -> NDArray:
        """``C + omega_i G_inner + omega_o G_outer`` (N s/m...) for signed speeds (rad/s)."""
        return self.C + omega_inner_rad_s * self.G_inner + omega_outer_rad_s * self.G_outer

    def fe_node(self, node: int) -> int:
        """FE node index (0-based) of a model node number (1-based)."""
        if node not in self.model_node_fe_index:
            raise ValueError(f"node must be a model node in 1..{len(self.model_node_fe_index)}, "
                             f"got {node!r}")
        return self.model_node_fe_index[node]

    def translation_dofs(self, node: int) -> tuple[int, int]:
        """Global indices of the x and y DOFs of model node ``node`` (1-based)."""
        base = DOFS_PER_NODE * self.fe_node(node)
        return base, base + 1

    def rotor_of_dof(self) -> NDArray[np.str_]:
        """Array (n_dof,) of ``"inner"`` / ``"outer"``: the rotor each DOF belongs to."""
        return np.repeat(np.array(self.fe_node_rotor), DOFS_PER_NODE)

    def rotor_dofs(self, rotor: str) -> NDArray[np.intp]:
        """Global DOF indices of ``"inner"`` or ``"outer"``."""
        if rotor not in ("inner", "outer"):
            raise ValueError(f"rotor must be 'inner' or 'outer', got {rotor!r}")
        return np.flatnonzero(self.rotor_of_dof() == rotor)

    def force_input_matrix(self, nodes: Sequence[int]) -> NDArray[np.float64]:
        """Input matrix B (n_dof, 2 len(nodes)), columns ``[fx_n1, fy_n1, fx_n2, ...]``.

        ``B @ u`` spreads nodal forces (N) onto the DOFs; ``B.T @ q`` reads the x and y
        displacements (m) of the nodes.
        """
        B = np.zeros((self.n_dof, 2 * len(nodes)))
        for k, node in enumerate(nodes):
            dx, dy = self.translation_dofs(node)
            B[dx, 2 * k] = 1.0
            B[dy, 2 * k + 1] = 1.0
        return B

    def unbalance_force(
        self,
        angle_inner_rad: float,
        angle_outer_rad: float,
        omega_inner_rad_s: float,
        omega_outer_rad_s: float,
        alpha_inner_rad_s2: float = 0.0,
        alpha_outer_rad_s2: float = 0.0,
        out: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """Unbalance force vector (N) for given rotor angles, speeds and accelerations.

        Each unbalance m e at angle ``phi = rotor angle + phase`` gives at its node
        ``m e (phi'^2 cos phi + phi'' sin phi, phi'^2 sin phi - phi'' cos phi)``.

        Parameters
        ----------
        angle_inner_rad, angle_outer_rad : float
            Rotor angles (rad), signed like the speeds.
        omega_inner_rad_s, omega_outer_rad_s : float
            Signed speeds phi' (rad/s).
        alpha_inner_rad_s2, alpha_outer_rad_s2 : float
            Angular accelerations phi'' (rad/s^2).
        out : ndarray (n_dof,), optional
            Filled in place and returned (no allocation).
        """
        if out is None:
            out = np.zeros(self.n_dof)
        else:
            out.fill(0.0)
        for u in self._unbalances:
            if u.rotor == "inner":
                phi, w, a = angle_inner_rad + u.phase_rad, omega_inner_rad_s, alpha_inner_rad_s2
            else:
                phi, w, a = angle_outer_rad + u.phase_rad, omega_outer_rad_s, alpha_outer_rad_s2
            c, s = math.cos(phi), math.sin(phi)
            out[u.dof_x] += u.mass_eccentricity_kg_m * (w * w * c + a * s)
            out[u.dof_y] += u.mass_eccentricity_kg_m * (w * w * s - a * c)
        return out

    @property
    def unbalances(self) -> tuple[_UnbalanceDof, ...]:
        """The unbalances as (dof_x, dof_y, m e in kg m, phase in rad, rotor) records."""
        return self._unbalances

    def unbalance_phasors(self) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """Complex unbalance force vectors per unit omega^2 (kg m): ``(F_i, F_o)``.

        At constant signed speeds the unbalance force is
        ``Re(F_i omega_i^2 exp(j omega_i t) + F_o omega_o^2 exp(j omega_o t))``
        with rotor angles ``omega t``: ``F[x] = m e exp(j phase)``,
        ``F[y] = -j m e exp(j phase)``.
        """
        F = {"inner": np.zeros(self.n_dof, complex), "outer": np.zeros(self.n_dof, complex)}
        for u in self._unbalances:
            me = u.mass_eccentricity_kg_m * np.exp(1j * u.phase_rad)
            F[u.rotor][u.dof_x] += me
            F[u.rotor][u.dof_y] += -1j * me
        return F["inner"], F["outer"]


def _shaft_mesh(shaft: Shaft, n_per_span: int) -> tuple[NDArray, list[int]]:
    """FE node positions of a shaft and the local FE index of each model node."""
    z = [shaft.node_z_m[0]]
    model_index = [0]
    for a, b in zip(shaft.node_z_m, shaft.node_z_m[1:], strict=False):
        # positions from the span ends, never by accumulation
        z.extend(a + (b - a) * k / n_per_span for k in range(1, n_per_span))
        z.append(b)
        model_index.append(len(z) - 1)
    return np.array(z), model_index


def assemble(model: RotorModel) -> RotorSystem:
    """Build the :class:`RotorSystem` of a :class:`RotorModel`.

    Shafts -> :class:`ShaftElement` (with rotary inertia), disks and journals ->
    :class:`DiskElement`, the inter-shaft bearing -> :class:`BearingElement` between
    its two nodes (stiffness in K, damping in C). Rayleigh damping
    ``alpha M + beta K`` is added to C (K here includes the inter-shaft bearing).
    """
    mat = model.material
    elements: list[RotorElement] = []
    z_all: list[NDArray] = []
    rotor_of_node: list[str] = []
    node_map: dict[int, int] = {}
    mass = {"inner": 0.0, "outer": 0.0}
    offset = 0
    for shaft in (model.inner_shaft, model.outer_shaft):
        z, model_index = _shaft_mesh(shaft, model.elements_per_span)
        for number, local in zip(shaft.nodes, model_index, strict=True):
            node_map[number] = offset + local
        for k in range(len(z) - 1):
            el = ShaftElement(
                offset + k, float(z[k + 1] - z[k]), shaft.outer_radius_m, shaft.inner_radius_m,
                mat.youngs_modulus_pa, mat.density_kg_m3, rotor=shaft.name,  # type: ignore[arg-type]
            )
            mass[shaft.name] += el.mass_kg
            elements.append(el)
        z_all.append(z)
        rotor_of_node.extend([shaft.name] * len(z))
        offset += len(z)
    for d in model.disks + model.journals:
        rotor = model.shaft_of_node(d.node).name
        elements.append(
            DiskElement(node_map[d.node], d.mass_kg, d.diametral_inertia_kg_m2,
                        d.polar_inertia_kg_m2, rotor=rotor)  # type: ignore[arg-type]
        )
        mass[rotor] += d.mass_kg
    b = model.inter_shaft_bearing
    elements.append(
        BearingElement(node_map[b.node_a], node_map[b.node_b], b.stiffness_n_m, b.damping_ns_m)
    )
    n_dof = DOFS_PER_NODE * offset
    g = assemble_elements(elements, n_dof)
    C = g.C + model.rayleigh_alpha_1_s * g.M + model.rayleigh_beta_s * g.K
    unbalances = []
    for u in model.unbalances:
        disk = model.disk(u.disk)
        base = DOFS_PER_NODE * node_map[disk.node]
        unbalances.append(
            _UnbalanceDof(base, base + 1, disk.mass_kg * u.eccentricity_m, u.phase_rad,
                          model.shaft_of_node(disk.node).name)
        )
    arrays = (g.M, g.K, C, g.G_inner, g.G_outer)
    for a in arrays:
        a.flags.writeable = False
    z_fe = np.concatenate(z_all)
    z_fe.flags.writeable = False
    return RotorSystem(
        model=model, n_dof=n_dof, M=g.M, K=g.K, C=C, G_inner=g.G_inner, G_outer=g.G_outer,
        fe_node_z_m=z_fe, fe_node_rotor=tuple(rotor_of_node), model_node_fe_index=node_map,
        mass_kg=mass, _unbalances=tuple(unbalances),
    )
