"""Finite elements of the rotor: shaft, rigid disk and linear bearing.

Every element has the same interface (:class:`RotorElement`): ``dofs()`` gives the
global degree-of-freedom indices the element acts on, and ``M()``, ``K()``, ``C()``
and ``G()`` give its local mass, stiffness, damping and gyroscopic (per unit spin
speed) matrices on those DOFs, in the same order. ``rotor`` tells the assembler which
rotor's speed multiplies ``G()``.

Degrees of freedom and sign conventions
---------------------------------------
The rotor axis is z; x and y complete a right-handed frame. Every FE node ``n`` has
four DOFs, in this order (global index ``4 n + k``)::

    k = 0: x      translation (m)
    k = 1: y      translation (m)
    k = 2: theta_x rotation about +x (rad)
    k = 3: theta_y rotation about +y (rad)

Small rotations by the right-hand rule give the slopes of the deflected axis::

    dx/dz = +theta_y,      dy/dz = -theta_x

so the x-z bending plane has the DOFs ``(x, theta_y)`` and the y-z plane the DOFs
``(y, -theta_x)`` -- the paper's ``q_1`` and ``q_2`` of eq. (5).

Spin is about +z with signed speed Omega (rad/s). The equation of motion is::

    M q'' + (C + Omega G) q' + K q = f

with ``G`` skew-symmetric. For a rigid disk the tilt rows read
``I_d theta_x'' + I_p Omega theta_y' = M_x`` and
``I_d theta_y'' - I_p Omega theta_x' = M_y`` (the rate of change of the angular
momentum ``I_p Omega (theta_y, -theta_x, 1)``), i.e.
``G[theta_x, theta_y] = +I_p``, ``G[theta_y, theta_x] = -I_p``. With this sign a
whirl in the sense of positive spin (x towards y, "forward") stiffens with speed.

The shaft element is an Euler-Bernoulli (Rayleigh) beam with cubic Hermite shape
functions: consistent translational mass, optional rotary inertia of the section,
the section's gyroscopic matrix and bending stiffness. Shear deformation is not
modelled (Timoshenko correction omitted; the shafts of the MSDS have span/diameter
ratios > 2 and the paper uses Euler-Bernoulli elements).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Literal

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DOFS_PER_NODE",
    "BearingElement",
    "DiskElement",
    "RotorElement",
    "RotorName",
    "ShaftElement",
    "node_dofs",
]

DOFS_PER_NODE = 4
"""DOFs per FE node: x, y, theta_x, theta_y."""

RotorName = Literal["inner", "outer"]

# Signed permutation from one node's (x, y, theta_x, theta_y) to the bending-plane
# coordinates (x, theta_y | y, -theta_x): q_plane = _PLANE @ q_node.
_PLANE_NODE = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],  # x
        [0.0, 0.0, 0.0, 1.0],  # theta_y   (= dx/dz)
        [0.0, 1.0, 0.0, 0.0],  # y
        [0.0, 0.0, -1.0, 0.0],  # -theta_x (= dy/dz)
    ]
)


def node_dofs(fe_node: int) -> NDArray[np.intp]:
    """Global DOF indices ``[x, y, theta_x, theta_y]`` of a 0-based FE node."""
    if not isinstance(fe_node, int | np.integer) or fe_node < 0:
        raise ValueError(f"fe_node must be an integer >= 0, got {fe_node!r}")
    return DOFS_PER_NODE * int(fe_node) + np.arange(DOFS_PER_NODE, dtype=np.intp)


class RotorElement(ABC):
    """Common interface of all rotor elements.

    Subclasses return local matrices on the DOFs listed by :meth:`dofs`.
    Matrices that an element does not have are zero.
    """

    rotor: RotorName | None
    """Rotor whose spin speed multiplies :meth:`G` (None: non-rotating element)."""

    @abstractmethod
    def dofs(self) -> NDArray[np.intp]:
        """Global DOF indices of the element's local matrices."""

    def _zeros(self) -> NDArray[np.float64]:
        n = len(self.dofs())
        return np.zeros((n, n))

    def M(self) -> NDArray[np.float64]:
        """Mass matrix (kg, kg m, kg m^2)."""
        return self._zeros()

    def K(self) -> NDArray[np.float64]:
        """Stiffness matrix (N/m, N, N m/rad)."""
        return self._zeros()

    def C(self) -> NDArray[np.float64]:
        """Non-rotating viscous damping matrix (N s/m, ...)."""
        return self._zeros()

    def G(self) -> NDArray[np.float64]:
        """Gyroscopic matrix per unit spin speed (kg m^2), skew-symmetric."""
        return self._zeros()


def _hermite_beam_matrices(length_m: float) -> tuple[NDArray, NDArray, NDArray]:
    """Cubic-Hermite beam integrals for one bending plane, DOFs (w1, w1', w2, w2').

    Returns ``(N^T N, N'^T N', N''^T N'')`` integrated over the element, i.e. the
    translational mass per (rho A), the rotary-inertia matrix per (rho I) and the
    stiffness per (E I).
    """
    L = length_m
    mt = (L / 420.0) * np.array(
        [
            [156.0, 22.0 * L, 54.0, -13.0 * L],
            [22.0 * L, 4.0 * L**2, 13.0 * L, -3.0 * L**2],
            [54.0, 13.0 * L, 156.0, -22.0 * L],
            [-13.0 * L, -3.0 * L**2, -22.0 * L, 4.0 * L**2],
        ]
    )
    mr = (1.0 / (30.0 * L)) * np.array(
        [
            [36.0, 3.0 * L, -36.0, 3.0 * L],
            [3.0 * L, 4.0 * L**2, -3.0 * L, -(L**2)],
            [-36.0, -3.0 * L, 36.0, -3.0 * L],
            [3.0 * L, -(L**2), -3.0 * L, 4.0 * L**2],
        ]
    )
    kb = (1.0 / L**3) * np.array(
        [
            [12.0, 6.0 * L, -12.0, 6.0 * L],
            [6.0 * L, 4.0 * L**2, -6.0 * L, 2.0 * L**2],
            [-12.0, -6.0 * L, 12.0, -6.0 * L],
            [6.0 * L, 2.0 * L**2, -6.0 * L, 4.0 * L**2],
        ]
    )
    return mt, mr, kb


def _planes_to_nodes(a_block: NDArray, b_block: NDArray, ab_block: NDArray) -> NDArray:
    """8x8 element matrix from bending-plane blocks to node DOF order.

    Plane coordinates are ``[x1, ty1, x2, ty2 | y1, -tx1, y2, -tx2]``;
    ``a_block`` acts on the x-z plane, ``b_block`` on the y-z plane and ``ab_block``
    couples them (upper right; lower left is its negative transpose, as for G).
    """
    plane = np.zeros((8, 8))
    plane[:4, :4] = a_block
    plane[4:, 4:] = b_block
    plane[:4, 4:] = ab_block
    plane[4:, :4] = -ab_block.T
    # T maps node DOFs (x1,y1,tx1,ty1,x2,y2,tx2,ty2) to plane coordinates.
    T = np.zeros((8, 8))
    for node in range(2):
        for row in range(4):
            plane_row = (row // 2) * 4 + node * 2 + row % 2
            T[plane_row, 4 * node : 4 * node + 4] = _PLANE_NODE[row]
    return T.T @ plane @ T


class ShaftElement(RotorElement):
    """Euler-Bernoulli hollow circular shaft element between two FE nodes.

    Parameters
    ----------
    fe_node_left : int
        0-based FE node at the element's left end (the right end is the next node).
    length_m : float
        Element length L (m).
    outer_radius_m, inner_radius_m : float
        Section radii r_o > r_i >= 0 (m).
    youngs_modulus_pa : float
        E (Pa).
    density_kg_m3 : float
        rho (kg/m^3).
    rotor : {"inner", "outer"}
        Rotor the shaft belongs to.
    rotary_inertia : bool
        Include the section's rotary inertia rho I (Rayleigh beam). The gyroscopic
        matrix (polar inertia 2 rho I per length) is always included.
    fe_node_right : int, optional
        FE node of the right end, default ``fe_node_left + 1``.
    """

    def __init__(
        self,
        fe_node_left: int,
        length_m: float,
        outer_radius_m: float,
        inner_radius_m: float,
        youngs_modulus_pa: float,
        density_kg_m3: float,
        rotor: RotorName = "inner",
        rotary_inertia: bool = True,
        fe_node_right: int | None = None,
    ) -> None:
        for name, value in (
            ("length_m", length_m),
            ("outer_radius_m", outer_radius_m),
            ("youngs_modulus_pa", youngs_modulus_pa),
            ("density_kg_m3", density_kg_m3),
        ):
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"ShaftElement.{name} must be a finite number > 0, got {value!r}")
        if not math.isfinite(inner_radius_m) or not 0.0 <= inner_radius_m < outer_radius_m:
            raise ValueError(
                f"ShaftElement.inner_radius_m must be in [0, outer_radius_m = {outer_radius_m!r}),"
                f" got {inner_radius_m!r}"
            )
        self.fe_nodes = (fe_node_left, fe_node_left + 1 if fe_node_right is None else fe_node_right)
        self.length_m = float(length_m)
        self.rotor = rotor
        self.rotary_inertia = rotary_inertia
        self.area_m2 = math.pi * (outer_radius_m**2 - inner_radius_m**2)
        self.area_moment_m4 = math.pi * (outer_radius_m**4 - inner_radius_m**4) / 4.0
        self.youngs_modulus_pa = float(youngs_modulus_pa)
        self.density_kg_m3 = float(density_kg_m3)

    @property
    def mass_kg(self) -> float:
        """Element mass rho A L (kg)."""
        return self.density_kg_m3 * self.area_m2 * self.length_m

    def dofs(self) -> NDArray[np.intp]:
        return np.concatenate([node_dofs(n) for n in self.fe_nodes])

    def M(self) -> NDArray[np.float64]:
        mt, mr, _ = _hermite_beam_matrices(self.length_m)
        plane = self.density_kg_m3 * self.area_m2 * mt
        if self.rotary_inertia:
            plane = plane + self.density_kg_m3 * self.area_moment_m4 * mr
        return _planes_to_nodes(plane, plane, np.zeros((4, 4)))

    def K(self) -> NDArray[np.float64]:
        _, _, kb = _hermite_beam_matrices(self.length_m)
        plane = self.youngs_modulus_pa * self.area_moment_m4 * kb
        return _planes_to_nodes(plane, plane, np.zeros((4, 4)))

    def G(self) -> NDArray[np.float64]:
        _, mr, _ = _hermite_beam_matrices(self.length_m)
        polar = 2.0 * self.density_kg_m3 * self.area_moment_m4 * mr
        zero = np.zeros((4, 4))
        return _planes_to_nodes(zero, zero, polar)


class DiskElement(RotorElement):
    """Rigid disk on one FE node: mass m, diametral inertia I_d, polar inertia I_p.

    Parameters
    ----------
    fe_node : int
        0-based FE node.
    mass_kg : float
        m (kg).
    diametral_inertia_kg_m2, polar_inertia_kg_m2 : float
        I_d and I_p (kg m^2).
    rotor : {"inner", "outer"}
        Rotor the disk turns with.
    """

    def __init__(
        self,
        fe_node: int,
        mass_kg: float,
        diametral_inertia_kg_m2: float,
        polar_inertia_kg_m2: float,
        rotor: RotorName = "inner",
    ) -> None:
        for name, value in (
            ("mass_kg", mass_kg),
            ("diametral_inertia_kg_m2", diametral_inertia_kg_m2),
            ("polar_inertia_kg_m2", polar_inertia_kg_m2),
        ):
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"DiskElement.{name} must be a finite number >= 0, got {value!r}")
        self.fe_node = fe_node
        self.mass_kg = float(mass_kg)
        self.diametral_inertia_kg_m2 = float(diametral_inertia_kg_m2)
        self.polar_inertia_kg_m2 = float(polar_inertia_kg_m2)
        self.rotor = rotor

    def dofs(self) -> NDArray[np.intp]:
        return node_dofs(self.fe_node)

    def M(self) -> NDArray[np.float64]:
        m, i_d = self.mass_kg, self.diametral_inertia_kg_m2
        return np.diag([m, m, i_d, i_d])

    def G(self) -> NDArray[np.float64]:
        g = np.zeros((4, 4))
        g[2, 3] = self.polar_inertia_kg_m2
        g[3, 2] = -self.polar_inertia_kg_m2
        return g


class BearingElement(RotorElement):
    """Isotropic linear spring-damper acting on the x and y translations.

    Between two FE nodes (inter-shaft bearing) or, with ``fe_node_b=None``, from one
    node to ground (a support, e.g. an AMB's equivalent stiffness in modal analysis).
    The spring acts on the relative displacement ``q_a - q_b`` in x and in y.

    Parameters
    ----------
    fe_node_a : int
        0-based FE node.
    fe_node_b : int or None
        Second FE node, or None for ground.
    stiffness_n_m : float
        Radial stiffness k (N/m), same in x and y.
    damping_ns_m : float
        Radial viscous damping c (N s/m), same in x and y.
    """

    def __init__(
        self,
        fe_node_a: int,
        fe_node_b: int | None,
        stiffness_n_m: float,
        damping_ns_m: float = 0.0,
    ) -> None:
        for name, value in (("stiffness_n_m", stiffness_n_m), ("damping_ns_m", damping_ns_m)):
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(
                    f"BearingElement.{name} must be a finite number >= 0, got {value!r}"
                )
        if fe_node_b is not None and fe_node_b == fe_node_a:
            raise ValueError(f"BearingElement.fe_node_b must differ from fe_node_a = {fe_node_a}")
        self.fe_node_a = fe_node_a
        self.fe_node_b = fe_node_b
        self.stiffness_n_m = float(stiffness_n_m)
        self.damping_ns_m = float(damping_ns_m)
        self.rotor = None

    def dofs(self) -> NDArray[np.intp]:
        nodes = [self.fe_node_a] if self.fe_node_b is None else [self.fe_node_a, self.fe_node_b]
        return np.concatenate([node_dofs(n)[:2] for n in nodes])

    def _pattern(self) -> NDArray[np.float64]:
        eye = np.eye(2)
        if self.fe_node_b is None:
            return eye
        return np.block([[eye, -eye], [-eye, eye]])

    def K(self) -> NDArray[np.float64]:
        return self.stiffness_n_m * self._pattern()

    def C(self) -> NDArray[np.float64]:
        return self.damping_ns_m * self._pattern()
