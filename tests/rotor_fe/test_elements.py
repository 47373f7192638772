"""Element matrices against independent quadrature of the Hermite shape functions."""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre
from numpy.testing import assert_allclose

from rotor_fe.elements import BearingElement, DiskElement, ShaftElement


def _hermite(xi: np.ndarray, L: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite N, dN/dz, d2N/dz2 at xi in [0, 1] for DOFs (w1, w1', w2, w2')."""
    N = np.array([1 - 3 * xi**2 + 2 * xi**3, L * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, L * (-(xi**2) + xi**3)])
    dN = np.array([-6 * xi + 6 * xi**2, L * (1 - 4 * xi + 3 * xi**2),
                   6 * xi - 6 * xi**2, L * (-2 * xi + 3 * xi**2)]) / L
    d2N = np.array([-6 + 12 * xi, L * (-4 + 6 * xi), 6 - 12 * xi, L * (-2 + 6 * xi)]) / L**2
    return N, dN, d2N


def _quadrature(L: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x, w = legendre.leggauss(6)  # exact for degree 11
    xi, w = (x + 1) / 2, w / 2 * L
    N, dN, d2N = _hermite(xi, L)
    return (N * w) @ N.T, (dN * w) @ dN.T, (d2N * w) @ d2N.T


def test_shaft_element_matches_quadrature_in_each_bending_plane():
    L, ro, ri, E, rho = 0.137, 0.02, 0.015, 2.1e11, 7850.0
    el = ShaftElement(0, L, ro, ri, E, rho)
    A, I_AREA = np.pi * (ro**2 - ri**2), np.pi * (ro**4 - ri**4) / 4
    mt, mr, kb = _quadrature(L)
    xz = [0, 3, 4, 7]          # x1, ty1, x2, ty2
    yz = [1, 2, 5, 6]          # y1, tx1, y2, tx2 with dy/dz = -tx
    s = np.diag([1.0, -1.0, 1.0, -1.0])
    assert_allclose(el.M()[np.ix_(xz, xz)], rho * A * mt + rho * I_AREA * mr, rtol=1e-12)
    assert_allclose(el.K()[np.ix_(xz, xz)], E * I_AREA * kb, rtol=1e-12)
    assert_allclose(s @ el.M()[np.ix_(yz, yz)] @ s, rho * A * mt + rho * I_AREA * mr, rtol=1e-12)
    assert_allclose(s @ el.K()[np.ix_(yz, yz)] @ s, E * I_AREA * kb, rtol=1e-12)
    # gyroscopic: G couples the planes only, polar inertia 2 rho I_AREA per length
    G = el.G()
    assert_allclose(G, -G.T, atol=0)
    assert_allclose(G[np.ix_(xz, yz)] @ s, 2 * rho * I_AREA * mr, rtol=1e-12)
    assert_allclose(G[np.ix_(xz, xz)], 0.0)
    # rigid translation carries the whole element mass (N1 + N3 = 1)
    el_mass = ShaftElement(0, L, ro, ri, E, rho, rotary_inertia=False)
    assert_allclose(el_mass.M()[np.ix_([0, 4], [0, 4])].sum(), rho * A * L, rtol=1e-12)


def test_rotary_inertia_can_be_switched_off():
    el = ShaftElement(0, 0.1, 0.0125, 0.0075, 2.1e11, 7850.0, rotary_inertia=False)
    mt, _, _ = _quadrature(0.1)
    A = np.pi * (0.0125**2 - 0.0075**2)
    assert_allclose(el.M()[np.ix_([0, 3, 4, 7], [0, 3, 4, 7])], 7850.0 * A * mt, rtol=1e-12)


def test_disk_gyroscopic_sign():
    """I_d tx'' + I_p W ty' = Mx and I_d ty'' - I_p W tx' = My (angular momentum)."""
    d = DiskElement(3, 10.0, 0.04, 0.08, rotor="outer")
    assert list(d.dofs()) == [12, 13, 14, 15]
    assert_allclose(d.M(), np.diag([10.0, 10.0, 0.04, 0.04]))
    G = np.zeros((4, 4))
    G[2, 3], G[3, 2] = 0.08, -0.08
    assert_allclose(d.G(), G)
    assert d.rotor == "outer"


def test_bearing_between_nodes_and_to_ground():
    b = BearingElement(0, 2, 1e6, 100.0)
    assert list(b.dofs()) == [0, 1, 8, 9]
    assert_allclose(b.K() @ np.array([1.0, 0, 1.0, 0]), 0.0)   # rigid translation: no force
    assert_allclose(b.K()[0], [1e6, 0, -1e6, 0])
    assert_allclose(b.C()[1], [0, 100.0, 0, -100.0])
    g = BearingElement(4, None, 2e5, 300.0)
    assert list(g.dofs()) == [16, 17]
    assert_allclose(g.K(), 2e5 * np.eye(2))
    assert g.rotor is None
