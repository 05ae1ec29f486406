"""``strive bench prompt``: the entry and the synthesised mid-episode graphs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from strive.bench import prompt as bench
from strive.prompt import user_message


def test_quick_entry_on_the_shared_houses(procthor_dir: Path) -> None:
    entry = bench.run(quick=True)
    assert entry["source"] == "shared ProcTHOR houses"
    assert entry["graphs"] >= 3
    for key in ("median_ms", "p95_ms", "reference_median_ms", "bytes_per_decision"):
        assert entry[key] > 0
    assert 0.0 < entry["ratio"] < 1.0  # listing objects once is smaller
    assert entry["ratio"] == pytest.approx(
        entry["bytes_per_decision"] / entry["nested_bytes_per_decision"]
    )
    json.dumps(entry)


def test_synthetic_fallback_without_shared_data(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("STRIVE_SHARED", "/nonexistent/strive-shared")
    graphs, source = bench.synthesise_graphs(3, rng=np.random.default_rng(0))
    assert source == "synthetic"
    assert graphs


def test_synthesised_graphs_are_mid_episode(procthor_dir: Path) -> None:
    graphs, _ = bench.synthesise_graphs(6, rng=np.random.default_rng(0))
    for graph, ctx, dist in graphs:
        states = {r.explored for r in graph.rooms}
        assert states == {True, False}
        assert ctx.current_room_id is not None
        assert graph.room(ctx.current_room_id).explored
        assert set(dist) == {r.id for r in graph.rooms}
        body = json.loads(user_message(graph, ctx, room_distances=dist).splitlines()[-1])
        assert len(body["objects"]) == len(graph.objects)
