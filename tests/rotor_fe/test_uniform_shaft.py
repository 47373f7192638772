"""Uniform shaft vs closed-form Euler-Bernoulli natural frequencies.

The FE shaft is meshed with 40 elements and its rotary inertia is switched off, so the
FE model is the same Euler-Bernoulli beam as the closed forms (with rotary inertia the
frequencies of this L/d = 50 shaft drop by ~0.1-1 %). Tolerance 1e-4, tighter than the
required 0.5 %: the cubic Hermite discretisation error at 40 elements is < 1e-5 for
these modes.
"""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from rotor_fe.assembly import assemble_elements
from rotor_fe.elements import ShaftElement
from rotor_fe.modal import modal_of_matrices

E, RHO, RO, RI, L = 2.1e11, 7850.0, 0.01, 0.0, 1.0
A, I_AREA = np.pi * (RO**2 - RI**2), np.pi * (RO**4 - RI**4) / 4


def _shaft(n_el: int, rotary_inertia: bool):
    els = [ShaftElement(k, L / n_el, RO, RI, E, RHO, rotary_inertia=rotary_inertia)
           for k in range(n_el)]
    return assemble_elements(els, 4 * (n_el + 1))


def test_pinned_pinned():
    n_el = 40
    g = _shaft(n_el, rotary_inertia=False)
    pinned = [0, 1, 4 * n_el, 4 * n_el + 1]
    # pins as very stiff ground springs on x and y of the end nodes (keeps 4 DOFs/node)
    K = g.K.copy()
    K[pinned, pinned] += 1e6 * np.max(np.diag(g.K))
    f = modal_of_matrices(g.M, np.zeros_like(g.M), K).frequencies_hz[:8:2]
    n = np.arange(1, 5)
    exact = (n * np.pi / L) ** 2 * np.sqrt(E * I_AREA / (RHO * A)) / (2 * np.pi)
    print("pinned-pinned FE / exact (Hz):", f, exact)
    assert_allclose(f, exact, rtol=1e-4)


def test_free_free():
    n_el = 40
    g = _shaft(n_el, rotary_inertia=False)
    res = modal_of_matrices(g.M, np.zeros_like(g.M), g.K)
    # the rigid-body modes (zero frequency) are not oscillatory: drop them
    f = res.frequencies_hz[res.frequencies_hz > 1.0][:8:2]
    beta_l = np.array([4.7300408, 7.8532046, 10.9956078, 14.1371655])
    exact = beta_l**2 / L**2 * np.sqrt(E * I_AREA / (RHO * A)) / (2 * np.pi)
    print("free-free FE / exact (Hz):", f, exact)
    assert_allclose(f, exact, rtol=1e-4)


def test_rotary_inertia_lowers_frequencies():
    n_el = 40
    f_eb = _free_free_first(n_el, False)
    f_rb = _free_free_first(n_el, True)
    assert np.all(f_rb < f_eb)
    assert np.all(f_rb > 0.98 * f_eb)


def _free_free_first(n_el, rotary_inertia):
    g = _shaft(n_el, rotary_inertia)
    res = modal_of_matrices(g.M, np.zeros_like(g.M), g.K)
    return res.frequencies_hz[res.frequencies_hz > 1.0][:8:2]
