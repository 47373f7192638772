"""Cost of checking an FMU's package copy against what the FMU ships, per start.

Run from the repository root::

    python benchmarks/bench_cache_verify.py [RUNS]

Builds the FMUs if needed (``build/fmus``) and extracts each of the three unit FMUs.
Then, ``RUNS`` times (default 200) per FMU, with its copy already in a private cache:

* **declared digest** (the lookup before issue 22): read ``msds_packages.sha256``, find
  the copy of that name, stamp it;
* **content checked** (:func:`fmus.fmu_bootstrap.stable_packages` now): list the shipped
  files, hash them (:func:`fmus.fmu_bootstrap.content_digest`), compare with the
  declared digest, find the copy of the content's name, check its files' sizes, stamp
  it.

Prints the median and the range (ms) of each, per FMU, and the bytes hashed.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fmpy import extract  # noqa: E402

import fmus.fmu_bootstrap as bootstrap  # noqa: E402
from fmus.build import build_fmus  # noqa: E402

NAMES = ("DualRotor", "AMB", "Controller")


def declared_lookup(resources: str) -> str:
    """The lookup before issue 22: the copy named as the declared digest, unchecked."""
    with open(os.path.join(resources, bootstrap.DIGEST_FILE), encoding="ascii") as fh:
        digest = fh.read().strip()
    for root in bootstrap.cache_roots():
        target = os.path.join(root, digest)
        if os.path.isfile(os.path.join(target, bootstrap.DIGEST_FILE)):
            bootstrap.mark_used(target)
            return target
    return resources


def _times_ms(call, resources: str, runs: int) -> list[float]:
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        call(resources)
        times.append((time.perf_counter() - started) * 1e3)
    return times


def main(runs: int) -> None:
    built = build_fmus()
    with tempfile.TemporaryDirectory(prefix="msds_verify_") as tmp:
        os.environ["MSDS_FMU_CACHE"] = os.path.join(tmp, "cache")
        print(f"per FMU start, its package copy present; medians of {runs} calls (ms):")
        for name in NAMES:
            resources = os.path.join(str(extract(str(built[name]), os.path.join(tmp, name))),
                                     "resources")
            copy = bootstrap.stable_packages(resources)  # made once
            if copy == resources:
                raise SystemExit(f"{name}: no package copy made in {tmp}")
            size = sum(os.path.getsize(p) for _, p in bootstrap.shipped_files(resources))
            old = _times_ms(declared_lookup, resources, runs)
            new = _times_ms(bootstrap.stable_packages, resources, runs)
            print(f"{name:10s} {size / 1e3:7.0f} kB hashed: declared digest "
                  f"{statistics.median(old):6.3f} ({min(old):.3f}-{max(old):.3f}), "
                  f"content checked {statistics.median(new):6.3f} "
                  f"({min(new):.3f}-{max(new):.3f})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
