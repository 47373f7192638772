"""Joint least-squares harmonic fit against synthetic signals of known content."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.harmonics import combination_frequencies, fit_harmonics


def test_fit_recovers_amplitudes_and_phases_between_fft_bins():
    f_i, f_o = 200 / (2 * np.pi), 240 / (2 * np.pi)  # 31.83 Hz, 38.20 Hz: not on bins
    freqs = np.array([f_o - f_i, f_i, f_o, 2 * f_i, f_o + f_i])
    true = np.array([3e-7, 2e-5 * np.exp(0.3j), 1e-5 * np.exp(-1.2j), 4e-7j, 2e-7])
    t = 0.4 + np.arange(0, 0.5, 1e-4)  # window not starting at 0
    x = 1e-6 + np.real(true[None, :] * np.exp(2j * np.pi * t[:, None] * freqs[None, :])).sum(1)
    amp, mean = fit_harmonics(t, x, freqs)
    assert_allclose(amp, true, rtol=1e-9, atol=1e-15)
    assert_allclose(mean, 1e-6, rtol=1e-9)
    # what the fit avoids: an FFT peak of the same window loses amplitude to scalloping
    spectrum = 2 * np.abs(np.fft.rfft(x - x.mean())) / t.size
    bins = np.fft.rfftfreq(t.size, 1e-4)
    peak = spectrum[np.argmin(np.abs(bins - f_i))]
    assert abs(peak - abs(true[1])) / abs(true[1]) > 0.01


def test_fit_rejects_bad_frequencies():
    t = np.arange(10) * 1e-3
    with pytest.raises(ValueError, match="frequencies_hz"):
        fit_harmonics(t, np.zeros(10), np.array([10.0, 10.0]))
    with pytest.raises(ValueError, match="t_s and x"):
        fit_harmonics(t, np.zeros(9), np.array([10.0]))


def test_combination_frequencies_labels_and_values():
    f_i, f_o = 31.0, 37.0
    combos = {c.label: c.frequency_hz for c in combination_frequencies(f_i, f_o, max_order=2)}
    assert combos == {
        "f_i": 31.0, "f_o": 37.0, "2f_i": 62.0, "2f_o": 74.0,
        "f_o+f_i": 68.0, "f_o-f_i": 6.0,
    }
    freqs = [c.frequency_hz for c in combination_frequencies(f_i, f_o, max_order=3)]
    assert freqs == sorted(freqs)
    assert len(freqs) == len(set(freqs))
