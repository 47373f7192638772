"""Interface: scalar vs vectorised paths, model switch, parameters, input validation."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest
from amb_reference import REFERENCE_TOML, reference_parameters
from numpy.testing import assert_allclose

from amb_nmcm import (
    AMBParameters,
    ForceLaw,
    LinearForceLaw,
    NMCMForceLaw,
    OperatingPointError,
    ParameterError,
    make_force_law,
)
from fmus.model_data.records import ModelFileError, build_record


@pytest.fixture(scope="module", params=["nmcm", "linear"])
def law(request):
    return make_force_law(reference_parameters(), request.param)


def _grid():
    rng = np.random.default_rng(1234)
    n = 400
    r = rng.uniform(0.0, 0.9, n) * 2e-3
    t = rng.uniform(0.0, 2 * math.pi, n)
    return r * np.cos(t), r * np.sin(t), rng.uniform(-4, 4, n), rng.uniform(-4, 4, n)


def test_vectorised_equals_scalar(law):
    x, y, ix, iy = _grid()
    fx, fy = law.forces_many(x, y, ix, iy)
    scalar = np.array([law.forces(*args) for args in zip(x, y, ix, iy, strict=True)])
    assert_allclose(fx, scalar[:, 0], rtol=1e-12, atol=1e-12)
    assert_allclose(fy, scalar[:, 1], rtol=1e-12, atol=1e-12)
    ev = law.evaluate(x, y, ix, iy)
    assert_allclose(ev.force_x_n, fx, rtol=1e-12, atol=1e-12)
    assert_allclose(ev.force_y_n, fy, rtol=1e-12, atol=1e-12)


def test_broadcasting_over_steps_and_bearings(law):
    x = np.linspace(-1e-4, 1e-4, 5)[:, None] * np.array([1.0, 0.5, -0.3])[None, :]
    fx, fy = law.forces_many(x, 0.0, 0.7, -0.2)
    assert fx.shape == fy.shape == (5, 3)
    assert_allclose(fx[2, 1], law.forces(x[2, 1], 0.0, 0.7, -0.2)[0], rtol=1e-12)
    ev = law.evaluate(x, 0.0, 0.7, -0.2)
    assert ev.coil_currents_a.shape == ev.gap_flux_density_t.shape == (5, 3, 4)
    assert_allclose(ev.coil_currents_a[0, 0], [3.2, 1.8, 2.3, 2.7], rtol=1e-15)
    single = law.evaluate(0.0, 0.0, 0.0, 0.0)
    assert single.force_x_n.shape == () and single.gap_flux_density_t.shape == (4,)


def test_scalar_path_returns_python_floats(law):
    fx, fy = law.forces(1e-5, 0.0, 0.1, 0.0)
    assert isinstance(fx, float) and isinstance(fy, float)
    assert isinstance(law, ForceLaw)


def test_model_setting_switches_the_law():
    p = reference_parameters()
    assert p.model == "nmcm"
    assert isinstance(make_force_law(p), NMCMForceLaw)
    assert isinstance(make_force_law(replace(p, model="linear")), LinearForceLaw)
    law = make_force_law(p, "linear")
    assert isinstance(law, LinearForceLaw) and law.parameters.model == "linear"
    with pytest.raises(ParameterError, match="model.*'fem'"):
        make_force_law(p, "fem")


@pytest.mark.parametrize(("args", "pattern"), [
    ((math.nan, 0.0, 0.0, 0.0), "x_m must be finite, got nan"),
    ((0.0, 0.0, math.nan, 0.0), "i_x_a must be finite, got nan"),
    ((0.0, 0.0, 0.0, math.inf), "i_y_a must be finite, got inf"),
    ((2e-3, 0.0, 0.0, 0.0), r"eccentricity .* = 0.002 m must be < air_gap_m = 0.002"),
    ((1.5e-3, 1.5e-3, 0.0, 0.0), "eccentricity .* must be < air_gap_m"),
    (("a", 0.0, 0.0, 0.0), "real numbers"),
])
def test_bad_operating_point_raises_value_error(law, args, pattern):
    with pytest.raises(OperatingPointError, match=pattern) as info:
        law.forces(*args)
    assert isinstance(info.value, ValueError)
    with pytest.raises(OperatingPointError, match=pattern):
        law.forces_many(*([a] for a in args))


def test_bad_operating_point_in_array_named(law):
    with pytest.raises(OperatingPointError, match="i_x_a must be finite, got nan"):
        law.forces_many([0.0, 0.0], 0.0, [0.0, math.nan], 0.0)
    with pytest.raises(OperatingPointError, match="eccentricity"):
        law.evaluate([0.0, 3e-3], 0.0, 0.0, 0.0)


@pytest.mark.parametrize(("change", "pattern"), [
    ({"air_gap_m": 0.0}, "air_gap_m must be finite and > 0, got 0.0"),
    ({"air_gap_m": -1e-3}, "air_gap_m must be finite and > 0, got -0.001"),
    ({"bias_current_a": math.nan}, "bias_current_a must be finite and > 0, got nan"),
    ({"pole_area_m2": 3e-4}, "pole_area_m2 = 0.0003 must equal"),
    ({"pole_half_angle_rad": 1.0}, "pole_half_angle_rad must be < pi/4"),
    ({"model": "fem"}, "model must be one of"),
    ({"leakage_enabled": 1}, "leakage_enabled must be true or false, got 1"),
    ({"journal_bore_radius_m": 0.030}, "rotor_magnetic_thickness_m = 0.012 exceeds"),
])
def test_bad_parameters_raise_value_error(change, pattern):
    with pytest.raises(ParameterError, match=pattern):
        replace(reference_parameters(), **change)


def test_bad_nested_parameters_raise_value_error():
    p = reference_parameters()
    with pytest.raises(ValueError, match="yoke_thickness_m must be finite and > 0, got -0.01"):
        replace(p.geometry, yoke_thickness_m=-0.01)
    with pytest.raises(ValueError, match="power_exponent must be > 1, got 0.5"):
        replace(p.steel, power_exponent=0.5)
    with pytest.raises(ValueError, match="stacking_factor must be <= 1, got 1.2"):
        replace(p.geometry, stacking_factor=1.2)


def test_toml_table_maps_onto_the_dataclass():
    with REFERENCE_TOML.open("rb") as stream:
        table = tomllib.load(stream)["amb"]
    p = build_record(AMBParameters, table, "amb")
    assert p == reference_parameters()
    assert isinstance(p.turns_per_pole_pair, float)
    with pytest.raises(ModelFileError, match=r"amb.gap_mm: unknown key"):
        build_record(AMBParameters, {**table, "gap_mm": 2.0}, "amb")
    incomplete = {k: v for k, v in table.items() if k != "air_gap_m"}
    with pytest.raises(ModelFileError, match=r"amb.air_gap_m: missing key"):
        build_record(AMBParameters, incomplete, "amb")
    bad = {**table, "geometry": {**table["geometry"], "pole_height_m": 0.0}}
    with pytest.raises(ModelFileError, match="pole_height_m must be finite and > 0"):
        build_record(AMBParameters, bad, "amb")
