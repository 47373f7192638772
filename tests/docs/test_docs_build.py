"""The documentation site builds with ``mkdocs build --strict`` and no warning.

A broken link, a link to a missing anchor, a page missing from the navigation, a docstring
mkdocstrings cannot read or a record field without a unit stops the build (``mkdocs.yml``
sets every link check to warn; ``--strict`` makes a warning an error). The build runs in a
subprocess from the repository root into a temporary folder (about 10 s).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.docs.conftest import ROOT


def test_the_site_builds_strictly_without_warnings(tmp_path: Path):
    pytest.importorskip("mkdocs", reason="the docs extra is not installed (pip install -e .[docs])")
    pytest.importorskip("mkdocstrings", reason="the docs extra is not installed")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(tmp_path / "site")], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=600)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    warnings = [line for line in output.splitlines() if "WARNING" in line]
    assert warnings == []
    pages = list((tmp_path / "site").rglob("*.html"))
    assert (tmp_path / "site" / "reference" / "scenario-keys.html").is_file()
    assert len(pages) >= 20
