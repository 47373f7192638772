"""Where ``msds build`` puts the FMUs it builds.

In a source checkout (the packages next to ``pyproject.toml``, an editable install
among them) the FMUs go into the checkout's git-ignored ``build/``, as the README's
commands say. An installed package (a wheel in site-packages) must not write into
site-packages, which may be read-only, is shared by every user of the environment and
is not removed by ``pip uninstall``: its FMUs go into the user's cache,
``$XDG_CACHE_HOME/msds-cosim/build/<version>`` (default ``~/.cache/...``), one folder per
installed version. ``MSDS_BUILD_DIR`` names another folder for either.
"""

from __future__ import annotations

import os
from pathlib import Path

from fmus.model_description import package_version

__all__ = ["build_root", "source_checkout"]

#: The folder holding the packages (the checkout's root in a source tree).
PACKAGES_PARENT = Path(__file__).resolve().parents[1]


def source_checkout() -> bool:
    """Whether the packages run from a source checkout (``pyproject.toml`` beside them)."""
    return (PACKAGES_PARENT / "pyproject.toml").is_file()


def build_root() -> Path:
    """The folder the built FMUs' folders (``fmus``, ``fmus-standalone``) live in.

    Returns
    -------
    Path
        ``$MSDS_BUILD_DIR`` if set; else ``<checkout>/build`` in a source checkout; else
        ``$XDG_CACHE_HOME/msds-cosim/build/<version>`` (``~/.cache`` when
        ``XDG_CACHE_HOME`` is unset).
    """
    if os.environ.get("MSDS_BUILD_DIR"):
        return Path(os.environ["MSDS_BUILD_DIR"]).expanduser().resolve()
    if source_checkout():
        return PACKAGES_PARENT / "build"
    cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(cache) / "msds-cosim" / "build" / package_version()
