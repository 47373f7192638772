"""The standalone FMUs in the hosts users run them in: the project's C host (no Python in
it), fmpy (the master) and libcosim (the exported SSP) — against the pythonfmu FMUs.

Figs 9 and 10 (unloaded; 200 N ramped onto disk 1) for 0.2 s at h = 2.5e-5 s, both force
laws. The standalone units run numba's machine code of the same kernels, compiled for the
same generic CPU, on the same numbers: equal bit for bit (the bound asserted is the issue's,
1e-12 of each channel's range; the equality found is printed).
"""

from __future__ import annotations

import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

from scenarios.runs.scenario_file import parse_scenario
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
def c_host_exe(tmp_path_factory):
    import fmpy

    from tests.fmus.test_c_host import HOST_SOURCE

    exe = tmp_path_factory.mktemp("standalone_host") / "fmi2_cosim_host"
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(["gcc", "-O2", "-Wall", "-Werror", f"-I{headers}", "-o", str(exe),
                    str(HOST_SOURCE), "-ldl"], check=True, capture_output=True, text=True)
    return exe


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
        runs[backend] = (np.loadtxt(out, delimiter=","), result)
    got, expected = runs["standalone"][0], runs["fmu"][0]
    assert got.shape == expected.shape == (8001, got.shape[1])
    worst = _worst(got, expected)
    print(f"\n{figure} {amb_model}: C host, standalone vs pythonfmu: worst {worst:.3g} of the "
          f"range, bit for bit: {np.array_equal(got, expected)}")
    assert worst <= BOUND
    # the fmpy master ran the standalone FMUs too: the same as with the pythonfmu ones
    sa, py = runs["standalone"][1], runs["fmu"][1]
    assert sa.verdict.status == py.verdict.status == "stable"
    assert _worst(sa.series.values, py.series.values) <= BOUND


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
