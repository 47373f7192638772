"""Where built FMUs go: the checkout's ``build/``, or the user's cache for an installed package."""

from __future__ import annotations

from pathlib import Path

from fmus import build_location
from fmus.build import default_dest
from fmus.standalone.build import default_dest as standalone_dest

REPO = Path(__file__).resolve().parents[2]


def test_a_source_checkout_builds_into_its_build_folder(monkeypatch):
    monkeypatch.delenv("MSDS_BUILD_DIR", raising=False)
    assert build_location.source_checkout() is True
    assert default_dest() == REPO / "build" / "fmus"
    assert standalone_dest() == REPO / "build" / "fmus-standalone"


def test_an_installed_package_builds_into_the_users_cache_not_site_packages(
        monkeypatch, tmp_path):
    site = tmp_path / "site-packages"
    (site / "fmus").mkdir(parents=True)  # the packages, with no pyproject.toml beside them
    monkeypatch.setattr(build_location, "PACKAGES_PARENT", site)
    monkeypatch.delenv("MSDS_BUILD_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    root = build_location.build_root()
    assert build_location.source_checkout() is False
    assert root.parent == tmp_path / "cache" / "msds-cosim" / "build"
    assert site not in root.parents
    assert default_dest() == root / "fmus"


def test_msds_build_dir_overrides_both(monkeypatch, tmp_path):
    monkeypatch.setenv("MSDS_BUILD_DIR", str(tmp_path / "mine"))
    assert default_dest() == (tmp_path / "mine" / "fmus").resolve()
    assert standalone_dest() == (tmp_path / "mine" / "fmus-standalone").resolve()
