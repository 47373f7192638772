"""Griffe extension: the reST markup of the project's docstrings as Markdown.

The docstrings are numpydoc, written with reST roles (``:class:`~a.b.C```), double
backticks, ``.. math::`` directives and ``::`` literal blocks. mkdocstrings renders
docstrings as Markdown, so before they are parsed each role becomes a code span (the
last name only with ``~``), double backticks single ones, a ``.. math::`` line goes (its
indented formula stays, shown as code) and a paragraph's closing ``::`` becomes ``:``
(the indented block after it is a code block in Markdown too).
"""

from __future__ import annotations

import re
from typing import Any

import griffe

__all__ = ["ReSTMarkup", "markdown_of"]

_ROLE = re.compile(r":(?:py:)?[a-z]+:`(~?)([^`]+)`")


def markdown_of(text: str) -> str:
    """A reST docstring's markup as Markdown (see the module docstring)."""
    text = _ROLE.sub(lambda m: f"`{m[2].rsplit('.', 1)[-1] if m[1] else m[2]}`", text)
    text = text.replace("``", "`")
    text = re.sub(r"^[ \t]*\.\. math::[ \t]*\n", "", text, flags=re.MULTILINE)
    return re.sub(r"(?<=\S)::[ \t]*$", ":", text, flags=re.MULTILINE)


class ReSTMarkup(griffe.Extension):
    """Rewrite every object's docstring with :func:`markdown_of` when it is loaded."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown_of(obj.docstring.value)
