"""ISO 14839 zones: the boundaries, the dB spelling of part 3, bad input."""

import math

import pytest
from numpy.testing import assert_allclose

from scenarios.analysis.iso14839 import (
    displacement_zone,
    sensitivity_zone,
    sensitivity_zone_limits_db,
)


def test_sensitivity_limits_are_3_4_5_in_db():
    assert_allclose(sensitivity_zone_limits_db(), (9.542, 12.041, 13.979), atol=1e-3)


@pytest.mark.parametrize(("peak_db", "zone"), [
    (-3.0, "A"), (9.5, "A"), (20 * math.log10(3.0) - 1e-9, "A"), (20 * math.log10(3.0), "B"),
    (12.0, "B"), (12.05, "C"), (13.97, "C"), (14.0, "D"), (40.0, "D")])
def test_sensitivity_zones(peak_db, zone):
    assert sensitivity_zone(peak_db) == zone


@pytest.mark.parametrize(("ratio", "zone"), [
    (0.0, "A"), (0.299, "A"), (0.3, "B"), (0.399, "B"), (0.4, "C"), (0.5, "D"), (2.0, "D")])
def test_displacement_zones_against_the_minimum_clearance(ratio, zone):
    c_min = 2.5e-4
    assert displacement_zone(ratio * c_min, c_min) == zone


@pytest.mark.parametrize(("call", "message"), [
    (lambda: displacement_zone(1e-5, 0.0), "minimum clearance: expected a number > 0"),
    (lambda: displacement_zone(-1e-5, 1e-4), "expected a number >= 0"),
    (lambda: displacement_zone(float("nan"), 1e-4), "expected a number >= 0"),
    (lambda: sensitivity_zone(float("nan")), "peak sensitivity: expected a number")])
def test_bad_input_is_one_line(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_vibration_zones_of_a_run_take_the_radial_peak_of_each_bearing():
    import numpy as np

    from scenarios.analysis.iso14839 import vibration_zones
    from scenarios.cosim.master.recorder import TimeSeries

    t = np.linspace(0.0, 0.1, 1001)
    c_min = 2.0e-4
    w = 2 * np.pi * 50
    # AMB 1: a circular orbit of 0.35 C_min (zone B); AMB 2: x 0.2, y 0.2 C_min in phase
    # (radius 0.283 C_min, zone A); AMB 3: a static sag of 0.45 C_min plus nothing (C)
    cols = {"rotor.x_amb1": 0.35 * c_min * np.cos(w * t),
            "rotor.y_amb1": 0.35 * c_min * np.sin(w * t),
            "rotor.x_amb2": 0.2 * c_min * np.cos(w * t),
            "rotor.y_amb2": 0.2 * c_min * np.cos(w * t),
            "rotor.x_amb3": 0.0 * t, "rotor.y_amb3": -0.45 * c_min + 0.0 * t}
    series = TimeSeries(t, tuple(cols), np.column_stack(list(cols.values())), ("m",) * 6)
    z = vibration_zones(series, c_min)
    assert (z["amb1"]["zone"], z["amb2"]["zone"], z["amb3"]["zone"], z["zone"]) == \
        ("B", "A", "C", "C")
    assert_allclose(z["amb1"]["ratio"], 0.35, rtol=1e-12)
    assert_allclose(z["amb2"]["peak_m"], np.hypot(0.2, 0.2) * c_min, rtol=1e-12)
    assert z["run_zone"] == z["zone"] and z["amb1"]["run_ratio"] == z["amb1"]["ratio"]


def test_the_rating_is_of_the_steady_window_with_the_whole_run_beside_it():
    """A start-up transient to 0.45 C_min (zone C) that decays to a 0.25 C_min orbit
    (zone A): rated A on the steady window (the running condition), C over the run."""
    import numpy as np

    from scenarios.analysis.iso14839 import vibration_zones
    from scenarios.cosim.master.recorder import TimeSeries

    t = np.linspace(0.0, 1.0, 10001)
    c_min, w = 2.0e-4, 2 * np.pi * 50
    radius = c_min * (0.25 + 0.20 * np.exp(-t / 0.05))
    cols = {"rotor.x_amb1": radius * np.cos(w * t), "rotor.y_amb1": radius * np.sin(w * t)}
    series = TimeSeries(t, tuple(cols), np.column_stack(list(cols.values())), ("m",) * 2)
    z = vibration_zones(series, c_min, n_bearings=1, steady_from_s=0.7)
    assert (z["zone"], z["run_zone"]) == ("A", "C")
    assert_allclose(z["amb1"]["ratio"], 0.25 + 0.20 * np.exp(-0.7 / 0.05), rtol=1e-6)
    assert_allclose(z["amb1"]["run_ratio"], 0.45, rtol=1e-6)
    assert z["window_s"] == [0.7, 1.0]


def test_an_empty_record_is_rated_nothing():
    """A run lost before its first step records nothing: no bearing is rated, no error."""
    import numpy as np

    from scenarios.analysis.iso14839 import vibration_zones
    from scenarios.cosim.master.recorder import TimeSeries

    names = ("rotor.x_amb1", "rotor.y_amb1")
    series = TimeSeries(np.zeros(0), names, np.zeros((0, 2)), ("m", "m"))
    z = vibration_zones(series, 1e-3, n_bearings=1, steady_from_s=None)
    assert (z["zone"], z["run_zone"], z["window_s"]) == ("", "", [])
    assert "amb1" not in z
