"""scripts/audit_decisions.py scores an eval's VLM decisions against the ground truth."""

from __future__ import annotations

import json
from pathlib import Path
from types import ModuleType

import pytest

from _script_loader import load_script
from strive.eval import EvalConfig, HouseSource, run_evaluation
from strive.vlm import make_vlm


def _script() -> ModuleType:
    return load_script("audit_decisions")


def _room(informative: bool, chosen: bool, nearest: bool, same: bool) -> dict[str, object]:
    return {
        "kind": "next_room",
        "informative": informative,
        "chosen_holds": chosen,
        "nearest_holds": nearest,
        "chosen_is_nearest": same,
    }


def test_the_counts_follow_the_scored_decisions() -> None:
    episodes = [
        {
            "index": 0,
            "reproduced": True,
            "room_moves": 3,
            "room_moves_asked": 1,
            "decisions": [
                _room(True, True, False, False),
                _room(False, False, False, True),
                {"kind": "early_stop", "holds_target": True, "kept": False},
                {"kind": "verify", "true_target": True, "accepted": False},
            ],
        },
        {
            "index": 3,
            "reproduced": False,
            "room_moves": 2,
            "room_moves_asked": 2,
            "decisions": [
                _room(True, True, True, True),
                {"kind": "early_stop", "holds_target": False, "kept": True},
                {"kind": "verify", "true_target": True, "accepted": True},
                {"kind": "reverify", "true_target": False, "accepted": False},
            ],
        },
    ]
    s = _script().summarize(episodes)
    assert s["episodes"] == 2
    assert s["not_reproduced"] == [3]
    assert s["next_room"] == {
        "decisions": 3,
        "informative": 2,
        "chosen_holds_target": 2,
        "nearest_holds_target": 1,
        "chose_nearest": 1,
    }
    assert s["room_moves"] == {"moves": 5, "asked": 3, "per_episode_median": 2.5}
    assert s["early_stop"] == {
        "decisions": 2,
        "left_a_room_holding_target": 1,
        "kept_a_room_without_target": 1,
    }
    assert s["verification"] == {
        "reverify false rejected": 1,
        "verify true accepted": 1,
        "verify true rejected": 1,
    }


@pytest.mark.slow
def test_an_audit_reruns_the_stored_episodes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    source = HouseSource(procedural_houses=2, procedural_rooms=(4, 5))
    cfg = EvalConfig(
        episodes=2,
        policies=("strive",),
        detector="realistic",
        seed=3,
        max_steps=120,
        vlm_factory=make_vlm,
    )
    run_evaluation(source, cfg, tmp_path / "run")
    out = tmp_path / "audit.json"
    assert _script().main([str(tmp_path / "run"), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "(strive): 2 episodes audited" in text
    assert "NOT reproduced" not in text
    assert "next room: " in text
    assert "room moves: " in text
    data = json.loads(out.read_text())
    moves = data["summary"]["room_moves"]
    assert 0 <= moves["asked"] <= moves["moves"]
    assert data["summary"]["episodes"] == 2
    assert [e["index"] for e in data["episodes"]] == [0, 1]
    looks = sum(data["summary"]["verification"].values())
    assert looks == sum(e["record"]["verifications"] for e in data["episodes"])
    assert _script().main([str(tmp_path / "run"), "--policy", "viewpoint"]) == 2
