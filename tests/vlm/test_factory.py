"""make_vlm: the CLI's factory."""

from __future__ import annotations

import pytest

from strive.core import ConfigurationError, InputError
from strive.vlm import GeminiVLM, OfflineReasoner, OpenAICompatibleVLM, make_vlm


def test_offline() -> None:
    assert isinstance(make_vlm("offline"), OfflineReasoner)


def test_clients(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", "k-openai-123")
    monkeypatch.setenv("GEMINI_API_KEY", "k-gemini-123")
    o = make_vlm("openai", model="my-model", base_url="http://127.0.0.1:9/v1")
    assert isinstance(o, OpenAICompatibleVLM)
    assert (o.model, o.base_url) == ("my-model", "http://127.0.0.1:9/v1")
    g = make_vlm("gemini")
    assert isinstance(g, GeminiVLM)
    assert g.model == "gemini-2.0-flash"
    assert "k-gemini-123" not in repr(g)


def test_unknown_name() -> None:
    with pytest.raises(InputError, match="name must be one of 'offline', 'openai', 'gemini'"):
        make_vlm("claude")  # type: ignore[arg-type]


def test_missing_key(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    with pytest.raises(ConfigurationError, match="OPENAI_API_KEY"):
        make_vlm("openai")


def test_reasoner_options_reach_the_offline_reasoner() -> None:
    r = make_vlm("offline", reasoner_options={"room_cost_m": 1.5, "evidence": "confidence"})
    assert isinstance(r, OfflineReasoner)
    assert (r.room_cost_m, r.evidence) == (1.5, "confidence")
    default = make_vlm("offline", reasoner_options={})
    assert isinstance(default, OfflineReasoner)
    assert (default.room_cost_m, default.evidence) == (3.0, "labels")


def test_reasoner_options_are_for_the_offline_reasoner_only(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("OPENAI_API_KEY", "k-openai-123")
    with pytest.raises(ConfigurationError, match="reasoner_options: only the offline reasoner"):
        make_vlm("openai", reasoner_options={"room_cost_m": 1.0})
