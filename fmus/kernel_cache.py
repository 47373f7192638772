"""Compile the FMUs' kernels once, at build time, into the cache every later process uses.

numba compiles a kernel at its first call and, with ``cache=True``, keeps the machine
code next to the module. An FMU's modules live in a stable copy per content
(:func:`fmus.fmu_bootstrap.stable_packages`), so one compilation serves every later
instantiation; :func:`warm_kernel_caches` does it right after the build, in a fresh
process that loads the FMUs as a host does (fmpy, the project not importable), running
each unit a few steps in every variant whose kernels differ (the AMB with both force
laws, the rotor with both couplings). A first instantiation then takes well under a
second instead of the seconds of compiling.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

__all__ = ["VARIANTS", "warm_kernel_caches"]

#: Start values per FMU run by the warm-up (every combination that compiles other kernels).
VARIANTS: dict[str, tuple[dict[str, object], ...]] = {
    "DualRotor": ({"amb_coupling": "jacobian", "omega_inner": 200.0, "omega_outer": 240.0,
                   "load_force": 10.0, "i_limit": 3.0, "x_sampled_x_amb1": 1e-6},
                  {"amb_coupling": "force", "omega_inner": 200.0, "omega_outer": 240.0}),
    "AMB": ({"model": "nmcm", "x": 1e-5, "i_x": 0.5}, {"model": "linear", "x": 1e-5}),
    "Controller": ({"x_amb1": 1e-5},),
}

_SCRIPT = textwrap.dedent("""
    import json, sys
    from fmpy import simulate_fmu
    for path, variants in json.loads(sys.argv[1]):
        for start in variants:
            simulate_fmu(path, stop_time=3e-4, output_interval=1e-4, start_values=start)
""")


def warm_kernel_caches(paths: dict[str, Path], timeout_s: float = 600.0) -> float:
    """Run every FMU of ``paths`` (model identifier -> .fmu) in a fresh process.

    Returns the wall time (s). Raises ``RuntimeError`` with the process's last output
    if it fails.
    """
    import json

    runs = [(str(path), list(VARIANTS.get(name, ({},)))) for name, path in paths.items()]
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="msds_warm_") as cwd:
        done = subprocess.run([sys.executable, "-c", _SCRIPT, json.dumps(runs)], cwd=cwd,
                              env=env, capture_output=True, text=True, timeout=timeout_s,
                              check=False)
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-5:]
        raise RuntimeError("compiling the FMUs' kernels failed: " + " | ".join(tail))
    return time.perf_counter() - started
