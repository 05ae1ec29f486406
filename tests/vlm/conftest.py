"""Fixtures for the VLM tests: fake servers of both wire formats and a scene graph."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fake_servers import FakeServer, serve

ROOM_REPLY = '{"steps": "think", "final_answer": 1, "reason": "bedroom things"}'
SECRET = "sk-test-SECRET-0123456789abcdef"


@pytest.fixture(params=["openai", "gemini"])
def wire(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture
def server(wire: str) -> Iterator[FakeServer]:
    with serve(wire, default_text=ROOM_REPLY) as s:  # type: ignore[arg-type]
        yield s


sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "prompt"))

from prompt_scenes import DISTANCES, make_context, make_graph  # noqa: E402, F401
