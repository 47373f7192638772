"""Half-cosine ramped disk load."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rotor_fe.loads import DiskLoad, half_cosine_ramp


def test_half_cosine_ramp_shape():
    assert half_cosine_ramp(-1.0, 0.0, 0.2) == 0.0
    assert half_cosine_ramp(0.0, 0.0, 0.2) == 0.0
    assert half_cosine_ramp(0.1, 0.0, 0.2) == pytest.approx(0.5, abs=1e-15)
    assert half_cosine_ramp(0.2, 0.0, 0.2) == 1.0
    assert half_cosine_ramp(5.0, 0.0, 0.2) == 1.0
    # smooth start and end: zero slope at both ends (finite differences)
    d = 1e-6
    assert half_cosine_ramp(d, 0.0, 0.2) < 1e-9
    assert 1.0 - half_cosine_ramp(0.2 - d, 0.0, 0.2) < 1e-9
    t = np.linspace(0.0, 0.2, 101)
    assert np.all(np.diff([half_cosine_ramp(x, 0.0, 0.2) for x in t]) >= 0)


def test_step_load_when_ramp_time_zero():
    load = DiskLoad(node=7, force_n=20.0, ramp_time_s=0.0, start_time_s=0.01)
    assert load.ramp_factor(0.0099) == 0.0
    assert load.ramp_factor(0.01) == 1.0


def test_force_vector_direction(reference_system):
    load = DiskLoad(node=4, force_n=100.0, direction_rad=-math.pi / 2, ramp_time_s=0.1)
    f = load.force_vector(reference_system, 0.05)
    dx, dy = reference_system.translation_dofs(4)
    assert_allclose([f[dx], f[dy]], [0.0, -50.0], atol=1e-12)
    assert np.count_nonzero(np.abs(f) > 1e-12) == 1
    out = np.full(reference_system.n_dof, 7.0)
    assert load.force_vector(reference_system, 1.0, out=out) is out
    assert out.sum() == pytest.approx(-100.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"node": 0}, "DiskLoad.node"),
        ({"force_n": -1.0}, "DiskLoad.force_n"),
        ({"ramp_time_s": -0.1}, "DiskLoad.ramp_time_s"),
        ({"direction_rad": float("nan")}, "DiskLoad.direction_rad"),
    ],
)
def test_bad_load(kwargs, match):
    args = {"node": 2, "force_n": 10.0} | kwargs
    with pytest.raises(ValueError, match=match):
        DiskLoad(**args)


def test_unknown_node(reference_system):
    with pytest.raises(ValueError, match="got 12"):
        DiskLoad(node=12, force_n=1.0).force_vector(reference_system, 0.0)
