"""The project's C host on linux64 and on win64 (mingw-w64, run under wine).

One C source (``c_host/fmi2_cosim_host.c`` with its platform layer) is built for both
platforms (:mod:`tests.fmus.c_host.hosts`); the win64 tests skip with one line when
mingw-w64 or wine is missing. Checked here:

* the resource location: a probe binary (``c_host/resource_probe.c``) in a folder whose
  name needs percent-encoding reads a file from its resources through the URI the host
  gives, on both platforms (``file:///Z:/...`` under wine);
* the example C FMUs (PIDBoard, OperationSignals) carry a win64 DLL next to their
  linux64 binary, with the same exports and no DLL beyond KERNEL32 and msvcrt;
* the same plan run by the linux64 host on the linux64 binaries and by the win64 host on
  the win64 binaries gives the same CSV: bit for bit in every column but the
  OperationSignals' ``load_force``, whose half-cosine ramp calls ``cos`` from the
  platform's C library (glibc, wine's msvcrt), there within 1e-12 of the column's range;
* the paced mode: the reported percentiles are those of the per-step log (numpy's
  quantiles, :func:`scenarios.cosim.realtime.latency.percentiles_us`), the pacing stretches the
  run to at least (n - 1) h, and the CSV equals the unpaced run's;
* a bad plan item ends the host with one line naming it.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fmus.gcc
from fmus.example_fmus import build_operation_signals, build_pid_board, default_platforms
from fmus.gcc import CompileError, compile_shared_library
from scenarios.cosim.realtime.latency import percentiles_us
from tests.fmus.c_host import hosts
from tests.fmus.c_host.hosts import CHost, HostUnavailableError, parse_report

PROBE_SOURCE = Path(__file__).with_name("c_host") / "resource_probe.c"
SUFFIX = {"linux64": ".so", "win64": ".dll"}
H = 2.5e-5  # s
STEPS = 8000  # 0.2 s
#: The OperationSignals' column in the example CSV computed with the C library's cos.
LIBM_COLUMNS = ("load_force",)
OPERATION = {"GUID": "{5f0276b9-f997-4dd4-8c60-49e582cc538b}",
             "outputs": ("omega_inner", "omega_outer", "load_force")}
PID = {"GUID": "{0b657f5f-174c-48b0-ab2b-60556ecb89fd}",
       "outputs": tuple(f"cmd_{k}" for k in range(1, 7))}


@pytest.fixture(params=["linux64", "win64"])
def host(request) -> CHost:
    return request.getfixturevalue(f"{request.param}_host")


@pytest.fixture(scope="module")
def example_folders(tmp_path_factory) -> dict[str, Path]:
    """The extracted PIDBoard and OperationSignals FMUs, built for linux64 and, where
    mingw-w64 is installed, win64."""
    dest = tmp_path_factory.mktemp("examples")
    fmus = [build_pid_board(dest), build_operation_signals(dest)]
    folders = {}
    for fmu in fmus:
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(dest / fmu.stem)
        folders[fmu.stem] = dest / fmu.stem
    return folders


def _run(host: CHost, folder: Path, lines: list[str], signals: np.ndarray, name: str = "out"):
    plan, signal_file = folder / f"{name}_plan.txt", folder / f"{name}_signals.txt"
    plan.write_text("\n".join(lines) + "\n")
    np.savetxt(signal_file, signals, fmt="%.17g")
    out = folder / f"{name}.csv"
    done = host.run(plan, signal_file, out)
    assert done.returncode == 0, done.stderr
    return np.loadtxt(out, delimiter=","), parse_report(done.stdout), done


# -- the resource location ---------------------------------------------------------------

@pytest.mark.parametrize("platform", ["linux64", "win64"])
def test_the_resource_uri_leads_the_fmu_to_its_files(platform, request, tmp_path):
    host = request.getfixturevalue(f"{platform}_host")
    folder = tmp_path / "probe#1%41+x"  # '#', '%' and '+' must be percent-encoded
    binary = folder / "binaries" / platform / f"ResourceProbe{SUFFIX[platform]}"
    binary.parent.mkdir(parents=True)
    compile_shared_library(PROBE_SOURCE, binary, ("-O2", "-std=c99", "-Wall", "-Wextra",
                                                  "-Werror"), platform=platform)
    (folder / "resources").mkdir()
    (folder / "resources" / "probe.txt").write_text("0.125\n")
    lines = ["step 0.5", "steps 2", "logging 1",
             f"unit probe {host.native_path(folder)} ResourceProbe {{x}}",
             "input 0 2 -1 1", "output 0 0", "output 0 1", "order 0"]
    got, _, done = _run(host, tmp_path, lines, np.array([[1.0, 7.5], [2.0, -3.25]]))
    # t, the two signals, the number read from the resources, the input round trip
    np.testing.assert_array_equal(got[:, 3], [0.125] * 3)
    np.testing.assert_array_equal(got[:, 4], [7.5, 7.5, -3.25])
    logged = [line for line in done.stderr.splitlines() if "ResourceProbe: URI" in line]
    assert len(logged) == 1
    encoded = f"{host.native_path(tmp_path)}/probe%231%2541%2Bx/resources".replace("\\", "/")
    if platform == "win64":
        assert f"URI file:///{encoded}," in logged[0]
        assert encoded.startswith("Z:/")
    else:
        assert f"URI file://{encoded}," in logged[0]


def test_a_folder_without_resources_gives_null_and_one_line(linux64_host, tmp_path):
    folder = tmp_path / "probe"
    binary = folder / "binaries" / "linux64" / "ResourceProbe.so"
    binary.parent.mkdir(parents=True)
    compile_shared_library(PROBE_SOURCE, binary, ("-O2",))
    plan = tmp_path / "plan.txt"
    plan.write_text(f"step 1\nsteps 1\nunit probe {folder} ResourceProbe {{x}}\norder 0\n")
    (tmp_path / "signals.txt").write_text("0\n")
    done = linux64_host.run(plan, tmp_path / "signals.txt", tmp_path / "out.csv")
    assert done.returncode == 1
    assert done.stderr.splitlines()[-1] == ("fmi2_cosim_host: unit probe: fmi2Instantiate "
                                            "returned NULL")
    assert f"cannot read a number from {folder}/resources/probe.txt" in done.stderr


# -- the example FMUs on win64 -----------------------------------------------------------

def _exports(binary: Path, platform: str) -> set[str]:
    if platform == "linux64":
        out = subprocess.run(["nm", "-D", "--defined-only", str(binary)], check=True,
                             capture_output=True, text=True).stdout
        return {line.split()[-1] for line in out.splitlines() if " T " in line}
    out = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(binary)], check=True,
                         capture_output=True, text=True).stdout
    table = out.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    return {line.split()[-1] for line in table.splitlines()[1:] if line.strip()}


@pytest.mark.parametrize("name", ["PIDBoard", "OperationSignals"])
def test_the_example_fmus_carry_a_win64_dll_like_their_linux_binary(example_folders, name):
    if shutil.which("x86_64-w64-mingw32-objdump") is None:
        pytest.skip("x86_64-w64-mingw32-objdump not found (binutils-mingw-w64-x86-64)")
    folder = example_folders[name]
    so = folder / "binaries" / "linux64" / f"{name}.so"
    dll = folder / "binaries" / "win64" / f"{name}.dll"
    if not dll.is_file():
        pytest.skip("example FMUs: no win64 DLL, x86_64-w64-mingw32-gcc not found on PATH")
    linux = {s for s in _exports(so, "linux64") if s.startswith("fmi2")}
    assert len(linux) == 34  # the 25 common and 9 co-simulation functions of FMI 2.0
    assert {s for s in _exports(dll, "win64") if s.startswith("fmi2")} == linux
    out = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], check=True,
                         capture_output=True, text=True).stdout
    imported = {line.split(":", 1)[1].strip() for line in out.splitlines()
                if "DLL Name:" in line}
    assert imported == {"KERNEL32.dll", "msvcrt.dll"}  # no libgcc or winpthread DLL


def _example_plan(host: CHost, folders: dict[str, Path], extra: tuple[str, ...] = ()):
    """OperationSignals (a run-up and a load ramp) and PIDBoard on six sines."""
    lines = [f"step {H!r}", f"steps {STEPS}", "start 0.0", *extra,
             f"unit ops {host.native_path(folders['OperationSignals'])} OperationSignals "
             f"{OPERATION['GUID']}",
             f"unit pid {host.native_path(folders['PIDBoard'])} PIDBoard {PID['GUID']}",
             # run_up, run_up_to, run_up_start, run_up_time, load, load_start, ramp time
             "param 0 B 5 1", "param 0 R 6 400.0", "param 0 R 7 0.01", "param 0 R 8 0.05",
             "param 0 R 9 200.0", "param 0 R 10 0.02", "param 0 R 11 0.1",
             "param 1 R 12 31.7", "param 1 R 13 287.0", "param 1 R 18 2.2",
             *(f"output 0 {vr}" for vr in range(3)),
             *(f"input 1 {k} -1 {k}" for k in range(6)),
             *(f"output 1 {6 + k}" for k in range(6)), "order 0 1"]
    t = np.arange(STEPS) * H
    signals = np.column_stack([3e-4 * np.sin(2 * math.pi * (50 + 170 * j) * t + j)
                               for j in range(6)])
    columns = ["t", *(f"signal_{j}" for j in range(6)), *OPERATION["outputs"],
               *PID["outputs"]]
    return lines, signals, columns


def test_linux64_and_win64_give_the_same_csv(linux64_host, win64_host, example_folders,
                                             tmp_path):
    results = {}
    for host in (linux64_host, win64_host):
        lines, signals, columns = _example_plan(host, example_folders)
        results[host.platform], _, _ = _run(host, tmp_path, lines, signals, host.platform)
    linux, win = results["linux64"], results["win64"]
    assert linux.shape == win.shape == (STEPS + 1, len(columns))
    libm = [columns.index(name) for name in LIBM_COLUMNS]
    exact = [k for k in range(len(columns)) if k not in libm]
    saturated = np.abs(linux[:, columns.index("cmd_1")]) == 2.2
    assert 0 < np.count_nonzero(saturated) < STEPS  # the limit is reached, not always
    np.testing.assert_array_equal(win[:, exact], linux[:, exact])
    scale = np.ptp(linux[:, libm], axis=0)
    worst = float(np.max(np.abs(win[:, libm] - linux[:, libm]) / scale))
    print(f"\nload_force: {np.count_nonzero(win[:, libm] != linux[:, libm])} of {STEPS + 1} "
          f"values differ, worst {worst:.2e} of the range")
    assert worst <= 1e-12


# -- timing and pacing -------------------------------------------------------------------

def test_the_timing_lines_are_complete(host, example_folders, tmp_path):
    lines, signals, _ = _example_plan(host, example_folders)
    _, report, _ = _run(host, tmp_path, lines, signals)
    made = report["instantiate"]
    assert made["units"] == 2 and made["libraries"] == 2 and made["platform"] == host.platform
    assert 0 <= made["from_first_instantiate_ms"] <= made["from_main_ms"] \
        <= made["from_process_start_ms"] + made["process_start_resolution_ms"]
    assert made["initialised_from_first_instantiate_ms"] >= made["from_first_instantiate_ms"]
    steps = report["step_time"]
    assert steps["steps"] == STEPS
    assert 0 < steps["median_us"] <= steps["p99_us"] <= steps["p999_us"] <= steps["max_us"]
    assert "realtime" not in report


def test_a_paced_run_reports_as_realtime_does(host, example_folders, tmp_path):
    """1 ms steps (slow enough for any machine), 300 of them, one set-up step, real-time
    priority 1 asked for: the line's percentiles are those of the step log, the run lasts
    at least 298 h, and the results are those of the unpaced run. The priority is in
    force, or refused in one line (not root) and the run goes on."""
    n, h = 300, 1e-3
    extra = ("realtime 1", "priority 1",
             f"step_log {host.native_path(tmp_path / 'steps.txt')}")
    lines, signals, _ = _example_plan(host, example_folders, extra)
    lines = [line.replace(f"steps {STEPS}", f"steps {n}").replace(f"step {H!r}", f"step {h}")
             for line in lines]
    paced, report, done = _run(host, tmp_path, lines, signals[:n], "paced")
    unpaced, _, _ = _run(host, tmp_path, [line for line in lines if line not in extra],
                         signals[:n], "unpaced")
    np.testing.assert_array_equal(paced, unpaced)
    rt = report["realtime"]
    assert rt["steps"] == n - 1 and rt["step_us"] == rt["deadline_us"] == 1000.0
    refused = [line for line in done.stderr.splitlines() if "priority 1 refused" in line]
    assert (rt["priority"], len(refused)) in ((1.0, 0), (0.0, 1))
    log = np.loadtxt(tmp_path / "steps.txt", dtype=np.int64)
    np.testing.assert_array_equal(log[:, 0], np.arange(1, n + 1))
    paced_steps = log[1:]  # the set-up step apart
    quantiles = {"median": 0.5, "p99": 0.99, "p999": 0.999, "max": 1.0}
    for kind, values in (("computation", paced_steps[:, 1]), ("lateness", paced_steps[:, 2])):
        expected = percentiles_us(values, quantiles)
        for name, value in expected.items():
            assert rt[f"{kind}_{name}_us"] == pytest.approx(value, abs=1e-3)  # printed %.3f
    assert rt["misses"] == np.count_nonzero(paced_steps[:, 2] > 0)
    assert rt["too_slow"] == float(2 * rt["misses"] > rt["steps"])
    assert rt["setup_us"] == pytest.approx(log[0, 1] / 1e3, abs=1e-3)
    # the last paced step is released (n - 2) h after T0 and lasts its computation
    assert rt["wall_time_s"] >= (n - 2) * h
    assert rt["real_time_factor"] == pytest.approx((n - 1) * h / rt["wall_time_s"], rel=1e-5)


@pytest.mark.parametrize(("item", "message"), [
    ("realtme 1", "plan: unknown item realtme in: realtme 1"),
    ("deadline_s -1e-3", "plan: deadline_s must be > 0, got: deadline_s -1e-3"),
    ("spin_s fast", "plan: spin_s needs a number, got: spin_s fast"),
    ("realtime 2", "plan: realtime must be 0 or 1"),
])
def test_a_bad_plan_item_is_named_in_one_line(linux64_host, example_folders, tmp_path, item,
                                              message):
    lines, signals, _ = _example_plan(linux64_host, example_folders, (item,))
    plan = tmp_path / "plan.txt"
    plan.write_text("\n".join(lines) + "\n")
    np.savetxt(tmp_path / "signals.txt", signals, fmt="%.17g")
    done = linux64_host.run(plan, tmp_path / "signals.txt", tmp_path / "out.csv")
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [f"fmi2_cosim_host: {message}"]


def test_the_win64_dll_is_built_where_mingw_is_installed(tmp_path, monkeypatch):
    which = fmus.gcc.shutil.which
    monkeypatch.setattr(fmus.gcc.shutil, "which",
                        lambda name: None if "mingw" in name else which(name))
    assert default_platforms() == ("linux64",)
    with zipfile.ZipFile(build_pid_board(tmp_path)) as archive:
        assert sorted(archive.namelist()) == ["binaries/linux64/PIDBoard.so",
                                              "modelDescription.xml"]
    with pytest.raises(CompileError, match=r"^x86_64-w64-mingw32-gcc not found on PATH: it "
                                           r"compiles pid_board.c into an FMU binary for "
                                           r"win64$"):
        build_pid_board(tmp_path / "win", ("linux64", "win64"))
    with pytest.raises(CompileError, match=r"^platforms: each must be one of \['linux64', "
                                           r"'win64'\], got 'darwin64'$"):
        build_pid_board(tmp_path, ("darwin64",))


@pytest.mark.parametrize(("missing", "call", "reason"), [
    ("x86_64-w64-mingw32-gcc", lambda tmp: hosts.build_host("win64", tmp),
     "win64 C host: x86_64-w64-mingw32-gcc not found on PATH (Debian: apt-get install "
     "gcc-mingw-w64-x86-64)"),
    ("wine", lambda tmp: hosts.wine_setup(),
     "win64 C host: wine not found on PATH (Debian: apt-get install wine64)"),
])
def test_a_missing_tool_is_one_line_of_reason(monkeypatch, tmp_path, missing, call, reason):
    which = hosts.shutil.which
    monkeypatch.setattr(hosts.shutil, "which",
                        lambda name, **kw: None if name.startswith(missing) else which(name, **kw))
    with pytest.raises(HostUnavailableError) as caught:
        call(tmp_path)
    assert str(caught.value) == reason
    assert list(tmp_path.iterdir()) == []  # nothing built, no prefix made
