"""How often a Python host running the pythonfmu FMUs aborts at exit (heap corruption).

Run from the repository root::

    python benchmarks/exit_aborts.py [runs] [--fmus FOLDER] [--no-tcache]

Each run is a fresh process doing what :func:`fmus.kernel_cache.warm_kernel_caches` does:
fmpy's ``simulate_fmu`` on every FMU in every start-value variant of
:data:`fmus.kernel_cache.VARIANTS` (six simulations, six copies of the FMU binaries in
the process), then a normal exit. The FMUs are those of ``FOLDER``, else built here into
a temporary folder from this working tree. Prints the count of each exit code (-6:
SIGABRT, glibc's "corrupted double-linked list"), the last line of the first abort's
stderr, and the wall time.

Before the shim released pythonfmu's interpreter state in every host (issue 21), a
Python host wrote into pythonfmu's freed ``PyState`` block at exit; whether that aborts
depends on the heap's layout (the paths, the environment): measured 1 in 50, 0 in 230
(more in a loaded test run: 1 test run in 4, five warm-ups each). ``--no-tcache`` sets
``GLIBC_TUNABLES=glibc.malloc.tcache_count=0``, so that freed blocks go straight to
malloc's bins, where the write corrupts a list pointer: measured 1 in 30, 1 in 10, 2 in
10, 4 in 4, by layout. After the fix: 0 in 80 and 0 in 80 with tcache off. A
diagnostic, not a test: the deterministic test is ``tests/fmus/test_exit_heap.py``
(valgrind sees the write in every run without the fix).
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fmus.kernel_cache import VARIANTS  # noqa: E402

_CHILD = textwrap.dedent("""
    import json, sys
    from fmpy import simulate_fmu
    for path, variants in json.loads(sys.argv[1]):
        for start in variants:
            simulate_fmu(path, stop_time=3e-4, output_interval=1e-4, start_values=start)
""")


def count_exits(fmus: dict[str, Path], runs: int, no_tcache: bool) -> tuple[
        collections.Counter[int], str]:
    """Exit code -> count over ``runs`` fresh processes; the last stderr line of the first
    failed run ("" if none failed)."""
    plan = json.dumps([(str(path), list(VARIANTS.get(name, ({},))))
                       for name, path in fmus.items()])
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    if no_tcache:
        env["GLIBC_TUNABLES"] = "glibc.malloc.tcache_count=0"
    codes: collections.Counter[int] = collections.Counter()
    first = ""
    with tempfile.TemporaryDirectory(prefix="msds_exit_") as cwd:
        for _ in range(runs):
            done = subprocess.run([sys.executable, "-c", _CHILD, plan], cwd=cwd, env=env,
                                  capture_output=True, text=True, check=False)
            codes[done.returncode] += 1
            if done.returncode != 0 and not first:
                first = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
    return codes, first


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="?", type=int, default=50)
    parser.add_argument("--fmus", type=Path, help="folder of DualRotor/AMB/Controller.fmu")
    parser.add_argument("--no-tcache", action="store_true",
                        help="GLIBC_TUNABLES=glibc.malloc.tcache_count=0 in the runs")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="msds_exit_fmus_") as tmp:
        if args.fmus is not None:
            fmus = {name: args.fmus / f"{name}.fmu" for name in VARIANTS}
        else:
            from fmus.build import build_fmus
            fmus = build_fmus(Path(tmp), force=True)
        started = time.perf_counter()
        codes, first = count_exits(fmus, args.runs, args.no_tcache)
        wall = time.perf_counter() - started
    print(f"{args.runs} runs{' (tcache off)' if args.no_tcache else ''}: exit codes "
          f"{dict(sorted(codes.items()))}, aborts (-6) {codes.get(-6, 0)}, {wall:.1f} s")
    if first:
        print(f"first failure: {first}")


if __name__ == "__main__":
    main()
