"""Serialisation of the scene graph into the paper's prompt JSON and user message."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from prompt_scenes import DISTANCES, INJECTION

from strive.core import InputError, ObjectNode, SceneGraph
from strive.prompt import (
    PromptContext,
    early_stop_request,
    nested_scene_json,
    next_room_request,
    scene_json,
    user_message,
    viewpoint_request,
)

GOLDEN = Path(__file__).resolve().parent / "golden"
REGEN = os.environ.get("STRIVE_REGEN_GOLDEN") == "1"


def _golden(name: str, text: str) -> None:
    path = GOLDEN / name
    if REGEN:
        path.write_text(text, encoding="utf-8")
    assert text == path.read_text(encoding="utf-8"), f"{name} changed (see golden/README.md)"


def test_user_message_matches_golden(graph: SceneGraph, context: PromptContext) -> None:
    _golden("next_room_user.txt", user_message(graph, context, room_distances=DISTANCES) + "\n")


def test_early_stop_and_viewpoint_messages_match_golden(
    graph: SceneGraph, context: PromptContext
) -> None:
    req = early_stop_request(graph, context, room_id=1, room_distances=DISTANCES)
    _golden("early_stop_user.txt", req.user + "\n")
    req = viewpoint_request(graph, context, candidate_viewpoints=[3, 2], room_distances=DISTANCES)
    _golden("viewpoint_user.txt", req.user + "\n")


def test_message_lines_follow_the_appendix(graph: SceneGraph, context: PromptContext) -> None:
    lines = user_message(graph, context, room_distances=DISTANCES).splitlines()
    assert lines[0] == "Find the bed."
    assert lines[1] == "The robot is now at Viewpoint 1 with position [2.0,0.0,0.0] in Room 0."
    # (0.1, 0, 0) is within 0.5 m of the origin and dropped
    assert lines[2] == (
        "The robot history trajectory is Position [0.0,0.0,0.0] -> Position [1.0,0.0,0.0] "
        "-> Position [2.0,0.0,0.0]."
    )
    assert list(json.loads(lines[3])) == ["objects", "viewpoints", "rooms"]


def test_state_line_without_viewpoint_or_room(graph: SceneGraph) -> None:
    ctx = PromptContext(target="tv_monitor", position=(1.0, 2.0, 0.0))
    lines = user_message(graph, ctx, room_distances={}).splitlines()
    assert lines[:2] == [
        "Find the tv_monitor.",
        "The robot is now at position [1.0,2.0,0.0] outside any known room.",
    ]
    assert lines[2].startswith("{")  # no trajectory line when there is none


def test_scene_json_fields(graph: SceneGraph) -> None:
    data = scene_json(graph, room_distances=DISTANCES)
    assert data["objects"][1] == {
        "object_idx": 1,
        "position": [1.0, 0.9, 0.9],
        "class": "stove burner",
        "confidence": 0.61,
        "size": [0.2, 0.2, 0.05],
    }
    assert data["objects"][6]["rejected"] is True
    assert data["viewpoints"][1] == {
        "viewpoint_idx": 1,
        "position": [2.0, 0.0, 0.0],
        "state": 1,
        "neighbors": [0, 2, 3],
        "has_frontier": False,
        "objects": [1, 2, 5, 6],
    }
    # no empty fields: viewpoint 3 sees nothing; -0.004 rounds to 0.0, not -0.0
    assert "objects" not in data["viewpoints"][3]
    assert data["viewpoints"][4]["position"] == [6.0, 0.0, 0.0]
    assert data["rooms"] == [
        {"room_idx": 0, "state": 1, "distance": 0.0, "viewpoints": [0, 1]},
        {"room_idx": 1, "state": 0, "distance": 2.22, "viewpoints": [2, 4]},
        {"room_idx": 2, "state": 0, "distance": 3.33, "viewpoints": [3]},
    ]


def test_unknown_or_infinite_distance_is_left_out(graph: SceneGraph) -> None:
    rooms = scene_json(graph, room_distances={1: float("inf")})["rooms"]
    assert all("distance" not in r for r in rooms)


def test_bad_distances_are_rejected(graph: SceneGraph) -> None:
    with pytest.raises(InputError, match=r"room_distances\[1\] must be >= 0"):
        scene_json(graph, room_distances={1: -1.0})
    with pytest.raises(InputError, match="room_distances must be a mapping"):
        scene_json(graph, room_distances=[1.0])  # type: ignore[arg-type]


def test_empty_graph_gives_empty_json() -> None:
    assert scene_json(SceneGraph(), room_distances={}) == {}


def test_deterministic(graph: SceneGraph, context: PromptContext) -> None:
    a = user_message(graph, context, room_distances=DISTANCES)
    b = user_message(SceneGraph.from_dict(graph.to_dict()), context, room_distances=dict(DISTANCES))
    assert a == b


def test_injected_label_stays_data(graph: SceneGraph, context: PromptContext) -> None:
    text = user_message(graph, context, room_distances=DISTANCES)
    body = text.splitlines()[-1]
    data = json.loads(body)  # the JSON still parses as one object
    assert data["objects"][5]["class"] == INJECTION
    assert [o["object_idx"] for o in data["objects"]] == list(range(7))
    assert len(text.splitlines()) == 4  # the label added no line
    # and round-trips: re-serialising the parsed JSON gives the same bytes
    assert json.dumps(data, separators=(",", ":")) == body


@given(st.text(min_size=1, max_size=40))
def test_any_label_round_trips(label: str) -> None:
    g = SceneGraph(objects=(ObjectNode(id=0, label=label, confidence=0.5, position=(0, 0, 0)),))
    ctx = PromptContext(target="bed", position=(0.0, 0.0, 0.0))
    text = user_message(g, ctx, room_distances={})
    lines = text.split("\n")
    assert len(lines) == 3
    assert json.loads(lines[-1])["objects"][0]["class"] == label


def test_nested_variant_repeats_objects(graph: SceneGraph) -> None:
    flat = scene_json(graph, room_distances=DISTANCES)
    nested = nested_scene_json(graph, room_distances=DISTANCES)
    vp1 = nested["viewpoints"][1]["objects"]
    assert [o["object_idx"] for o in vp1] == [1, 2, 5, 6]
    assert vp1[0] == flat["objects"][1]
    assert "objects" not in nested  # every object is seen by some viewpoint
    assert nested["rooms"] == flat["rooms"]
    assert len(json.dumps(nested)) > len(json.dumps(flat))


def test_next_room_request_schema_lists_partial_rooms(
    graph: SceneGraph, context: PromptContext
) -> None:
    req = next_room_request(graph, context, room_distances=DISTANCES)
    assert req.purpose == "next_room"
    assert req.json_schema is not None
    assert req.json_schema["properties"]["final_answer"]["enum"] == [1, 2]
    assert req.system.startswith("You are a wheeled mobile robot")
    assert "**Note:** The chosen room must be partially explored." in req.system


def test_inputs_not_mutated(graph: SceneGraph, context: PromptContext) -> None:
    before = graph.to_dict()
    dist = dict(DISTANCES)
    user_message(graph, context, room_distances=dist)
    assert graph.to_dict() == before
    assert dist == DISTANCES


def test_non_numeric_distance(graph: SceneGraph) -> None:
    with pytest.raises(InputError, match=r"room_distances\[1\] must be a number of metres"):
        scene_json(graph, room_distances={1: "far"})  # type: ignore[dict-item]
