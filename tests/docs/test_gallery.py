"""The gallery shows every figure ``msds run`` and ``msds paper`` can write.

The figure names are read from the code that draws them (parsed, nothing is run):
every ``"<name>.png"`` string and every f-string ending in ``.png`` in the modules below
(its field one of the AMB models ``msds paper`` runs, as in ``runup_{model}.png``), and
each ``_waterfall(out / "<name>", ...)`` of ``msds paper`` (``<name>.png`` and
``<name>_components.png``). A name missing from ``docs/gallery.md`` fails, so a new
figure cannot go unshown; ``docs/gallery/make_gallery.py`` draws the gallery's files.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from tests.docs.conftest import ROOT

#: The modules whose figures msds run (with --realtime) and msds paper write.
FIGURE_MODULES = ("scenarios/analysis/run_figures.py", "scenarios/analysis/realtime_figure.py",
                  "scenarios/studies/paper_results.py")
GALLERY = ROOT / "docs" / "gallery.md"
#: Largest figure file kept in the repository (bytes).
MAX_FIGURE_BYTES = 300 * 1024


def _figure_names(path: Path) -> tuple[set[str], set[str]]:
    """(exact names, glob patterns of f-strings) of the PNG files a module writes."""
    names, patterns = set(), set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and re.fullmatch(
                r"[A-Za-z0-9][\w.-]*\.png", node.value):
            names.add(node.value)
        elif isinstance(node, ast.JoinedStr):
            text = "".join(v.value if isinstance(v, ast.Constant) else "*" for v in node.values)
            if text.endswith(".png") and not text.startswith(("*", "_")):
                patterns.add(text)
        elif (isinstance(node, ast.Call) and getattr(node.func, "id", "") == "_waterfall"
              and isinstance(node.args[0], ast.BinOp)
              and isinstance(node.args[0].right, ast.Constant)):
            stem = node.args[0].right.value
            names |= {f"{stem}.png", f"{stem}_components.png"}
    return names, patterns


def _gallery_images() -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", GALLERY.read_text(encoding="utf-8"))


def test_the_gallery_shows_every_figure_of_msds_run_and_paper():
    names, patterns = set(), set()
    for module in FIGURE_MODULES:
        found = _figure_names(ROOT / module)
        names |= found[0]
        patterns |= found[1]
    # the scan itself: the figures known today are found
    assert {"orbits.png", "realtime_latency.png", "fig15_stable_area.png",
            "fig13_load_waterfall_components.png"} <= names
    assert "runup_*.png" in patterns
    from scenarios.studies.paper import MODELS

    names |= {pattern.replace("*", model) for pattern in patterns for model in MODELS}
    shown = {Path(image).name for image in _gallery_images()}
    assert names - shown == set()


def test_every_gallery_image_exists_and_is_small():
    images = _gallery_images()
    assert len(images) >= 20
    paths = {image: GALLERY.parent / image for image in images}
    assert [image for image, path in paths.items() if not path.is_file()] == []
    assert [(image, path.stat().st_size) for image, path in paths.items()
            if path.stat().st_size >= MAX_FIGURE_BYTES] == []
