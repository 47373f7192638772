"""A Python host that ran the pythonfmu FMUs exits without touching freed memory (issue 21).

pythonfmu 0.7's binary frees its interpreter state (a ``std::shared_ptr<PyState>``) among
its C++ static destructors at exit, then its ``__attribute__((destructor))`` assigns to
that shared_ptr again: the use count of the freed block is decremented. When that block
sits in a malloc bin the write lands on its list pointer and a later free aborts the
host ("corrupted double-linked list", about 1 exit in 50-150, more in a loaded test
run). The shim releases that state first, in every host (``release_at_exit`` in
``fmus/shim/msds_fmi2_shim.c``; before, only when Python was still running, i.e. never
in a Python host, which finalises Python before exit's handlers).

The abort itself depends on the heap's layout; the write does not: valgrind reports it
in every run without the fix (``Invalid read`` in ``finalizePythonInterpreter``, from
``_dl_fini``, of a block freed by ``__run_exit_handlers``). Counting aborts over many
runs is ``benchmarks/exit_aborts.py``.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import textwrap

import pytest

#: fmpy's simulate_fmu on one FMU, as warm_kernel_caches does, then a normal exit.
_CHILD = textwrap.dedent("""
    import sys
    from fmpy import simulate_fmu
    result = simulate_fmu(sys.argv[1], stop_time=3e-4, output_interval=1e-4,
                          start_values={"x_amb1": 1e-5})
    print("rows", len(result), flush=True)
""")


def _errors(log: str) -> list[str]:
    """valgrind's error records (one text each, its stack included)."""
    records, current = [], []
    for line in log.splitlines():
        text = re.sub(r"^==\d+== ?", "", line)
        if text == "":
            if current:
                records.append("\n".join(current))
            current = []
        else:
            current.append(text)
    if current:
        records.append("\n".join(current))
    return [r for r in records if re.match(r"(Invalid (read|write|free)|Mismatched free)", r)]


def test_python_host_exit_touches_no_freed_memory_of_pythonfmu(built_fmus, tmp_path):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind not installed (apt-get install valgrind): the exit-time "
                    "heap check cannot run")
    log = tmp_path / "valgrind.log"
    done = subprocess.run([valgrind, "--error-limit=no", "--num-callers=20",
                           f"--log-file={log}", sys.executable, "-c", _CHILD,
                           str(built_fmus["Controller"])], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "rows 4" in done.stdout  # the run happened: 0 to 3e-4 s every 1e-4 s
    text = log.read_text()
    assert "ERROR SUMMARY" in text  # valgrind ran to the end
    in_fmu = [r for r in _errors(text)
              if "libpythonfmu-export.so" in r or "/binaries/linux64/" in r]
    assert in_fmu == [], "\n\n".join(in_fmu[:3])
