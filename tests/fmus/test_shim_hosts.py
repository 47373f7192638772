"""The Python FMUs' binary (the shim) never crashes a host (issue 21, item 5).

``shim_hosts/amb_thread_host.c`` runs the AMB FMU from C: from several threads at once
(the first instantiation included, with two copies of the FMU, i.e. two copies of the
binary in the process), freeing instances while other threads set and get values, or
one instantiation with the arguments a test gives. The same source is compiled linked
against the system's libpython (the host then holds a Python it has not started, or
starts it) and against a stand-in of another Python version (``fake_libpython.c``). Every
run's forces are compared with the force law's; every refusal must be NULL, one line on
stderr and one to the logger, and a normal exit.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from amb_nmcm.force_law import make_force_law
from fmus.fmu_binary import SHIM_SOURCES
from fmus.gcc import fmi2_headers
from fmus.model_data.amb_section import load_amb

HOSTS = Path(__file__).with_name("shim_hosts")
HOST_SOURCE = HOSTS / "amb_thread_host.c"
#: The host's environment: nothing of Python.
HOST_ENV = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "HOME": os.environ.get("HOME", "/")}
#: The system's Python (Debian's 3.11), whose shared library a host may be linked against.
SYSTEM_PYTHON = "/usr/bin/python3.11"


def _compile(out: Path, source: Path = HOST_SOURCE, flags: tuple[str, ...] = (),
             libraries: tuple[str, ...] = ()) -> Path:
    done = subprocess.run(["gcc", "-O2", "-std=c11", "-Wall", "-Wextra", "-Werror", *flags,
                           f"-I{fmi2_headers()}", "-o", str(out), str(source), "-ldl",
                           "-lpthread", *libraries], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    return _compile(tmp_path_factory.mktemp("shim_host") / "amb_thread_host")


def _extract(fmu: Path, folder: Path) -> Path:
    folder.mkdir(parents=True)
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    return folder


def _amb_args(fmu: Path) -> list[str]:
    """GUID, value reference of x, of fx."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return [md.guid, str(vr["x"]), str(vr["fx"])]


def _run(command: list[str], env: dict[str, str] | None = None, extra_env=None):
    return subprocess.run(command, env={**(env or HOST_ENV), **(extra_env or {})},
                          capture_output=True, text=True, timeout=300, check=False)


def _assert_forces(stdout: str, n: int) -> None:
    """Thread k's force at x = (k + 1) 1e-5 m equals the force law's (rel. 1e-12)."""
    law = make_force_law(load_amb())
    got = {int(line.split()[1]): float(line.split()[3]) for line in stdout.splitlines()
           if line.startswith("thread ")}
    assert sorted(got) == list(range(n))
    for k, fx in got.items():
        assert fx == pytest.approx(law.forces((k + 1) * 1e-5, 0.0, 0.0, 0.0)[0], rel=1e-12)


def _one_line(done, starts: str) -> str:
    """The binary's one stderr line and the logger's one line, both carrying the reason."""
    lines = [line for line in done.stderr.splitlines() if line.startswith("FMU instance")]
    logged = [line for line in done.stderr.splitlines() if line.startswith("[amb0 3 ")]
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"FMU instance 'amb0': {starts}")
    assert len(logged) == 1 and lines[0].split(": ", 1)[1] in logged[0]
    return lines[0]


def test_two_copies_instantiated_from_four_threads_at_once(host, built_fmus, tmp_path):
    """Two copies of the FMU (two copies of its binary, as two FMUs are), four threads
    calling the process's first fmi2Instantiate at once: three runs, each exit 0 with
    every thread's force right (before the process lock: SIGSEGV or a failed start)."""
    fmu = built_fmus["AMB"]
    folders = [_extract(fmu, tmp_path / f"copy{k}") for k in range(2)]
    for _ in range(3):
        done = _run([str(host), "concurrent", ":".join(map(str, folders)), *_amb_args(fmu),
                     "4"])
        assert done.returncode == 0, done.stderr
        _assert_forces(done.stdout, 4)


def _tsan_works(folder: Path) -> bool:
    probe = folder / "probe.c"
    probe.write_text("int main(void) { return 0; }\n")
    built = subprocess.run(["gcc", "-fsanitize=thread", "-o", str(folder / "probe"),
                            str(probe)], capture_output=True, check=False)
    return built.returncode == 0 and _run([str(folder / "probe")]).returncode == 0


def test_freeing_while_other_threads_set_and_get_is_race_free(host, built_fmus, tmp_path):
    """Two threads loop fmi2SetReal/fmi2GetReal (the direct path) on their instances while
    the main thread instantiates and frees 20 others, listed before theirs. The binary as
    built must run it cleanly; the same sources built with ThreadSanitizer must report no
    race (before one lock guarded the list: races on it and a heap-use-after-free)."""
    fmu = built_fmus["AMB"]
    folder = _extract(fmu, tmp_path / "amb")
    done = _run([str(host), "free-while-step", str(folder), *_amb_args(fmu), "2"])
    assert done.returncode == 0, done.stderr
    _assert_forces(done.stdout, 2)
    if not _tsan_works(tmp_path):
        pytest.skip("gcc's ThreadSanitizer does not build or run here")
    import sysconfig

    tsan = _extract(fmu, tmp_path / "amb_tsan")
    built = subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-g", "-fsanitize=thread",
                            "-std=gnu11", "-fvisibility=hidden",
                            f"-I{sysconfig.get_paths()['include']}",
                            f"-I{SHIM_SOURCES[0].parent}", f"-I{fmi2_headers()}", "-o",
                            str(tsan / "binaries" / "linux64" / "AMB.so"),
                            *map(str, SHIM_SOURCES), "-ldl", "-lpthread", "-lm"],
                           capture_output=True, text=True, check=False)
    assert built.returncode == 0, built.stderr
    tsan_host = _compile(tmp_path / "host_tsan", flags=("-O1", "-g", "-fsanitize=thread"))
    done = _run([str(tsan_host), "free-while-step", str(tsan), *_amb_args(fmu), "2"])
    assert "ThreadSanitizer" not in done.stderr, done.stderr
    assert done.returncode == 0, done.stderr
    _assert_forces(done.stdout, 2)


@pytest.mark.parametrize(("kind", "resources", "guid", "reason"), [
    ("0", None, None, "fmuType 0 (fmi2ModelExchange) requested: this FMU is co-simulation only"),
    ("1", "-", None, "fmuResourceLocation is NULL: expected the file URI"),
    ("1", "", None, "fmuResourceLocation is empty: expected the file URI"),
    ("1", "http://example.org/resources", None, "fmuResourceLocation "
     "'http://example.org/resources' is not a file URI"),
    ("1", None, "not-the-guid", "GUID 'not-the-guid' is not this FMU's ('"),
])
def test_bad_instantiation_requests_are_refused_in_one_line(host, built_fmus, tmp_path, kind,
                                                            resources, guid, reason):
    fmu = built_fmus["AMB"]
    folder = _extract(fmu, tmp_path / "amb")
    args = _amb_args(fmu)
    if guid is not None:
        args[0] = guid
    extra = {"HOST_FMU_TYPE": kind}
    if resources is not None:
        extra["HOST_RESOURCES"] = resources
    done = _run([str(host), "instantiate", str(folder), *args, "1"], extra_env=extra)
    assert done.returncode == 0, done.stderr  # no abort, no signal
    assert done.stdout.strip() == "NULL"
    assert reason in _one_line(done, "refused: ")


def _system_libpython() -> Path:
    done = subprocess.run([SYSTEM_PYTHON, "-I", "-c", "import sysconfig as s; print(s.get_config_"
                           "var('LIBDIR') + '/' + s.get_config_var('INSTSONAME'))"],
                          capture_output=True, text=True, check=False)
    library = Path(done.stdout.strip()) if done.returncode == 0 else None
    if library is None or not library.is_file():
        pytest.skip(f"needs {SYSTEM_PYTHON} with its shared library (apt-get install "
                    "libpython3.11)")
    return library


@pytest.mark.parametrize("start", [False, True], ids=["not-started", "started"])
def test_host_linked_against_the_system_libpython(built_fmus, tmp_path, start):
    """A C host linked against Debian's libpython 3.11 (not the Python that built the
    FMU): the binary uses that library, started by the host or not (before: SIGSEGV
    when not started, a second libpython loaded beside it)."""
    library = _system_libpython()
    host = _compile(tmp_path / "host_py", libraries=("-Wl,--no-as-needed", str(library)))
    fmu = built_fmus["AMB"]
    folder = _extract(fmu, tmp_path / "amb")
    flag = ["--start-python"] if start else []
    done = _run([str(host), *flag, "concurrent", str(folder), *_amb_args(fmu), "2"])
    assert done.returncode == 0, done.stderr
    _assert_forces(done.stdout, 2)


def test_host_holding_another_python_version_is_refused(built_fmus, tmp_path):
    """A host linked against a Python 3.12 library (a stand-in) it has not started: one
    line naming both versions, NULL, the host's normal exit."""
    stub = tmp_path / "libpython3.12.so.1.0"
    built = subprocess.run(["gcc", "-shared", "-fPIC", "-Wl,-soname,libpython3.12.so.1.0",
                            "-o", str(stub), str(HOSTS / "fake_libpython.c")],
                           capture_output=True, text=True, check=False)
    assert built.returncode == 0, built.stderr
    host = _compile(tmp_path / "host_py312", libraries=("-Wl,--no-as-needed", str(stub),
                                                        f"-Wl,-rpath,{tmp_path}"))
    fmu = built_fmus["AMB"]
    folder = _extract(fmu, tmp_path / "amb")
    done = _run([str(host), "instantiate", str(folder), *_amb_args(fmu), "1"])
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "NULL"
    line = _one_line(done, "cannot start: this process holds Python 3.12.1 (")
    assert "not started" in line and "this FMU needs Python 3.11" in line


def _record(folder: Path, **changes: str) -> None:
    """Rewrite keys of the extracted FMU's runtime record (``site`` replaces them all)."""
    path = folder / "resources" / "msds_python_runtime.txt"
    lines = [line for line in path.read_text().splitlines()
             if line.split("=", 1)[0] not in changes]
    path.write_text("\n".join([*lines, *(f"{k}={v}" for k, v in changes.items())]) + "\n")


def _venv_site_packages() -> Path:
    import numpy

    return Path(numpy.__file__).resolve().parents[1]


def test_the_record_relocated_by_the_environment(host, built_fmus, tmp_path):
    """The record naming a Python and packages that do not exist; MSDS_FMU_PYTHON names the
    system's Python 3.11 (its prefix /usr) and MSDS_FMU_PACKAGES a symlink to this
    environment's site-packages: the FMU runs and computes the force law's force."""
    library = _system_libpython()
    fmu = built_fmus["AMB"]
    folder = _extract(fmu, tmp_path / "amb")
    _record(folder, libpython=str(tmp_path / "gone" / "libpython3.11.so.1.0"),
            home=str(tmp_path / "gone"), site=str(tmp_path / "gone" / "site-packages"))
    link = tmp_path / "packages"
    link.symlink_to(_venv_site_packages())
    command = [str(host), "concurrent", str(folder), *_amb_args(fmu), "1"]
    for python in ("/usr", str(library)):  # the prefix, or the library itself
        done = _run(command, extra_env={"MSDS_FMU_PYTHON": python,
                                        "MSDS_FMU_PACKAGES": str(link)})
        assert done.returncode == 0, done.stderr
        _assert_forces(done.stdout, 1)


@pytest.mark.parametrize(("variable", "value", "reason"), [
    ("MSDS_FMU_PYTHON", "/nonexistent/python", "MSDS_FMU_PYTHON=/nonexistent/python: No such "
     "file or directory (expected a Python 3.11 installation's folder"),
    ("MSDS_FMU_PYTHON", "/tmp", "MSDS_FMU_PYTHON=/tmp: no lib/libpython3.11.so.1.0 in it"),
    ("MSDS_FMU_PACKAGES", "/nonexistent/site-packages", "MSDS_FMU_PACKAGES: "
     "/nonexistent/site-packages is not a folder (expected package folders holding numpy"),
])
def test_a_relocation_to_nothing_gives_one_line(host, built_fmus, tmp_path, variable, value,
                                                reason):
    fmu = built_fmus["AMB"]
    folder = _extract(fmu, tmp_path / "amb")
    done = _run([str(host), "instantiate", str(folder), *_amb_args(fmu), "1"],
                extra_env={variable: value})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "NULL"
    assert reason in _one_line(done, "cannot start: ")


def test_packages_without_numpy_name_the_variable(host, built_fmus, tmp_path):
    fmu = built_fmus["AMB"]
    folder = _extract(fmu, tmp_path / "amb")
    (tmp_path / "empty").mkdir()
    done = _run([str(host), "instantiate", str(folder), *_amb_args(fmu), "1"],
                extra_env={"MSDS_FMU_PACKAGES": str(tmp_path / "empty")})
    assert done.stdout.strip() == "NULL"
    line = _one_line(done, "cannot start: ModuleNotFoundError: No module named 'numpy'")
    assert f"packages searched in (MSDS_FMU_PACKAGES): {tmp_path / 'empty'}" in line


def _as_nobody(command: list[str], extra_env=None):
    env = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "HOME": "/nonexistent",
           **(extra_env or {})}
    return subprocess.run(["runuser", "-u", "nobody", "--", "env", "-i",
                           *(f"{k}={v}" for k, v in env.items()), *command],
                          capture_output=True, text=True, timeout=300, check=False)


@pytest.fixture
def public_folder():
    """A folder every user can read (pytest's are the builder's only)."""
    folder = Path(tempfile.mkdtemp(prefix="msds_public_"))
    folder.chmod(0o755)
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


def test_another_user_runs_an_fmu_built_by_root(host, built_fmus, public_folder):
    """User nobody runs the FMU root built. The recorded Python lives in root's home (mode
    700 here): one line saying so and what to set; the same FMU with the record naming the
    system's Python 3.11, readable, runs and computes the force law's force."""
    if os.geteuid() != 0 or shutil.which("runuser") is None:
        pytest.skip("needs root and runuser to run a host as user nobody")
    fmu = built_fmus["AMB"]
    exe = Path(shutil.copy2(host, public_folder / host.name))
    folder = _extract(fmu, public_folder / "amb")
    for path in [folder, *folder.rglob("*")]:
        path.chmod(0o755 if path.is_dir() else 0o644)
    command = [str(exe), "instantiate", str(folder), *_amb_args(fmu), "1"]
    recorded = next(line.split("=", 1)[1] for line in
                    (folder / "resources" / "msds_python_runtime.txt").read_text().splitlines()
                    if line.startswith("libpython="))
    probe = _as_nobody(["test", "-r", recorded])
    if probe.returncode == 0:
        pytest.skip(f"the recorded Python {recorded} is readable by nobody here")
    done = _as_nobody(command)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "NULL"
    line = _one_line(done, f"cannot start: cannot read {recorded} (Permission denied; "
                           "recorded Python, user id 65534): set MSDS_FMU_PYTHON")
    assert "MSDS_FMU_PACKAGES" in line
    site = _venv_site_packages()
    if _as_nobody(["test", "-r", str(site / "numpy" / "__init__.py")]).returncode != 0:
        pytest.skip(f"{site} is not readable by nobody")
    library = _system_libpython()
    _record(folder, libpython=str(library), home="/usr", site=str(site))
    done = _as_nobody([str(exe), "concurrent", str(folder), *_amb_args(fmu), "1"])
    assert done.returncode == 0, done.stderr
    _assert_forces(done.stdout, 1)
