"""Issue 22 item 5 in the analysis: the shortest window, a fit not determined, a limit cycle.

A01: a window too short to separate f_i, f_o and their combinations gives amplitudes
of metres from micrometres of response; the analysis says "not determined" instead.
N09: currents swinging from limit to limit are a limit cycle, not a stable run.
"""

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.analysis.harmonics import fit_harmonics
from scenarios.analysis.run_analysis import (
    LIMIT_CYCLE_FRACTION,
    analyse_run,
    undetermined_reason,
)
from scenarios.analysis.steady_state import (
    RESOLUTION_PERIODS,
    SteadyStateSettings,
    fit_components,
    shortest_window,
)
from scenarios.cosim.master.recorder import TimeSeries
from scenarios.cosim.master.supervision import LIMIT_CYCLE, limit_cycle_verdict

F_I, F_O = 200.0 / (2 * np.pi), 240.0 / (2 * np.pi)  # Fig. 10: 31.83 Hz, 38.20 Hz
FS = 10_000.0  # the scenarios' recording rate (Hz)


def _series(t: np.ndarray, channels: dict[str, np.ndarray]) -> TimeSeries:
    units = tuple("A" if n.startswith("controller.") else "m" for n in channels)
    return TimeSeries(t, tuple(channels), np.column_stack(list(channels.values())), units)


def _response(t: np.ndarray, seed: int = 1) -> np.ndarray:
    """Unbalance response of micrometres at f_i and f_o, a little noise."""
    noise = np.random.default_rng(seed).normal(0.0, 2e-8, t.size)
    return (1.5e-5 * np.cos(2 * np.pi * F_I * t + 0.3) + 4e-5 * np.cos(2 * np.pi * F_O * t - 1.0)
            + noise)


def test_the_shortest_window_is_one_and_a_half_periods_of_the_closest_spacing():
    need = shortest_window(F_I, F_O, SteadyStateSettings(), 0.5 * FS)
    # every combination m f_o + n f_i of Fig. 10 is a multiple of f_o - f_i = 6.366 Hz,
    # the lowest of them, f_o - f_i itself, sits that far from the mean
    assert_allclose(need.spacing_hz, F_O - F_I, rtol=1e-12)
    assert_allclose(need.window_s, RESOLUTION_PERIODS / (F_O - F_I), rtol=1e-12)
    assert need.pair == "f_o-f_i and the mean"
    assert SteadyStateSettings().window_s > need.window_s  # the scenarios' 0.3 s works
    # at r_s = 1.05 the closest pair is f_i, f_o: 1.59 Hz apart
    close = shortest_window(F_I, 1.05 * F_I, SteadyStateSettings(), 0.5 * FS)
    assert_allclose(close.window_s, RESOLUTION_PERIODS / (0.05 * F_I), rtol=1e-9)


def test_the_resolution_factor_keeps_the_fit_s_noise_gain_small():
    """Why 1.5 periods: white-noise gain of the fitted amplitudes against an isolated sine."""
    def noise_gain(periods: float) -> float:
        combos = fit_components(np.arange(0, 1.0, 1 / FS), np.zeros(int(FS)), F_I, F_O)
        f = np.array([c.frequency_hz for c in combos.components])
        t = np.arange(0.0, periods / (F_O - F_I), 1 / FS)
        tau = (t - t.mean()) / (0.5 * (t[-1] - t[0]))
        basis = np.hstack([np.cos(2 * np.pi * np.outer(t, f)), np.sin(2 * np.pi * np.outer(t, f)),
                           np.ones((t.size, 1)), tau[:, None], tau[:, None] ** 2])
        variance = np.diag(np.linalg.inv(basis.T @ basis))[: 2 * f.size]
        return float(np.sqrt(variance.max() / (2.0 / t.size)))

    assert noise_gain(RESOLUTION_PERIODS) < 1.4
    assert noise_gain(0.75) > 5.0  # half the bound: the fit amplifies noise many times


def test_a_fit_of_a_too_short_segment_is_not_determined():
    """The A01 record: 0.05 s of micrometres; the joint fit's amplitudes are absurd."""
    t = np.arange(0.0, 0.05, 1 / FS)
    x = _response(t)
    fit = fit_components(t, x, F_I, F_O)
    worst = max(c.amplitude for c in fit.components)
    assert worst > 100 * np.ptp(x)  # ill-conditioned: far beyond what the signal spans
    reason = undetermined_reason(fit, x)
    assert reason is not None and "exceeds the analysed segment's peak-to-peak range" in reason
    # a second long enough: determined, and the truth within the noise
    t = np.arange(0.0, 1.0, 1 / FS)
    x = _response(t)
    fit = fit_components(t, x, F_I, F_O)
    assert undetermined_reason(fit, x) is None
    assert_allclose([fit.amplitude("f_i"), fit.amplitude("f_o")], [1.5e-5, 4e-5], rtol=1e-3)


def test_undetermined_reason_of_a_mean_outside_the_signal():
    t = np.arange(0.0, 0.5, 1 / FS)
    x = _response(t)
    fit = fit_components(t, x, F_I, F_O)
    assert undetermined_reason(fit, x) is None
    shifted = type(fit)(fit.mean + 10 * np.ptp(x), fit.components)
    assert "fitted mean" in undetermined_reason(shifted, x)
    flat = np.full(t.size, 1e-4)  # a constant: rounding of its zero amplitudes is not a failure
    assert undetermined_reason(fit_components(t, flat, F_I, F_O), flat) is None


def test_analyse_run_reports_an_undetermined_fit_as_null_with_its_reason():
    t = np.arange(0.0, 0.05, 1 / FS)
    series = _series(t, {"rotor.x_disk1": _response(t), "rotor.y_disk1": _response(t, 2)})
    analysis = analyse_run(series, F_I, F_O, SteadyStateSettings(window_s=0.02))
    assert set(analysis.not_determined) == {"rotor.x_disk1", "rotor.y_disk1"}
    assert analysis.fits == {}
    doc = json.loads(json.dumps(analysis.to_dict()))
    assert doc["probes"]["disk1"] == dict.fromkeys(
        ("x_fi_m", "x_fo_m", "y_fi_m", "y_fo_m", "x_mean_m", "y_mean_m"))
    assert all(p["amplitude_m"] is None for p in doc["disk1_peaks"]["x"])
    assert {p["label"] for p in doc["disk1_peaks"]["x"]} >= {"f_i", "f_o"}
    assert "ill-conditioned" in doc["not_determined"]["rotor.x_disk1"]


def test_currents_from_limit_to_limit_are_a_limit_cycle():
    """A 1.4 kHz swing clipped at +-3 A: each axis near a limit 60 % of the time."""
    t = np.arange(0.0, 0.6, 1 / FS)
    swing = np.clip(6.0 * np.sin(2 * np.pi * 1422.0 * t), -3.0, 3.0)
    quiet = 0.2 * np.sin(2 * np.pi * F_I * t)
    rotor = {"rotor.x_disk1": _response(t), "rotor.y_disk1": _response(t, 2)}
    cycling = analyse_run(_series(t, {**rotor, "controller.i_x_amb2": swing,
                                      "controller.i_y_amb2": quiet}), F_I, F_O)
    # |6 sin| >= 2.97 for 1 - (2/pi) arcsin(0.495) = 0.67 of the time
    expected = 1.0 - 2.0 / np.pi * math.asin(0.495)
    assert_allclose(cycling.fraction_near_limit["amb2_x"], expected, atol=0.02)
    assert cycling.fraction_near_limit["amb2_y"] == 0.0
    assert cycling.limit_cycle is not None and cycling.limit_cycle[0] == "amb2_x"
    assert cycling.limit_cycle[1] > LIMIT_CYCLE_FRACTION
    calm = analyse_run(_series(t, {**rotor, "controller.i_x_amb2": quiet}), F_I, F_O)
    assert calm.limit_cycle is None and calm.fraction_any_near_limit == 0.0
    verdict = limit_cycle_verdict(*cycling.limit_cycle, 3.0, 0.3, 0.6)
    assert verdict.status == LIMIT_CYCLE == "limit cycle at the current limit"
    assert verdict.where == "AMB 2 x" and "3 A" in verdict.message


@pytest.mark.parametrize("periods", [0.5, 1.0])
def test_fit_harmonics_is_exact_on_noiseless_data_even_when_close(periods):
    """The fit itself is not wrong when close: the noise (and the model error) is amplified."""
    t = np.arange(0.0, periods / (F_O - F_I), 1 / FS)
    x = 1e-5 * np.cos(2 * np.pi * F_I * t) + 2e-5 * np.cos(2 * np.pi * F_O * t)
    amps, _ = fit_harmonics(t, x, np.array([F_I, F_O]))
    assert_allclose(np.abs(amps), [1e-5, 2e-5], rtol=1e-6)
