"""Griffe extension for the docs build: show bare doctest runs as code.

numpydoc "Examples" sections are rendered as code by griffe already; doctest runs elsewhere (a
module docstring, a "Notes" section) would otherwise be read as Markdown, where output such as
``[[0, 1], [2]]`` looks like a reference link and fails ``mkdocs build --strict``. This
extension wraps each such run (a ``>>>`` line up to the next blank line) in a ``pycon`` fence.
It changes only what the docs show, never the source.
"""

from __future__ import annotations

from typing import Any

import griffe

__all__ = ["DoctestFences", "fence_doctests"]

_EXAMPLE_SECTIONS = {"example", "examples"}


def fence_doctests(text: str) -> str:
    """Wrap doctest runs outside numpydoc Examples sections in fenced ``pycon`` blocks."""
    lines = text.splitlines()
    out: list[str] = []
    section = ""
    in_fence = False
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if stripped.startswith("```"):
            in_fence = not in_fence
        elif not in_fence and stripped and nxt and set(nxt) == {"-"} and len(nxt) >= 3:
            section = stripped.lower()
        if not in_fence and stripped.startswith(">>>") and section not in _EXAMPLE_SECTIONS:
            indent = line[: len(line) - len(line.lstrip())]
            out.append(f"{indent}```pycon")
            while i < len(lines) and lines[i].strip():
                out.append(lines[i])
                i += 1
            out.append(f"{indent}```")
            continue
        out.append(line)
        i += 1
    return "\n".join(out)


class DoctestFences(griffe.Extension):
    """Apply :func:`fence_doctests` to every docstring griffe loads."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None and ">>>" in obj.docstring.value:
            obj.docstring.value = fence_doctests(obj.docstring.value)
