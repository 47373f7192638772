"""Start of the three unit FMUs in a fresh process, as a tool starts them.

Run from the repository root::

    python benchmarks/bench_fmu_start.py [RUNS]

Builds the FMUs if needed (``build/fmus``). Then, ``RUNS`` times (default 5) and
alternately, a fresh interpreter that knows nothing of the project (``python -I`` in a
temporary folder) imports fmpy and, for each FMU, extracts it, instantiates it, sets it
up, initialises it and takes one step of 1e-4 s. Two sets of FMUs are started:

* **compiled**: the FMUs as built, with their ahead-of-time compiled kernels;
* **numba cache**: the same FMUs without them (and so with a stable package copy of
  their own), run once beforehand so that numba's cache holds their machine code:
  what the start cost before the kernels were compiled ahead of time.

Prints, per set, the median and the range of the fmpy import and of the three FMUs'
start (the sum over the FMUs, fmpy's import excluded: a tool pays it once, whatever it
loads), whether numba was imported, and the ratio of the medians.
"""

from __future__ import annotations

import hashlib
import json
import statistics
import subprocess
import sys
import tempfile
import textwrap
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fmus.build import build_fmus  # noqa: E402
from fmus.fmu_bootstrap import DIGEST_FILE, KERNEL_FILES, SHIPPED_PACKAGES  # noqa: E402

NAMES = ("DualRotor", "AMB", "Controller")

_START = textwrap.dedent("""
    import json, sys, time
    t0 = time.perf_counter()
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    fmpy_s = time.perf_counter() - t0
    times = {}
    for path in sys.argv[1:]:
        t = time.perf_counter()
        md = read_model_description(path)
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="u")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 1e-4)
        times[path] = time.perf_counter() - t
    print(json.dumps({"fmpy_s": fmpy_s, "fmus_s": sum(times.values()),
                      "numba": "numba" in sys.modules}))
""")


def without_compiled_kernels(fmu: Path, dest: Path) -> Path:
    """A copy of ``fmu`` without its compiled kernels, declaring the digest of its content
    (:func:`fmus.fmu_bootstrap.content_digest`): a package copy of its own, no warning."""
    out = dest / fmu.name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        kept = [item for item in src.infolist()
                if not item.filename.removeprefix("resources/").startswith(KERNEL_FILES)]
        digest = hashlib.sha256()
        for item in sorted(kept, key=lambda i: i.filename):
            parts = item.filename.split("/")
            if (len(parts) > 2 and parts[0] == "resources" and parts[1] in SHIPPED_PACKAGES
                    and "__pycache__" not in parts and not item.filename.endswith(".pyc")
                    and not item.is_dir()):
                data = src.read(item)
                digest.update(f"{item.filename.removeprefix('resources/')}\0{len(data)}\0"
                              .encode())
                digest.update(data)
        for item in kept:
            data = src.read(item)
            if item.filename == f"resources/{DIGEST_FILE}":
                data = (digest.hexdigest() + "\n").encode()
            dst.writestr(item, data)
    return out


def start_once(paths: list[Path], cwd: str) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-I", "-c", _START, *map(str, paths)], cwd=cwd,
                          capture_output=True, text=True, timeout=600, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def _summary(label: str, runs: list[dict]) -> float:
    fmus = [r["fmus_s"] for r in runs]
    fmpy = [r["fmpy_s"] for r in runs]
    print(f"{label:12s} three FMUs {statistics.median(fmus):.3f} s "
          f"({min(fmus):.3f}-{max(fmus):.3f}), fmpy import {statistics.median(fmpy):.3f} s, "
          f"numba imported: {sorted({r['numba'] for r in runs})}")
    return statistics.median(fmus)


def main(runs: int) -> None:
    built = build_fmus()
    compiled = [built[n] for n in NAMES]
    with tempfile.TemporaryDirectory(prefix="msds_start_") as tmp:
        jit_dir = Path(tmp) / "numba_cache"
        jit_dir.mkdir()
        jit = [without_compiled_kernels(p, jit_dir) for p in compiled]
        first = start_once(jit, tmp)  # numba compiles and caches once
        print(f"numba cache: first start (compiles, unless an earlier run cached it): "
              f"{first['fmus_s']:.2f} s")
        results: dict[str, list[dict]] = {"compiled": [], "numba cache": []}
        for _ in range(runs):
            results["compiled"].append(start_once(compiled, tmp))
            results["numba cache"].append(start_once(jit, tmp))
    print(f"fresh-process start of {', '.join(NAMES)} (instantiate, initialise, one step); "
          f"medians of {runs} alternating runs:")
    fast = _summary("compiled", results["compiled"])
    slow = _summary("numba cache", results["numba cache"])
    print(f"ratio numba cache / compiled: {slow / fast:.1f}x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
