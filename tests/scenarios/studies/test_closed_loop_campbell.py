"""Closed-loop Campbell diagram: eigenvalues against numpy, tracking, critical speeds."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from controller.closed_loop import closed_loop_state_space
from scenarios.studies.closed_loop_campbell import (
    ClosedLoopCampbell,
    closed_loop_campbell,
    critical_speeds,
    plot_closed_loop_campbell,
)

SPEEDS = np.linspace(0.0, 400.0, 41)
R_S = 1.2


@pytest.fixture(scope="module")
def campbell(reference_loop):
    return closed_loop_campbell(reference_loop, SPEEDS, max_frequency_hz=200.0)


def _direct(loop, omega, max_hz=200.0, min_imag=1e-6, max_zeta=None):
    """Oscillatory eigenvalues straight from numpy, sorted by frequency."""
    lam = np.linalg.eigvals(closed_loop_state_space(loop, omega).A)
    keep = (lam.imag > min_imag) & (lam.imag / (2 * np.pi) < max_hz)
    if max_zeta is not None:
        keep &= -lam.real / np.abs(lam) < max_zeta
    lam = lam[keep]
    return lam[np.argsort(lam.imag)]


def test_standstill_frequencies_are_the_closed_loop_eigenvalues(campbell, reference_loop):
    # at standstill every closed-loop root is either clearly oscillatory or real (up to a
    # 1e-12 rounding pair), so no damping-ratio cut is needed for the reference set
    ref = _direct(reference_loop, 0.0)
    f = campbell.frequencies_hz[0]
    ok = np.isfinite(f)
    assert ok.sum() == ref.size == 12
    order = np.argsort(f[ok])
    assert_allclose(f[ok][order], ref.imag / (2 * np.pi), rtol=0, atol=1e-9)
    assert_allclose(campbell.damping_ratios[0][ok][order], -ref.real / np.abs(ref), rtol=0,
                    atol=1e-9)


def test_at_speed_the_set_is_the_oscillatory_eigenvalues(campbell, reference_loop):
    # spinning, the integrator/filter roots turn complex with zeta = 1 - 1e-6: cut at 0.99
    k = 20
    ref = _direct(reference_loop, SPEEDS[k], max_zeta=0.99)
    f = campbell.frequencies_hz[k]
    assert_allclose(np.sort(f[np.isfinite(f)]), ref.imag / (2 * np.pi), rtol=0, atol=1e-9)


def test_branches_are_continuous_and_keep_their_whirl(campbell):
    f = campbell.frequencies_hz
    jumps = np.abs(np.diff(f, axis=0))
    assert np.nanmax(jumps) < 3.0  # Hz per 10 rad/s
    for mode in range(campbell.n_modes):
        ok = np.flatnonzero(np.isfinite(f[:, mode]))
        assert ok[0] == 0 and np.all(np.diff(ok) == 1)  # born at standstill, no gaps
        if ok[-1] < SPEEDS.size - 1:  # ends only by leaving the range at the top
            assert f[ok[-1], mode] > 190.0
        whirl = {str(campbell.whirl[k, mode]) for k in ok if k > 0}  # ω = 0 is degenerate
        assert len(whirl) == 1 and "" not in whirl, (mode, whirl)


def test_coarse_tracking_matches_a_fine_grid(campbell, reference_loop):
    fine = closed_loop_campbell(reference_loop, np.linspace(0.0, 400.0, 401))
    coarse_on_fine = fine.frequencies_hz[::10]
    for mode in range(campbell.n_modes):
        c = campbell.frequencies_hz[:, mode]
        diff = np.nanmax(np.abs(coarse_on_fine - c[:, None]), axis=0)
        assert np.nanmin(diff) < 1e-9, mode  # the same branch exists on the fine grid


def test_critical_speeds_of_a_constant_branch_are_closed_form():
    w = np.linspace(0.0, 400.0, 41)
    f = np.column_stack([np.full(w.size, 30.0), 10.0 + 0.05 * w])
    f[30:33, 1] = np.nan  # a gap: no crossing is reported across it
    syn = ClosedLoopCampbell(w, f, np.full(f.shape, 0.05))
    found = critical_speeds(syn, R_S)
    by = {(c.mode, c.excitation): c for c in found}
    assert_allclose(by[0, "f_i"].omega_inner_rad_s, 2 * np.pi * 30.0, rtol=1e-12)
    assert_allclose(by[0, "f_o"].omega_inner_rad_s, 2 * np.pi * 30.0 / R_S, rtol=1e-12)
    assert by[0, "f_i"].frequency_hz == pytest.approx(30.0, rel=1e-12)
    # 10 + 0.05 w = k w / 2 pi  ->  w = 10 / (k / 2 pi - 0.05)
    assert_allclose(by[1, "f_i"].omega_inner_rad_s, 10.0 / (1 / (2 * np.pi) - 0.05), rtol=1e-12)
    assert_allclose(by[1, "f_o"].omega_inner_rad_s, 10.0 / (R_S / (2 * np.pi) - 0.05),
                    rtol=1e-12)
    assert len(found) == 4
    assert [c.omega_inner_rad_s for c in found] == sorted(c.omega_inner_rad_s for c in found)
    # counter-rotation: the f_o line is |r_s| f_i
    assert_allclose([c.omega_inner_rad_s for c in critical_speeds(syn, -R_S)],
                    [c.omega_inner_rad_s for c in found], rtol=1e-12)


def test_critical_speeds_skip_gaps_and_the_standstill_origin():
    w = np.linspace(0.0, 400.0, 41)
    f = np.column_stack([0.5 * w / (2 * np.pi), np.full(w.size, 30.0),
                         np.full(w.size, 50.0)])  # mode 0 meets the lines only at f = 0
    f[15:25, 1] = np.nan  # hides the 30 Hz crossings at 157 and 188 rad/s
    f[-1, 2] = 400.0 / (2 * np.pi)  # exactly on the f_i line at the last grid speed
    found = critical_speeds(ClosedLoopCampbell(w, f, np.zeros(f.shape)), R_S)
    assert [(c.mode, c.excitation) for c in found] == [(2, "f_o"), (2, "f_i"), (2, "f_i")]
    assert_allclose([c.omega_inner_rad_s for c in found],
                    [2 * np.pi * 50.0 / R_S, 2 * np.pi * 50.0, 400.0], rtol=1e-12)


def test_reference_critical_speeds_are_eigenvalues_on_the_lines(campbell, reference_loop):
    found = critical_speeds(campbell, R_S)
    assert found
    forward_fi = [c for c in found if c.excitation == "f_i" and c.whirl == "forward"]
    assert forward_fi and 150.0 < forward_fi[0].omega_inner_rad_s < 250.0
    for c in found:
        k = 1.0 if c.excitation == "f_i" else R_S
        line_hz = k * c.omega_inner_rad_s / (2 * np.pi)
        assert c.frequency_hz == pytest.approx(line_hz, abs=1e-9)
        lam = _direct(reference_loop, c.omega_inner_rad_s, max_zeta=0.99)
        # linear interpolation over 10 rad/s: the branch is within 0.05 Hz of the line
        assert np.min(np.abs(lam.imag / (2 * np.pi) - line_hz)) < 0.05, c


def test_plot_closed_loop_campbell_writes_a_png(tmp_path, campbell):
    path = plot_closed_loop_campbell(tmp_path / "campbell.png", campbell, R_S,
                                     critical_speeds(campbell, R_S))
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
