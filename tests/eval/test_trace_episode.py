"""scripts/trace_episode.py reruns one episode of an eval folder exactly and prints its decisions."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType

import pytest

from _script_loader import load_script
from strive.eval import EvalConfig, HouseSource, run_evaluation
from strive.vlm import make_vlm


def _script() -> ModuleType:
    return load_script("trace_episode")


@pytest.mark.slow
def test_the_rerun_matches_the_stored_record_and_a_changed_record_is_caught(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    source = HouseSource(procedural_houses=2, procedural_rooms=(4, 5))
    cfg = EvalConfig(
        episodes=1,
        policies=("strive",),
        ablate=("room_selection",),
        detector="realistic",
        seed=3,
        max_steps=80,
        vlm_factory=make_vlm,
    )
    run_evaluation(source, cfg, tmp_path)
    for policy in ("strive", "strive-no_room_selection"):
        assert _script().main([str(tmp_path), "0", "--policy", policy]) == 0
        out = capsys.readouterr().out
        assert f"episode 0 ({policy}): target " in out
        assert "(matches the stored record)" in out
        assert "ground truth, for analysis only" in out
    records = tmp_path / "episodes.jsonl"
    rows = [json.loads(x) for x in records.read_text().splitlines() if x.strip()]
    for r in rows:
        r["steps"] += 1
    records.write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert _script().main([str(tmp_path), "0"]) == 1
    assert "DIFFERS from the stored record" in capsys.readouterr().out
    assert _script().main([str(tmp_path), "5"]) == 2  # no such episode
