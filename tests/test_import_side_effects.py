"""Importing any module of the project changes nothing global (issue 23, item 3): not
matplotlib's backend, not the warning filters, not the logging configuration, not the
signal handlers, not the working folder."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("kernels", "rotor_fe", "amb_nmcm", "controller", "fmus", "scenarios")

_PROBE = """
import importlib, json, logging, os, signal, sys, warnings
import matplotlib
matplotlib.use("svg")  # a notebook's choice, as a user would make it
names = sys.argv[1:]
# the libraries' own import-time settings (numpy's and scipy's warning filters) are theirs
for library in ("numpy", "scipy", "scipy.linalg", "scipy.sparse", "scipy.special",
                "scipy.optimize", "scipy.signal", "scipy.interpolate", "numba", "control",
                "fmpy"):
    importlib.import_module(library)
def state():
    return {"backend": matplotlib.get_backend(), "filters": len(warnings.filters),
            "root_handlers": len(logging.getLogger().handlers),
            "root_level": logging.getLogger().level,
            "sigint": repr(signal.getsignal(signal.SIGINT)),
            "sigterm": repr(signal.getsignal(signal.SIGTERM)), "cwd": os.getcwd()}
before = state()
failed = []
for name in names:
    try:
        importlib.import_module(name)
    except ImportError as exc:  # an optional extra (NGSolve) is fine
        failed.append(f"{name}: {exc}")
print(json.dumps({"before": before, "after": state(), "failed": failed}))
"""


def _module_names() -> list[str]:
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if "fixtures" in parts or path.name.startswith("fmu_") and parts[0] == "fmus":
                continue  # the FMU scripts run inside an FMU, not as imports
            names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def test_importing_every_module_changes_nothing_global(tmp_path):
    names = _module_names()
    assert "scenarios.studies.physics_report" in names and len(names) > 100
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    done = subprocess.run([sys.executable, "-c", _PROBE, *names], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    found = json.loads(done.stdout.strip().splitlines()[-1])
    assert found["after"] == found["before"]
    assert found["before"]["backend"] == "svg"
    assert all("ngsolve" in line.lower() for line in found["failed"]), found["failed"]


def test_msds_version_names_the_installed_distribution(capsys):
    from importlib.metadata import version

    from scenarios.cli.main import main

    try:
        main(["--version"])
    except SystemExit as stop:
        assert stop.code == 0
    assert capsys.readouterr().out.strip() == f"msds {version('msds-cosim')}"
