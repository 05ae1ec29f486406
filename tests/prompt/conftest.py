"""Fixtures of the prompt tests (the scene itself lives in ``prompt_scenes.py``)."""

from __future__ import annotations

import pytest
from prompt_scenes import make_context, make_graph

from strive.core import SceneGraph
from strive.prompt import PromptContext


@pytest.fixture
def graph() -> SceneGraph:
    return make_graph()


@pytest.fixture
def context() -> PromptContext:
    return make_context()
