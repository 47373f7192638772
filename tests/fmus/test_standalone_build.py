"""The standalone FMUs as files: what they need at run time, and that they describe the same
units as the pythonfmu FMUs.

Each check reads the built binaries (readelf/objdump), not our own record of them: a
standalone FMU must need nothing but the C library, for linux64 no glibc newer than 2.31.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from fmus.standalone.build import COMPILERS

#: The newest glibc the linux64 binaries may need (the issue's bound; measured below).
GLIBC_BOUND = (2, 31)
NAMES = ("DualRotor", "AMB", "Controller")


def _binary(fmu, platform, tmp_path):
    suffix = COMPILERS[platform][1]
    name = fmu.stem
    target = tmp_path / f"{name}_{platform}{suffix}"
    with zipfile.ZipFile(fmu) as archive:
        target.write_bytes(archive.read(f"binaries/{platform}/{name}{suffix}"))
    return target


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validates_and_no_execution_tool_is_needed(standalone_fmus, name):
    fmu = standalone_fmus[name]
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.coSimulation.needsExecutionTool is False
    assert md.coSimulation.modelIdentifier == name
    assert "needs no Python" in md.description
    with zipfile.ZipFile(fmu) as archive:
        names = archive.namelist()
    assert f"binaries/linux64/{name}.so" in names
    assert "resources/model_data.bin" in names
    assert not any(n.endswith(".py") for n in names)


@pytest.mark.parametrize("name", NAMES)
def test_same_variables_as_the_pythonfmu_fmu(standalone_fmus, built_fmus, name):
    def table(path):
        md = read_model_description(str(path))
        return [(v.name, v.valueReference, v.type, v.causality, v.variability, v.unit,
                 v.start, v.initial) for v in md.modelVariables]

    assert table(standalone_fmus[name]) == table(built_fmus[name])


@pytest.mark.parametrize("name", NAMES)
def test_linux64_binary_needs_only_the_c_library(standalone_fmus, name, tmp_path):
    binary = _binary(standalone_fmus[name], "linux64", tmp_path)
    dynamic = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True,
                             check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", dynamic))
    assert needed <= {"libc.so.6", "libm.so.6", "ld-linux-x86-64.so.2"}
    assert "RUNPATH" not in dynamic and "RPATH" not in dynamic
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(binary)],
                               capture_output=True, text=True, check=True).stdout.split()
    assert [s for s in undefined if s.startswith(("Py", "_Py", "numba", "NRT"))] == []
    symbols = subprocess.run(["objdump", "-T", str(binary)], capture_output=True, text=True,
                             check=True).stdout
    versions = {tuple(int(p) for p in v.split(".")) for v in
                re.findall(r"GLIBC_(\d+\.\d+(?:\.\d+)?)", symbols)}
    newest = max(versions)
    print(f"\n{name}: needs glibc >= {'.'.join(map(str, newest))}")
    assert newest <= GLIBC_BOUND
    exported = set(re.findall(r"\s(fmi2\w+)$", symbols, re.MULTILINE))
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal", "fmi2SetReal",
            "fmi2ExitInitializationMode", "fmi2FreeInstance"} <= exported
    assert not re.search(r"\smsds_(rt|entry)\w*$", symbols, re.MULTILINE)  # nothing else


@pytest.mark.skipif(shutil.which("x86_64-w64-mingw32-objdump") is None,
                    reason="mingw-w64 not installed (apt-get install gcc-mingw-w64-x86-64)")
@pytest.mark.parametrize("name", NAMES)
def test_win64_binary_needs_only_the_windows_c_runtime(standalone_fmus, name, tmp_path):
    binary = _binary(standalone_fmus[name], "win64", tmp_path)
    dump = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(binary)],
                          capture_output=True, text=True, check=True).stdout
    assert set(re.findall(r"DLL Name: (\S+)", dump)) <= {"KERNEL32.dll", "msvcrt.dll"}
    exported = re.findall(r"^\s+\[\s*\d+\] (\w+)$", dump, re.MULTILINE)
    assert "fmi2Instantiate" in exported and "fmi2DoStep" in exported
    assert [s for s in exported if not s.startswith("fmi2")] == []
