"""Steady-state judgement, component fit, spectrum and run analysis on closed-form signals."""

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.analysis.run_analysis import analyse_run
from scenarios.analysis.steady_state import (
    PROBES,
    SteadyStateSettings,
    amplitude_spectrum,
    fit_components,
    judge_steady_state,
)
from scenarios.cosim.master.recorder import TimeSeries

F_I, F_O = 200.0 / (2 * np.pi), 240.0 / (2 * np.pi)  # 31.83 Hz, 38.20 Hz, r_s = 1.2
FS = 2000.0  # sampling rate (Hz)


def _series(t, channels: dict[str, np.ndarray]) -> TimeSeries:
    units = tuple("A" if n.startswith("controller.") else "m" for n in channels)
    return TimeSeries(t, tuple(channels), np.column_stack(list(channels.values())), units)


def _sines(t, mean, parts):
    """mean + sum A cos(2 pi f t + phi) for (f, A, phi) in parts."""
    return mean + sum(a * np.cos(2 * np.pi * f * t + phi) for f, a, phi in parts)


PARTS = {  # label: (frequency, amplitude, phase)
    "f_i": (F_I, 2.0e-5, 0.3),
    "f_o": (F_O, 1.0e-5, -1.2),
    "f_o-f_i": (F_O - F_I, 3.0e-7, 2.0),
    "2f_i": (2 * F_I, 4.0e-7, -0.4),
}


def test_settings_reject_bad_values():
    with pytest.raises(ValueError, match="window_s"):
        SteadyStateSettings(window_s=0.0)
    with pytest.raises(ValueError, match="tolerance"):
        SteadyStateSettings(tolerance=1.5)
    with pytest.raises(ValueError, match="max_order"):
        SteadyStateSettings(max_order=0)
    with pytest.raises(ValueError, match="min_separation_hz"):
        SteadyStateSettings(min_separation_hz=-1.0)


def test_fit_components_recovers_known_sines():
    t = 0.37 + np.arange(int(1.2 * FS)) / FS
    x = _sines(t, 1.5e-6, PARTS.values())
    fit = fit_components(t, x, F_I, F_O)
    assert_allclose(fit.mean, 1.5e-6, rtol=1e-9)
    for label, (f, a, phi) in PARTS.items():
        c = fit.component(label)
        assert_allclose(c.frequency_hz, f, rtol=1e-12)
        assert_allclose(c.amplitude, a, rtol=1e-9)
        assert_allclose(c.phase_rad, phi, atol=1e-9)
    rest = [c.amplitude for c in fit.components if c.label not in PARTS]
    assert rest and max(rest) < 1e-9 * PARTS["f_i"][1]
    freqs = [c.frequency_hz for c in fit.components]
    assert freqs == sorted(freqs)


def test_fit_components_with_white_noise_within_derived_bound():
    # least squares over N samples of white noise sigma, nearly orthogonal columns:
    # each cos/sin coefficient has variance 2 sigma^2 / N, so the complex amplitude error
    # has E|dX|^2 = 4 sigma^2 / N and P(|dX| > k 2 sigma / sqrt(N)) = exp(-k^2); k = 5
    # makes a failure of any of the ~11 components < 1e-9. The mean: sigma / sqrt(N).
    rng = np.random.default_rng(20230917)
    t = np.arange(int(1.2 * FS)) / FS
    sigma = 1e-7
    x = _sines(t, 1.5e-6, PARTS.values()) + sigma * rng.standard_normal(t.size)
    fit = fit_components(t, x, F_I, F_O)
    bound = 5.0 * 2.0 * sigma / np.sqrt(t.size)
    for label, (_, a, _) in PARTS.items():
        assert abs(fit.amplitude(label) - a) < bound
    assert abs(fit.mean - 1.5e-6) < 5.0 * sigma / np.sqrt(t.size)


@pytest.mark.parametrize("f_d", [F_I, 23.0, 80.0])
@pytest.mark.parametrize("tau_s", [0.05, 0.15, 0.5])
def test_judged_settle_time_follows_a_decaying_transient(f_d, tau_s):
    s = SteadyStateSettings()
    t = np.arange(int(3.0 * FS)) / FS
    a_i, a_o, a0 = 2.0e-5, 1.0e-5, 3.0e-5
    steady = _sines(t, 1e-6, [(F_I, a_i, 0.0), (F_O, a_o, 0.4)])
    x = steady + a0 * np.exp(-t / tau_s) * np.sin(2 * np.pi * f_d * t)
    state = judge_steady_state(_series(t, {"rotor.x_disk1": x}), ["rotor.x_disk1"], F_I, F_O, s)
    # scale = max(|A_fi|, |A_fo|, RMS) = a_i; the envelope falls below tolerance * scale at
    t_star = tau_s * np.log(a0 / (s.tolerance * a_i))
    assert state.settled
    # a window's fit averages over it: accepted once the envelope at its middle is below
    # tolerance * scale (convexity), and the window grid is not later than one window
    assert t_star - s.window_s / 2 <= state.settle_time_s <= t_star + s.window_s
    assert state.fit_start_s == state.settle_time_s
    assert state.fit_stop_s == t[-1]
    assert state.windows >= 2


def test_growing_response_never_settles():
    t = np.arange(int(3.0 * FS)) / FS
    x = 2e-5 * (1.0 + t / 2.0) * np.sin(2 * np.pi * F_I * t)  # +6 % per window at the end
    state = judge_steady_state(_series(t, {"rotor.y_disk1": x}), ["rotor.y_disk1"], F_I, F_O)
    assert not state.settled
    assert state.settle_time_s is None
    assert "amplitude at f_i still changing" in state.reason
    assert_allclose(state.fit_start_s, t[-1] + 1 / FS - 0.3, atol=0.5 / FS)


def test_record_shorter_than_two_windows_is_not_settled():
    t = np.arange(int(0.5 * FS)) / FS
    x = 2e-5 * np.sin(2 * np.pi * F_I * t)
    state = judge_steady_state(_series(t, {"rotor.x_amb1": x}), ["rotor.x_amb1"], F_I, F_O)
    assert not state.settled
    assert "shorter than two" in state.reason


def test_spectrum_reads_the_amplitude_on_a_bin_and_scallops_off_bin():
    t = np.arange(2000) / FS  # 1 s: bins every 1 Hz
    a = 1.0e-5
    for window in ("hann", "boxcar"):
        _, amp = amplitude_spectrum(t, 3e-6 + a * np.sin(2 * np.pi * 37.0 * t + 0.3), window)
        assert_allclose(amp.max(), a, rtol=1e-12)
    freq, amp = amplitude_spectrum(t, a * np.sin(2 * np.pi * 37.5 * t + 0.3))
    # Hann between two bins, offset d = 1/2: |W(d)|/W(0) = sinc(d)/(1 - d^2) = 8/(3 pi),
    # the 1.42 dB worst-case scalloping loss
    assert_allclose(amp.max(), 8.0 / (3.0 * np.pi) * a, rtol=1e-3)
    assert freq[np.argmax(amp)] in (37.0, 38.0)


def _run_series(with_probes=PROBES[:-1]):
    """A run of 1.2 s: steady rotor sines plus a fast start transient, three AMB currents."""
    t = np.arange(int(1.2 * FS)) / FS
    channels, expected = {}, {}
    for k, p in enumerate(with_probes):
        for j, ax in enumerate("xy"):
            a_i, a_o, mean = 1e-5 * (k + 1), 4e-6 * (j + 1), -2e-5 * j
            transient = 2 * a_i * np.exp(-t / 0.02) * np.sin(2 * np.pi * 55.0 * t)
            channels[f"rotor.{ax}_{p}"] = _sines(
                t, mean, [(F_I, a_i, 0.1 * k), (F_O, a_o, 0.5 * j),
                          (F_O - F_I, 0.01 * a_i, 0.0)]) + transient
            expected[(p, ax)] = (a_i, a_o, mean)
    # AMB 1 vertical current saturated: 4 A sine at 10 Hz clipped at 3 A
    channels["controller.i_y_amb1"] = np.clip(4.0 * np.sin(2 * np.pi * 10.0 * t + 0.3), -3, 3)
    channels["controller.i_x_amb1"] = 0.3 * np.sin(2 * np.pi * F_I * t)
    # AMB 2 x: a 2 A spike at t = 0.1 s (before the fit window) on a 0.5 A sine
    channels["controller.i_x_amb2"] = (0.5 * np.sin(2 * np.pi * 10.0 * t)
                                       + 2.0 * np.exp(-(((t - 0.1) / 0.005) ** 2)))
    return t, _series(t, channels), expected


def test_analyse_run_recovers_the_constructed_run():
    t, series, expected = _run_series()
    analysis = analyse_run(series, F_I, F_O)
    steady = analysis.steady
    assert steady.settled
    assert steady.fit_start_s >= 0.3  # the first window holds the start transient
    assert set(analysis.probes) == set(PROBES[:-1])  # isb_outer not recorded: skipped
    for (p, ax), (a_i, a_o, mean) in expected.items():
        r = analysis.probes[p]
        # the transient is e^{-0.3/0.02} = 3e-7 of itself at the fit window start
        assert_allclose(getattr(r, f"{ax}_fi_m"), a_i, rtol=1e-6)
        assert_allclose(getattr(r, f"{ax}_fo_m"), a_o, rtol=1e-6)
        assert_allclose(getattr(r, f"{ax}_mean_m"), mean, atol=1e-6 * a_i)
    peaks = analysis.disk1_peaks_x
    assert [f for f, _, _ in peaks] == sorted(f for f, _, _ in peaks)
    by_label = {lab: a for _, a, lab in peaks}
    assert_allclose(by_label["f_o-f_i"], 0.01 * expected[("disk1", "x")][0], rtol=1e-4)
    # currents: max over the fit window and over the run
    assert_allclose(analysis.current_max_run_a["amb2_x"], 2.0, rtol=1e-9)
    assert_allclose(analysis.current_max_fit_a["amb2_x"], 0.5, rtol=1e-9)
    assert analysis.current_max_fit_a["amb1_y"] == 3.0
    assert "amb3_x" not in analysis.current_max_fit_a
    # fraction of time |4 sin| >= 3: 1 - (2/pi) arcsin(3/4); the fit window holds whole
    # periods of 200 samples, each of the 4 crossings per period is off by <= 1 sample
    fraction = 1.0 - 2.0 / np.pi * np.arcsin(0.75)
    assert_allclose(analysis.fraction_at_limit, fraction, atol=4 / 200)
    doc = json.loads(json.dumps(analysis.to_dict()))
    assert doc["steady_state"]["settled"] is True
    assert doc["probes"]["disk1"]["x_fi_m"] == analysis.probes["disk1"].x_fi_m


def test_analyse_run_without_currents_or_rotor():
    t, series, _ = _run_series(with_probes=("disk1",))
    rotor_only = _series(t, {n: series.channel(n) for n in series.names if n.startswith("rotor")})
    analysis = analyse_run(rotor_only, F_I, F_O)
    assert analysis.fraction_at_limit is None
    assert analysis.current_max_run_a == {}
    json.dumps(analysis.to_dict())
    with pytest.raises(ValueError, match="no rotor"):
        analyse_run(_series(t, {"controller.i_y_amb1": series.channel("controller.i_y_amb1")}),
                    F_I, F_O)
