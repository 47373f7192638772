"""The figures of a run are written from a synthetic record with the master's channel names."""

import numpy as np
import pytest

from amb_nmcm.capacity import bearing_capacity_curves
from amb_nmcm.linear_law import linear_coefficients
from scenarios.analysis.run_analysis import analyse_run
from scenarios.analysis.run_figures import write_run_figures
from scenarios.analysis.steady_state import PROBES
from scenarios.cosim.master.recorder import TimeSeries

F_I, F_O = 200.0 / (2 * np.pi), 240.0 / (2 * np.pi)
FS = 2000.0
NAMES = ("disk1_time_history.png", "orbits.png", "disk1_spectrum.png",
         "amb1_vertical_current.png", "force_current.png")


@pytest.fixture(scope="module")
def synthetic_run(reference_model):
    """1.2 s at 2 kHz: unbalance sines at f_i, f_o and f_o - f_i, a start transient, sag in y,
    PID-like currents (AMB 1 vertical clipped at 3 A) and linear-law forces."""
    k_i, k_s = linear_coefficients(reference_model.amb)
    t = np.arange(int(1.2 * FS)) / FS
    channels: dict[str, np.ndarray] = {}
    for k, p in enumerate(PROBES):
        for j, ax in enumerate("xy"):
            w_i, w_o = 2 * np.pi * F_I * t + 0.3 * k, 2 * np.pi * F_O * t + 0.2 * k
            shift = 0.0 if ax == "x" else -np.pi / 2  # forward whirl: y lags x
            channels[f"rotor.{ax}_{p}"] = (
                -3e-5 * j + 2e-5 * np.cos(w_i + shift) + 8e-6 * np.cos(w_o + shift)
                + 2e-7 * np.cos(w_o - w_i) + 1e-7 * np.cos(2 * w_i)
                + 1e-5 * np.exp(-t / 0.03) * np.sin(2 * np.pi * 60.0 * t))
    for amb in ("amb1", "amb2", "amb3"):
        for ax in "xy":
            x = channels[f"rotor.{ax}_{amb}"]
            i = (0.8 if ax == "y" else 0.0) - 4e4 * (x - x.mean())
            if amb == "amb1" and ax == "y":
                i = 3.6 * np.sin(2 * np.pi * F_I * t)
            i = np.clip(i, -3.0, 3.0)
            channels[f"controller.i_{ax}_{amb}"] = i
            channels[f"{amb}.f{ax}"] = k_i * i + k_s * x
    names = tuple(channels)
    units = tuple("A" if n.startswith("controller") else ("N" if ".f" in n else "m")
                  for n in names)
    return TimeSeries(t, names, np.column_stack([channels[n] for n in names]), units)


def test_write_run_figures_makes_the_five_pngs(tmp_path, synthetic_run, reference_model):
    analysis = analyse_run(synthetic_run, F_I, F_O)
    curves = bearing_capacity_curves(reference_model.amb)
    paths = write_run_figures(synthetic_run, analysis, tmp_path, capacity_curves=curves,
                              clearance_m=reference_model.amb.air_gap_m / 2)
    assert sorted(p.name for p in paths) == sorted(NAMES)
    for name in NAMES:
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert len(data) > 10_000


def test_figures_skip_what_is_not_recorded(tmp_path, synthetic_run):
    keep = [k for k, n in enumerate(synthetic_run.names) if n.startswith("rotor.")
            and "disk1" not in n]
    series = TimeSeries(synthetic_run.t_s, tuple(synthetic_run.names[k] for k in keep),
                        synthetic_run.values[:, keep],
                        tuple(synthetic_run.units[k] for k in keep))
    # a clearance comparable to the orbit is drawn as a circle (the other branch)
    paths = write_run_figures(series, analyse_run(series, F_I, F_O), tmp_path, clearance_m=1e-4)
    assert [p.name for p in paths] == ["orbits.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
