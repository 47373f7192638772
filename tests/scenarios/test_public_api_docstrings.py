"""The public API (``scenarios.__all__``) is documented for the API reference: numpydoc
sections, every parameter described and type-hinted."""

from __future__ import annotations

import inspect
import re

import pytest

import scenarios

NAMES = list(scenarios.__all__)


def _sections(doc: str) -> dict[str, str]:
    """numpydoc section title -> its text."""
    parts = re.split(r"^(\w[\w ]*)\n-{3,}\n", doc, flags=re.MULTILINE)
    return {parts[k]: parts[k + 1] for k in range(1, len(parts) - 1, 2)}


def _described(section: str) -> set[str]:
    """The names a Parameters/Attributes section describes (``a, b : type`` lines)."""
    names = set()
    for line in section.splitlines():
        if line and not line.startswith(" ") and " : " in f"{line} ":
            names |= {n.strip() for n in line.split(" :")[0].split(",")}
    return names


def test_the_api_is_the_issues_list():
    assert {"load_scenario", "run", "sweep", "sensitivity", "export_ssp",
            "build_fmus"} <= set(NAMES)
    assert NAMES == sorted(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_every_public_name_has_numpydoc_sections_and_type_hints(name):
    obj = getattr(scenarios, name)
    doc = inspect.getdoc(obj) or ""
    sections = _sections(doc)
    assert doc.split("\n", 1)[0].strip() != ""
    if inspect.isclass(obj):
        fields = [p for p in inspect.signature(obj).parameters if p != "self"]
        listed = _described(sections.get("Parameters", "") + sections.get("Attributes", ""))
        assert set(fields) <= listed, f"{name}: undocumented {set(fields) - listed}"
        return
    signature = inspect.signature(obj)
    assert {"Parameters", "Returns"} <= set(sections), f"{name}: sections {set(sections)}"
    assert set(signature.parameters) <= _described(sections["Parameters"]), name
    assert signature.return_annotation is not inspect.Signature.empty, name
    for parameter in signature.parameters.values():
        assert parameter.annotation is not inspect.Parameter.empty, (name, parameter.name)
    assert sections["Returns"].strip() != ""
