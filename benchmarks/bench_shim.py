"""Cost of the Python FMUs' direct path: fmi2SetReal + fmi2GetReal without Python.

Run from the repository root::

    python benchmarks/bench_shim.py [RUNS]

Builds the FMUs if needed (``build/fmus``), compiles the tests' C host
``tests/fmus/shim_hosts/amb_thread_host.c`` and runs its ``direct-cost`` mode ``RUNS``
times (default 7) on the AMB FMU: 10^6 pairs of fmi2SetReal and fmi2GetReal of one
Real input on the first of 1 or 5 instances (the binary looks the instance up in its
locked list; a macro step of the five-unit system makes about ten such calls). Prints the
median and the range in ns per pair.
"""

from __future__ import annotations

import re
import statistics
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fmpy import read_model_description  # noqa: E402

from fmus.build import build_fmus  # noqa: E402
from fmus.gcc import fmi2_headers  # noqa: E402

HOST = Path(__file__).resolve().parents[1] / "tests" / "fmus" / "shim_hosts" / "amb_thread_host.c"
ENV = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8"}


def main(runs: int) -> None:
    fmu = build_fmus()["AMB"]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with tempfile.TemporaryDirectory(prefix="msds_bench_shim_") as tmp:
        folder, exe = Path(tmp) / "AMB", Path(tmp) / "host"
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder)
        subprocess.run(["gcc", "-O2", "-std=c11", f"-I{fmi2_headers()}", "-o", str(exe),
                        str(HOST), "-ldl", "-lpthread"], check=True)
        for instances in (1, 5):
            ns = []
            for _ in range(runs):
                done = subprocess.run([str(exe), "direct-cost", str(folder), md.guid,
                                       str(vr["x"]), str(vr["fx"]), str(instances)],
                                      env={**ENV, "HOME": tmp}, capture_output=True,
                                      text=True, check=True)
                ns.append(float(re.search(r"ns per pair ([\d.]+)", done.stdout).group(1)))
            print(f"{instances} instance(s): {statistics.median(ns):.1f} ns per "
                  f"fmi2SetReal + fmi2GetReal pair (median of {runs}; {min(ns):.1f}-"
                  f"{max(ns):.1f})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
