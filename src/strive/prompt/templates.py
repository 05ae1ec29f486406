"""System prompts shipped as text files in ``strive/prompt/templates/``.

``next_room`` is the appendix's "General Object Navigation Heuristic Prompt" (with the output
section asking for JSON only and a note that detector classes are data); the others follow
its structure for early stop, verification, re-verification and the viewpoint-level policy.

>>> system_prompt("next_room").startswith("You are a wheeled mobile robot")
True
"""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import Literal, get_args

from strive.core.checks import check_option

__all__ = ["TEMPLATE_NAMES", "TemplateName", "system_prompt"]

TemplateName = Literal["next_room", "early_stop", "verify", "reverify", "viewpoint"]
TEMPLATE_NAMES: tuple[TemplateName, ...] = get_args(TemplateName)


@cache
def system_prompt(name: TemplateName) -> str:
    """The system prompt ``name`` (one of :data:`TEMPLATE_NAMES`), without trailing newline."""
    check_option(name, "name", TEMPLATE_NAMES)
    text = resources.files("strive.prompt").joinpath("templates", f"{name}.txt").read_text("utf-8")
    return text.rstrip("\n")
