"""Fixtures of the prompt tests."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from prompt_scenes import make_context, make_graph

from strive.core import SceneGraph
from strive.prompt import PromptContext


@pytest.fixture
def graph() -> SceneGraph:
    return make_graph()


@pytest.fixture
def context() -> PromptContext:
    return make_context()
