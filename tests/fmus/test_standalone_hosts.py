"""The standalone FMUs in the hosts users run them in: the project's C host (no Python in
it), fmpy (the master) and libcosim (the exported SSP) — against the pythonfmu FMUs; and
their win64 DLLs in the same C host built for Windows, under wine, against the linux64
binaries.

Figs 9 and 10 (unloaded; 200 N ramped onto disk 1) for 0.2 s at h = 2.5e-5 s, both force
laws. The standalone units run numba's machine code of the same kernels, compiled for the
same generic CPU, on the same numbers. They are equal to round-off: bit for bit on some
machines, within a few 1e-13 of each channel's range on others (an AMD EPYC with AVX-512:
1.9e-13 with the NMCM). The bound asserted is 1e-12 of each channel's range, except for the
channels that are round-off only (the linear law's fx0, fy0, zero but for the last bits of
two magnet forces of 100 N), which are compared against their AMB's force range
(:func:`_platform_scale`); the equality found is printed.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from fmus.standalone.build import built_platforms
from scenarios.runs.scenario_file import parse_scenario
from tests.fmus.c_host.hosts import parse_report
from tests.fmus.test_c_host import HOST_ENV, _run_host, write_plan

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
BOUND = 1e-12


def _figure(name: str, amb_model: str, stop_s: float = 0.2, coupling: str = "gauss-seidel"):
    path = SCENARIOS / name
    data = tomllib.loads(path.read_text())
    data["scenario"]["amb_models"] = [amb_model]
    data["simulation"].update(stop_time_s=stop_s, coupling=coupling,
                              output_interval_s=data["simulation"]["step_s"])
    return parse_scenario(data, path)


def _worst(got: np.ndarray, expected: np.ndarray) -> float:
    scale = np.ptp(expected, axis=0)
    scale[scale == 0.0] = 1.0
    return float(np.max(np.abs(got - expected) / scale))


@pytest.fixture(scope="module")
def c_host_exe(linux64_host):
    return linux64_host.executable


@pytest.mark.parametrize("figure", ["fig9_unloaded.toml", "fig10_loaded.toml"])
@pytest.mark.parametrize("amb_model", ["nmcm", "linear"])
def test_standalone_system_in_the_c_host_equals_the_pythonfmu_system(
        c_host_exe, standalone_fmus, built_fmus, tmp_path, figure, amb_model):
    scenario = _figure(figure, amb_model)
    py_dir = next(iter(built_fmus.values())).parent
    sa_dir = next(iter(standalone_fmus.values())).parent
    runs = {}
    for backend, folder in (("fmu", py_dir), ("standalone", sa_dir)):
        work = tmp_path / backend
        work.mkdir()
        plan, signals, result, _ = write_plan(scenario, amb_model, folder, work, backend)
        out = work / "out.csv"
        done = _run_host(c_host_exe, plan, signals, out, HOST_ENV)
        assert done.returncode == 0, done.stderr
        runs[backend] = (np.loadtxt(out, delimiter=","), result, plan)
    got, expected = runs["standalone"][0], runs["fmu"][0]
    assert got.shape == expected.shape == (8001, got.shape[1])
    channels = _host_channels(runs["fmu"][2])
    assert len(channels) == got.shape[1] - 1
    worst = float(np.max(np.abs(got - expected) / _platform_scale(expected, channels)))
    print(f"\n{figure} {amb_model}: C host, standalone vs pythonfmu: worst {worst:.3g} of the "
          f"range (own range: {_worst(got, expected):.3g}), bit for bit: "
          f"{np.array_equal(got, expected)}")
    assert worst <= BOUND
    # the fmpy master ran the standalone FMUs too: the same as with the pythonfmu ones
    sa, py = runs["standalone"][1], runs["fmu"][1]
    assert sa.verdict.status == py.verdict.status == "stable"
    keys = [(name.split(".")[0], unit) for name, unit in zip(py.series.names, py.series.units,
                                                             strict=True)]
    series_scale = _channel_scale(py.series.values, keys)
    assert float(np.max(np.abs(sa.series.values - py.series.values) / series_scale)) <= BOUND


def _host_channels(plan: Path) -> list[tuple[str, str]]:
    """(unit instance, physical unit) of each column of the C host's CSV after the time."""
    lines = plan.read_text().splitlines()
    found = []
    units = [line.split() for line in lines if line.startswith("unit ")]
    n_signals = len((plan.parent / "signals.txt").open().readline().split())
    found += [("operation", "")] * n_signals
    order = next(line for line in lines if line.startswith("order ")).split()[1:]
    for k in map(int, order):
        md = read_model_description(units[k][2])
        unit_of = {v.valueReference: v.unit or "" for v in md.modelVariables if v.type == "Real"}
        found += [(units[k][1], unit_of[int(line.split()[2])]) for line in lines
                  if line.startswith(f"output {k} ")]
    return found


def _channel_scale(values: np.ndarray, channels: list[tuple[str, str]]) -> np.ndarray:
    """Each column's range; for a channel that is round-off only (every value below 1e-12
    of the largest range among its unit's channels of the same physical unit: a force
    that is zero but for the cancellation of two magnet forces), that largest range, the
    size of the numbers whose last bits it holds. ``channels``: (unit instance, physical
    unit) of each column."""
    ranges = np.ptp(values, axis=0)
    scale = ranges.copy()
    for k, key in enumerate(channels):
        group = max(r for r, other in zip(ranges, channels, strict=True) if other == key)
        if np.max(np.abs(values[:, k])) <= 1e-12 * group:
            scale[k] = group
    scale[scale == 0.0] = 1.0
    return scale


def _platform_scale(expected: np.ndarray, channels: list[tuple[str, str]]) -> np.ndarray:
    """:func:`_channel_scale` of a C host's CSV (time in column 0, its range at least 1 s)."""
    return np.concatenate([[max(np.ptp(expected[:, 0]), 1.0)],
                           _channel_scale(expected[:, 1:], channels)])


@pytest.mark.parametrize("figure", ["fig9_unloaded.toml", "fig10_loaded.toml"])
@pytest.mark.parametrize("amb_model", ["nmcm", "linear"])
def test_the_win64_binaries_under_wine_equal_the_linux64_ones(
        linux64_host, win64_host, standalone_fmus, tmp_path, figure, amb_model):
    """The same plan (written from the fmpy master's run of the standalone FMUs) in the
    linux64 host on the linux64 binaries and in the win64 host, under wine, on the win64
    DLLs. Not bit for bit: the C libraries' exp, pow, cos ... (glibc, wine's msvcrt)
    differ in the last bit now and then. The bound is the issue's, 1e-12 of each
    channel's range, except for the channels that are round-off only (the linear law's
    zero-displacement forces fx0, fy0: differences of two magnet forces of 100 N, whose
    last bits are 1e-14 N), compared against their AMB's force range
    (:func:`_platform_scale`); the equality found is printed."""
    if any("win64" not in platforms for platforms in built_platforms(
            next(iter(standalone_fmus.values())).parent).values()):
        pytest.skip("standalone FMUs: no win64 binaries (x86_64-w64-mingw32-gcc not found)")
    scenario = _figure(figure, amb_model)
    sa_dir = next(iter(standalone_fmus.values())).parent
    plan, signals, _, _ = write_plan(scenario, amb_model, sa_dir, tmp_path, "standalone")
    runs = {}
    for host in (linux64_host, win64_host):
        done = host.run(plan, signals, tmp_path / f"{host.platform}.csv")
        assert done.returncode == 0, done.stderr
        runs[host.platform] = np.loadtxt(tmp_path / f"{host.platform}.csv", delimiter=",")
        report = parse_report(done.stdout)
        print(f"\n{figure} {amb_model} {host.platform}: step median "
              f"{report['step_time']['median_us']:.2f} us, p99 {report['step_time']['p99_us']:.2f}"
              f" us; instantiated {report['instantiate']['from_process_start_ms']:.1f} ms after "
              "the process start")
    got, expected = runs["win64"], runs["linux64"]
    assert got.shape == expected.shape == (8001, got.shape[1])
    channels = _host_channels(plan)
    assert len(channels) == got.shape[1] - 1
    scale = _platform_scale(expected, channels)
    worst = float(np.max(np.abs(got - expected) / scale))
    noise = int(np.count_nonzero(scale[1:] != np.where(np.ptp(expected[:, 1:], axis=0) == 0,
                                                       1.0, np.ptp(expected[:, 1:], axis=0))))
    print(f"{figure} {amb_model}: win64 (wine) vs linux64: worst {worst:.3g} of the range "
          f"({noise} round-off channels against their force range; own range: "
          f"{_worst(got, expected):.3g}), bit for bit: {np.array_equal(got, expected)}")
    assert worst <= BOUND


def test_the_standalone_ssp_in_libcosim_equals_the_pythonfmu_ssp(tmp_path):
    """Jacobi (libcosim's algorithm), Fig. 9, NMCM, 0.1 s; the package of standalone FMUs
    needs no Python in libcosim's process."""
    from scenarios.cosim.ssp.libcosim_engine import run_libcosim
    from scenarios.runs.ssp_export import export_ssp

    scenario = _figure("fig9_unloaded.toml", "nmcm", stop_s=0.1, coupling="jacobi")
    runs = {}
    for standalone in (False, True):
        ssp = export_ssp(scenario, tmp_path / f"fig9_{standalone}.ssp", "nmcm",
                         standalone=standalone)
        runs[standalone] = run_libcosim(str(ssp), 0.1)
    got, expected = runs[True], runs[False]
    assert got.series.names == expected.series.names
    assert got.series.values.shape == expected.series.values.shape
    assert np.ptp(expected.series.values) > 0.0
    worst = _worst(got.series.values, expected.series.values)
    print(f"\nlibcosim, standalone vs pythonfmu SSP: worst {worst:.3g} of the range")
    assert worst <= BOUND


def test_a_scenario_with_its_own_model_runs_on_standalone_fmus_built_for_it(tmp_path):
    """The paper's controller variant (another model file: undamped rotor, 10 kHz board,
    tau = T_s): the standalone FMUs are built for the scenario's parameters, in a folder
    of their own, and equal the pythonfmu system bit for bit (0.05 s, NMCM)."""
    from fmus.standalone.build import baked_parameters
    from scenarios.runs.run import prepare, run_model

    path = SCENARIOS / "fig10_paper_controller.toml"
    data = tomllib.loads(path.read_text())
    data["scenario"]["amb_models"] = ["nmcm"]
    data["simulation"].update(stop_time_s=0.05)
    scenario = parse_scenario(data, path)
    model, system = prepare(scenario)
    got = run_model(scenario, "nmcm", "standalone", model, system)[0]
    expected = run_model(scenario, "nmcm", "fmu", model, system)[0]
    assert got.verdict.status == expected.verdict.status
    assert np.ptp(expected.series.values) > 0.0
    assert np.array_equal(got.series.values, expected.series.values)
    baked = baked_parameters({"Controller": {"sample_time": 1e-4, "kp": 40.0},
                              "DualRotor": {"newmark_gamma": 0.6, "amb_coupling": "force"}})
    assert baked == {"Controller": {"sample_time": 1e-4}}  # honoured, keys, defaults: out
