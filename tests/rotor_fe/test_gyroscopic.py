"""Forward/backward whirl splitting against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rotor_fe.assembly import assemble_elements
from rotor_fe.elements import BearingElement, DiskElement, ShaftElement
from rotor_fe.modal import modal_of_matrices

M_DISK, ID, IP = 10.5, 0.042, 0.082


def _tilt_disk_modes(omega, k_theta, k_trans=1e12):
    """Disk on one node with a translational spring and an angular spring k_theta."""
    g = assemble_elements([DiskElement(0, M_DISK, ID, IP), BearingElement(0, None, k_trans)], 4)
    K = g.K.copy()
    K[2, 2] += k_theta
    K[3, 3] += k_theta
    return modal_of_matrices(g.M, omega * g.G_inner, K)


@pytest.mark.parametrize("omega", [0.0, 300.0, 1000.0, 3000.0, -1000.0])
def test_rigid_disk_tilt_on_angular_spring(omega):
    """w^2 -+ (Ip W / Id) w - k/Id = 0 -> w_f,b = +-Ip W/(2 Id) + sqrt((Ip W/(2 Id))^2 + k/Id)."""
    k_theta = 2.0e4
    res = _tilt_disk_modes(omega, k_theta)
    a = IP * omega / (2 * ID)
    root = np.sqrt(a**2 + k_theta / ID)
    # the tilt modes are the first two (translation is at sqrt(1e12/10.5)/2pi ~ 49 kHz)
    f = np.sort(res.frequencies_hz[:2])
    expected = np.sort([abs(a + root), abs(-a + root)]) / (2 * np.pi)
    assert_allclose(f, expected, rtol=1e-9)
    if omega != 0.0:
        # the root +a + root is forward: the higher mode for W > 0, the lower for W < 0
        higher = int(np.argmax(res.frequencies_hz[:2]))
        assert res.whirl[higher] == ("forward" if omega > 0 else "backward")


def test_tilt_whirl_follows_spin():
    """Forward (higher with W > 0) rises with speed, backward falls."""
    f_prev = None
    for omega in (0.0, 200.0, 500.0, 1000.0):
        f = np.sort(_tilt_disk_modes(omega, 2.0e4).frequencies_hz[:2])
        if f_prev is not None:
            assert f[1] > f_prev[1] and f[0] < f_prev[0]
        f_prev = f


def _overhung(omega, n_el=1):
    """Disk at the tip of a (nearly massless) cantilever of length L.

    One Hermite element reproduces the static tip flexibility exactly; the shaft density
    is 1e-6 kg/m^3, so the FE model is the massless-shaft closed form.
    """
    L, ro, E = 0.3, 0.01, 2.1e11
    els = [ShaftElement(k, L / n_el, ro, 0.0, E, 1e-6) for k in range(n_el)]
    els.append(DiskElement(n_el, M_DISK, ID, IP))
    g = assemble_elements(els, 4 * (n_el + 1))
    keep = np.arange(4, 4 * (n_el + 1))  # clamp node 0
    sub = np.ix_(keep, keep)
    res = modal_of_matrices(g.M[sub], omega * g.G_inner[sub], g.K[sub])
    EI = E * np.pi * ro**4 / 4
    return res, EI, L


@pytest.mark.parametrize("omega", [0.0, 500.0, 2000.0])
def test_overhung_disk_on_massless_cantilever(omega):
    """Closed form from the cantilever tip stiffness in complex coordinates r = x + jy,
    phi = theta_y - j theta_x:  (k11 - m w^2)(k22 - Id w^2 + Ip W w) - k12^2 = 0,
    positive roots forward, negative roots backward whirl."""
    res, EI, L = _overhung(omega)
    k11, k12, k22 = 12 * EI / L**3, -6 * EI / L**2, 4 * EI / L
    # quartic in w: expand the determinant
    p1 = np.array([-M_DISK, 0.0, k11])
    p2 = np.array([-ID, IP * omega, k22])
    roots = np.roots(np.polysub(np.polymul(p1, p2), [k12**2]))
    roots = np.sort(roots.real)
    fw = roots[roots > 0]
    bw = -roots[roots < 0]
    f = res.frequencies_hz[:4]
    expected = np.sort(np.concatenate([fw, bw])) / (2 * np.pi)
    assert_allclose(f, expected, rtol=1e-6)
    # whirl labels: the FE mode nearest each forward root is forward
    for w_f in fw:
        j = int(np.argmin(abs(res.frequencies_hz - w_f / (2 * np.pi))))
        if omega > 0:
            assert res.whirl[j] == "forward"
    for w_b in bw:
        j = int(np.argmin(abs(res.frequencies_hz - w_b / (2 * np.pi))))
        if omega > 0:
            assert res.whirl[j] == "backward"
