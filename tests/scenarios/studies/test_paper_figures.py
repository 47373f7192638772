"""Figures of the parameter studies, from synthetic spectra with known combination lines."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.analysis.harmonics import combination_frequencies
from scenarios.studies.paper_figures import (
    WaterfallPanel,
    _waterfall_figure,
    cell_edges,
    combination_lines,
    plot_component_trends,
    plot_stable_area,
    plot_waterfall_3d,
    plot_waterfalls,
)
from scenarios.studies.runup_waterfall import plot_runup_waterfall, runup_spectra

R_S = 1.2
FREQ = np.linspace(0.0, 160.0, 321)


def _png_ok(path) -> None:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 10_000


def _spectra(f_i: np.ndarray, f_o: np.ndarray, growth: np.ndarray) -> np.ndarray:
    """Gaussian peaks (m) at f_i, f_o and every combination up to order 3, plus a floor."""
    amp = np.full((f_i.size, FREQ.size), 1e-9)
    for k, (a, b, g) in enumerate(zip(f_i, f_o, growth, strict=True)):
        for c in combination_frequencies(a, b, 3):
            height = {"f_i": 2e-5, "f_o": 1.5e-5}.get(c.label, 2e-9 * 10 ** (3 * g))
            amp[k] += height * np.exp(-0.5 * ((FREQ - c.frequency_hz) / 0.8) ** 2)
    return amp


@pytest.fixture(scope="module")
def speed_sweep():
    w = np.linspace(100.0, 400.0, 16)
    f_i = w / (2 * np.pi)
    return w, f_i, R_S * f_i, _spectra(f_i, R_S * f_i, (w - 100.0) / 300.0)


def test_combination_lines_are_the_closed_forms_over_a_speed_sweep(speed_sweep):
    w, f_i, f_o, _ = speed_sweep
    lines = {ln.label: ln for ln in combination_lines(f_i, f_o, max_order=3)}
    multiple = {"f_o-f_i": 0.2, "2f_i-f_o": 0.8, "f_i": 1.0, "f_o": 1.2, "2f_o-f_i": 1.4,
                "2f_i": 2.0, "f_o+f_i": 2.2, "2f_o": 2.4, "3f_i": 3.0, "f_o+2f_i": 3.2,
                "2f_o+f_i": 3.4, "3f_o": 3.6}
    assert set(lines) == set(multiple)
    for label, k in multiple.items():
        assert_allclose(lines[label].frequency_hz, k * w / (2 * np.pi), rtol=1e-12)
    assert [ln.primary for ln in lines.values()].count(True) == 2


def test_combination_lines_nan_entries_give_nan():
    f_i = np.array([30.0, np.nan, 32.0])
    lines = combination_lines(f_i, R_S * f_i, 2)
    assert all(np.isnan(ln.frequency_hz[1]) for ln in lines)
    assert_allclose([ln.frequency_hz[2] for ln in lines if ln.label == "f_o-f_i"], [6.4],
                    rtol=1e-12)


def test_cell_edges_midway_non_uniform_and_degenerate():
    assert_allclose(cell_edges(np.array([0.0, 1.0, 3.0])), [-0.5, 0.5, 2.0, 4.0], atol=1e-15)
    assert_allclose(cell_edges(np.array([200.0, 200.0])), [190.0, 200.0, 210.0], atol=1e-12)
    assert_allclose(cell_edges(np.array([0.0])), [-0.5, 0.5], atol=1e-15)
    edges = cell_edges(np.array([0.0, 1.0, 1.0, 2.0]))  # duplicate: a zero-height cell
    assert_allclose(edges, [-0.5, 0.5, 1.0, 1.5, 2.5], atol=1e-15)


def test_waterfall_places_the_fi_line_at_fi_of_each_speed(speed_sweep):
    w, f_i, f_o, amp = speed_sweep
    panels = [WaterfallPanel("NMCM, disk 1", FREQ, amp), WaterfallPanel("linear, disk 1",
                                                                       FREQ, 0.5 * amp)]
    fig = _waterfall_figure(w, r"$\omega_i$ (rad/s)", panels, f_i, f_o, max_order=3)
    maps = [ax for ax in fig.axes if ax.get_lines()]
    assert len(maps) == 2
    for ax in maps:
        by_gid = {ln.get_gid(): ln for ln in ax.get_lines()}
        for label, k in (("f_i", 1.0), ("f_o", R_S), ("f_o-f_i", R_S - 1.0)):
            line = by_gid[f"line:{label}"]
            x, y = np.asarray(line.get_xdata()), np.asarray(line.get_ydata())
            # x = f(omega) at every swept speed, and the line runs from edge to edge
            assert_allclose(np.interp(w, y, x), k * w / (2 * np.pi), rtol=1e-12)
            assert_allclose([y[0], y[-1]], ax.get_ylim(), rtol=1e-12)
            assert_allclose(x[-1], k * ax.get_ylim()[1] / (2 * np.pi), rtol=1e-12)
        labels = [t.get_text() for t in ax.texts]
        assert labels.count("$f_i$") == 1 and labels.count("$f_o$") == 1
        assert ax.get_xlim() == (0.0, 160.0)  # 3.2 f_o(max) = 244 Hz, clipped to the data


def test_plot_waterfalls_load_sweep_with_nan_and_non_uniform_values(tmp_path):
    loads = np.array([0.0, 25.0, 50.0, np.nan, 100.0, 200.0, 300.0])
    f_i = 200.0 / (2 * np.pi)
    n = loads.size
    growth = np.nan_to_num(loads) / 300.0
    panels = []
    for model in ("NMCM", "linear"):
        for disk in (1, 4):
            amp = _spectra(np.full(n, f_i), np.full(n, R_S * f_i), growth)
            amp[2, 100:120] = np.nan  # a hole in one spectrum
            amp[4] = 0.0  # an all-zero spectrum (log floor)
            panels.append(WaterfallPanel(f"{model}, disk {disk}", FREQ, amp))
    path = plot_waterfalls(tmp_path / "load.png", loads, "load $F_L$ (N)", panels, f_i,
                           R_S * f_i)
    _png_ok(path)
    fig = _waterfall_figure(loads, "load $F_L$ (N)", panels, f_i, R_S * f_i)
    line = {ln.get_gid(): ln for ln in fig.axes[0].get_lines()}["line:f_o"]
    assert_allclose(line.get_xdata(), R_S * f_i, rtol=1e-12)  # vertical for a load sweep


def test_plot_waterfalls_all_equal_parameter_values(tmp_path):
    p = np.full(3, 40.0)
    f_i = 30.0
    amp = _spectra(np.full(3, f_i), np.full(3, R_S * f_i), np.zeros(3))
    path = plot_waterfalls(tmp_path / "flat.png", p, "$K_P$ (-)",
                           [WaterfallPanel("NMCM, disk 1", FREQ, amp)], f_i, R_S * f_i)
    _png_ok(path)
    fig = _waterfall_figure(p, "$K_P$ (-)", [WaterfallPanel("x", FREQ, amp)], f_i, R_S * f_i)
    assert_allclose(fig.axes[0].get_ylim(), (38.0, 42.0), rtol=1e-12)


def test_plot_waterfalls_rejects_a_wrong_amplitude_shape():
    with pytest.raises(ValueError, match="amplitude_m has shape"):
        _waterfall_figure(np.arange(3.0), "p", [WaterfallPanel("x", FREQ, np.ones((2, 3)))],
                          30.0, 36.0)


def test_plot_waterfall_3d_writes_a_png(tmp_path, speed_sweep):
    w, f_i, f_o, amp = speed_sweep
    path = plot_waterfall_3d(tmp_path / "w3d.png", w, r"$\omega_i$ (rad/s)",
                             WaterfallPanel("NMCM, disk 1", FREQ, amp), f_i, f_o)
    _png_ok(path)


def test_plot_component_trends_with_nan_and_zero(tmp_path):
    loads = np.array([0.0, 50.0, 100.0, 200.0, 300.0])
    series = {"NMCM f_o-f_i": np.array([1e-4, 1e-3, 0.05, 1.0, 8.0]),
              "NMCM 2f_i": np.array([np.nan, 1e-3, 0.02, 0.6, 3.0]),
              "linear f_o-f_i": np.array([1e-4, 1e-4, 0.0, 1e-4, 1e-4])}
    _png_ok(plot_component_trends(tmp_path / "trends.png", loads, "load $F_L$ (N)", series,
                                  "components at disk 1"))


def test_plot_stable_area_with_unbracketed_points(tmp_path):
    w = np.linspace(100.0, 400.0, 7)
    stable_lin = np.array([300.0, 350.0, 380.0, 400.0, 380.0, 350.0, 300.0])
    unstable_lin = stable_lin + 20.0
    unstable_lin[:2] = np.nan  # stable up to the top of the search range
    stable_nmcm = 0.5 * stable_lin
    unstable_nmcm = stable_nmcm + 20.0
    stable_nmcm[-1] = np.nan  # unstable already at the smallest load
    _png_ok(plot_stable_area(tmp_path / "stable.png", w,
                             {"linear": (stable_lin, unstable_lin),
                              "NMCM": (stable_nmcm, unstable_nmcm)}))


def test_runup_spectra_amplitude_and_window_speed():
    fs, f0, amp = 1000.0, 40.0, 3e-5
    t = np.arange(int(4.0 * fs)) / fs
    omega = 100.0 + 50.0 * t  # the speed label only; the signal is a fixed 40 Hz sine
    freq, omega_c, a = runup_spectra(t, omega, amp * np.cos(2 * np.pi * f0 * t),
                                     window_s=0.25, overlap=0.5)
    k = int(np.argmin(np.abs(freq - f0)))
    assert freq[k] == pytest.approx(f0, abs=1e-9)  # 4 Hz bins: on a bin
    assert_allclose(a[:, k], amp, rtol=1e-9)  # periodic Hann, coherent gain removed
    centres = 0.125 + 0.125 * np.arange(omega_c.size)  # window centres (s), hop 125 samples
    assert omega_c.size == 31
    assert_allclose(omega_c, 100.0 + 50.0 * centres, rtol=1e-12)


def test_plot_runup_waterfall_writes_a_png(tmp_path):
    fs = 2000.0
    t = np.arange(int(3.0 * fs)) / fs
    omega = 100.0 + 100.0 * t
    phase = np.cumsum(omega) / fs
    x = (2e-5 * np.cos(phase) + 1.5e-5 * np.cos(R_S * phase)
         + 2e-7 * np.cos((R_S - 1.0) * phase) + 1e-7 * np.cos((R_S + 1.0) * phase))
    _png_ok(plot_runup_waterfall(tmp_path / "runup.png", t, omega, x, R_S))
