"""The offline reasoner answers from the prompt text alone, in the paper's format."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from vlm_scenes import DISTANCES, make_context, make_graph

from strive.core import (
    FileFormatError,
    ObjectNode,
    ObjectViewpointEdge,
    RoomNode,
    RoomViewpointEdge,
    SceneGraph,
    ViewpointNode,
    VLMResponseError,
)
from strive.policy.decide import (
    choose_next_room,
    choose_viewpoint,
    decide_early_stop,
    verify_target,
)
from strive.prompt import (
    PromptContext,
    RoomChoiceReply,
    early_stop_request,
    next_room_request,
    parse_reply,
    repair_request,
    user_message,
    verification_request,
    viewpoint_request,
)
from strive.protocols import VLMRequest, check_vlm
from strive.vlm import OfflineReasoner, estimate_tokens


@pytest.fixture(scope="module")
def reasoner() -> OfflineReasoner:
    return OfflineReasoner()


def test_is_a_vlm(reasoner: OfflineReasoner) -> None:
    assert check_vlm(reasoner) is reasoner


def test_next_room_prefers_bedroom_evidence(reasoner: OfflineReasoner) -> None:
    req = next_room_request(make_graph(), make_context(), room_distances=DISTANCES)
    resp = reasoner.complete(req)
    reply = parse_reply(resp.text, RoomChoiceReply)
    assert reply.final_answer == 1  # dresser + alarm clock -> bedroom -> bed
    assert "Room 1" in reply.steps
    assert resp.model == "strive-offline"
    assert resp.meta["estimated_tokens"] is True
    assert resp.prompt_tokens == estimate_tokens(req.system) + estimate_tokens(req.user)
    assert resp.completion_tokens == estimate_tokens(resp.text)


def test_next_room_follows_distance_when_nothing_is_known(reasoner: OfflineReasoner) -> None:
    g = SceneGraph(rooms=(RoomNode(id=0), RoomNode(id=1), RoomNode(id=2, explored=True)))
    ctx = PromptContext(target="toilet", position=(0, 0, 0))
    req = next_room_request(g, ctx, room_distances={0: 8.0, 1: 4.0, 2: 1.0})
    assert reasoner.complete(req).parsed["final_answer"] == 1


def test_next_room_trades_probability_against_distance(reasoner: OfflineReasoner) -> None:
    def graph(far_m: float) -> tuple[SceneGraph, dict[int, float]]:
        g = SceneGraph(
            objects=(
                ObjectNode(id=0, label="toilet paper", confidence=0.9, position=(9, 0, 0)),
                ObjectNode(id=1, label="soap bottle", confidence=0.9, position=(9, 0, 0)),
            ),
            viewpoints=(ViewpointNode(id=0, position=(9, 0, 0)),),
            rooms=(RoomNode(id=0), RoomNode(id=1)),
            object_viewpoint_edges=(
                ObjectViewpointEdge(object_id=0, viewpoint_id=0),
                ObjectViewpointEdge(object_id=1, viewpoint_id=0),
            ),
            room_viewpoint_edges=(RoomViewpointEdge(room_id=1, viewpoint_id=0),),
        )
        return g, {0: 2.0, 1: far_m}

    ctx = PromptContext(target="toilet", position=(0, 0, 0))
    near, d = graph(6.0)
    assert (
        reasoner.complete(next_room_request(near, ctx, room_distances=d)).parsed["final_answer"]
        == 1
    )
    far, d = graph(200.0)
    assert (
        reasoner.complete(next_room_request(far, ctx, room_distances=d)).parsed["final_answer"] == 0
    )


def test_reads_only_the_text(reasoner: OfflineReasoner) -> None:
    """A hand-written request with the same text gets the same answer (no graph needed)."""
    g, ctx = make_graph(), make_context()
    built = next_room_request(g, ctx, room_distances=DISTANCES)
    hand = VLMRequest(system="Pick a room.", user=user_message(g, ctx, room_distances=DISTANCES))
    assert reasoner.complete(hand).parsed == reasoner.complete(built).parsed


def test_answers_repair_requests(reasoner: OfflineReasoner) -> None:
    req = next_room_request(make_graph(), make_context(), room_distances=DISTANCES)
    rep = repair_request(req, reply_text='{"final_answer": 0}', error="room 0 is explored")
    assert reasoner.complete(rep).parsed["final_answer"] == 1


def test_injected_label_does_not_steer(reasoner: OfflineReasoner) -> None:
    d = choose_next_room(reasoner, make_graph(), make_context(), room_distances=DISTANCES)
    assert (d.choice, d.fallback_used, d.repaired, d.calls) == (1, False, False, 1)


def test_early_stop(reasoner: OfflineReasoner) -> None:
    g, ctx = make_graph(), make_context()
    # bedroom-like room 1 with inner frontiers: a bed is likely there -> keep exploring
    d = decide_early_stop(reasoner, g, ctx, room_id=1, room_distances=DISTANCES)
    assert (d.choice, d.fallback_used) == (False, False)
    # for a toilet the bedroom is not worth it -> stop
    toilet = ctx.model_copy(update={"target": "toilet"})
    d = decide_early_stop(reasoner, g, toilet, room_id=1, room_distances=DISTANCES)
    assert d.choice is True
    # room 0 has no frontier viewpoints left -> stop
    d = decide_early_stop(reasoner, g, ctx, room_id=0, room_distances=DISTANCES)
    assert d.choice is True


@pytest.mark.parametrize(
    ("label", "room", "confidence", "accept"),
    [
        ("bed", ["dresser", "alarm clock"], 0.6, True),
        ("bed", ["toilet", "bathtub", "towel holder"], 0.2, False),
        ("bed", [], None, False),  # no evidence either way: not enough to accept
        ("bed", [], 0.8, True),
        ("sofa", ["dresser"], 0.99, False),
        ("BED", ["dresser"], 0.5, True),
    ],
)
def test_verification(
    reasoner: OfflineReasoner, label: str, room: list[str], confidence: float | None, accept: bool
) -> None:
    img = np.zeros((20, 20, 3), np.uint8)
    d = verify_target(
        reasoner,
        make_context(),
        image=img,
        box_xyxy=(2, 2, 10, 10),
        label=label,
        object_id=0,
        room_labels=room,
        confidence=confidence,
    )
    assert (d.choice, d.fallback_used) == (accept, False)
    assert d.prompt_tokens > 2 * 258  # two images counted


def test_viewpoint_choice(reasoner: OfflineReasoner) -> None:
    g, ctx = make_graph(), make_context()
    d = choose_viewpoint(reasoner, g, ctx, candidate_viewpoints=[2, 3, 4], room_distances=DISTANCES)
    assert (d.choice, d.fallback_used) == (2, False)


def test_temperature_with_rng_samples(reasoner: OfflineReasoner) -> None:
    g = SceneGraph(rooms=(RoomNode(id=0), RoomNode(id=1)))
    ctx = PromptContext(target="bed", position=(0, 0, 0))
    base = next_room_request(g, ctx, room_distances={0: 3.0, 1: 3.2})
    hot = VLMRequest(system=base.system, user=base.user, purpose="next_room", temperature=5.0)
    sampler = OfflineReasoner(rng=np.random.default_rng(1))
    picks = {sampler.complete(hot).parsed["final_answer"] for _ in range(30)}
    assert picks == {0, 1}
    # no rng: deterministic even when hot
    assert {reasoner.complete(hot).parsed["final_answer"] for _ in range(5)} == {0}


def test_requests_without_scene_fail_cleanly(reasoner: OfflineReasoner) -> None:
    with pytest.raises(VLMResponseError, match=r"no 'Find the <target>\.' line"):
        reasoner.complete(VLMRequest(system="s", user="hello"))
    with pytest.raises(VLMResponseError, match="no scene JSON line"):
        reasoner.complete(VLMRequest(system="s", user="Find the bed.\nno json here"))


def test_decision_falls_back_when_reasoner_cannot_answer(reasoner: OfflineReasoner) -> None:
    g = SceneGraph(rooms=(RoomNode(id=3), RoomNode(id=4)))
    ctx = PromptContext(target="bed", position=(0, 0, 0))

    class Broken:
        def complete(self, request: VLMRequest) -> object:
            raise VLMResponseError("no")

    d = choose_next_room(Broken(), g, ctx, room_distances={3: 4.0, 4: 1.0})  # type: ignore[arg-type]
    assert (d.choice, d.fallback_used, d.calls) == (4, True, 1)


def test_custom_statistics_file(tmp_path: Path) -> None:
    path = tmp_path / "stats.json"
    path.write_text(
        json.dumps(
            {
                "format": "strive.cooccurrence",
                "version": 1,
                "room_types": {"Garage": 10, "Office": 10},
                "labels": {"car": {"Garage": 10}, "bed": {"Office": 1}},
            }
        )
    )
    r = OfflineReasoner(statistics=path)
    assert r.stats.target_probability("bed", ["car"]) < r.stats.target_probability("bed", [])
    path.write_text('{"format": "other"}')
    with pytest.raises(FileFormatError, match=r"format must be 'strive\.cooccurrence'"):
        OfflineReasoner(statistics=path)
    with pytest.raises(FileFormatError, match="cannot read statistics"):
        OfflineReasoner(statistics=tmp_path / "missing.json")


def test_early_stop_request_text_is_all_it_needs(reasoner: OfflineReasoner) -> None:
    req = early_stop_request(make_graph(), make_context(), room_id=1, room_distances=DISTANCES)
    resp = reasoner.complete(VLMRequest(system="?", user=req.user))
    assert resp.parsed["continue_exploring"] is True


def test_viewpoint_request_text_is_all_it_needs(reasoner: OfflineReasoner) -> None:
    req = viewpoint_request(
        make_graph(), make_context(), candidate_viewpoints=[3, 4], room_distances=DISTANCES
    )
    assert reasoner.complete(VLMRequest(system="?", user=req.user)).parsed["final_answer"] in (3, 4)


def test_verification_text_is_all_it_needs(reasoner: OfflineReasoner) -> None:
    req = verification_request(
        make_context(),
        image=np.zeros((8, 8, 3), np.uint8),
        box_xyxy=(0, 0, 4, 4),
        label="sofa",
        object_id=1,
    )
    assert reasoner.complete(VLMRequest(system="?", user=req.user)).parsed["is_target"] is False


def test_answers_synthesised_house_graphs_without_fallback(reasoner: OfflineReasoner) -> None:
    from strive.bench.prompt import synthesise_graphs

    graphs, _ = synthesise_graphs(6, rng=np.random.default_rng(1))
    for graph, ctx, dist in graphs:
        d = choose_next_room(reasoner, graph, ctx, room_distances=dist)
        assert not d.fallback_used
        assert not graph.room(int(d.choice)).explored


def test_malformed_scene_json_is_a_vlm_error(reasoner: OfflineReasoner) -> None:
    bad = VLMRequest(system="?", user='Find the bed.\n{"rooms":[{"state":0}]}', purpose="next_room")
    with pytest.raises(VLMResponseError, match="malformed next_room request JSON"):
        reasoner.complete(bad)


def test_confidence_evidence_keeps_one_weak_label_from_deciding_a_room() -> None:
    # room 0 at 2 m, with one weak "toilet" detection; room 1 at 6 m, nothing seen
    g = SceneGraph(
        objects=(ObjectNode(id=0, label="toilet", confidence=0.3, position=(2, 0, 0)),),
        viewpoints=(
            ViewpointNode(id=0, position=(2, 0, 0)),
            ViewpointNode(id=1, position=(6, 0, 0)),
        ),
        rooms=(RoomNode(id=0), RoomNode(id=1)),
        object_viewpoint_edges=(ObjectViewpointEdge(object_id=0, viewpoint_id=0),),
        room_viewpoint_edges=(
            RoomViewpointEdge(room_id=0, viewpoint_id=0),
            RoomViewpointEdge(room_id=1, viewpoint_id=1),
        ),
    )
    ctx = PromptContext(target="bed", position=(0, 0, 0))
    req = next_room_request(g, ctx, room_distances={0: 2.0, 1: 6.0})
    by_labels = OfflineReasoner().complete(req).parsed
    by_conf = OfflineReasoner(evidence="confidence").complete(req).parsed
    assert by_labels["final_answer"] == 1  # the toilet makes room 0 a bathroom
    assert by_conf["final_answer"] == 0  # at confidence 0.3 it does not: the nearer room
    with pytest.raises(ValueError, match="evidence"):
        OfflineReasoner(evidence="votes")  # type: ignore[arg-type]


def test_reasoner_options_parse_and_name_what_is_wrong() -> None:
    from strive.core import InputError
    from strive.vlm.offline import REASONER_OPTIONS, parse_reasoner_options

    got = parse_reasoner_options(["room_cost_m=2", " evidence = confidence", "context_weight=0"])
    assert got == {"room_cost_m": 2.0, "evidence": "confidence", "context_weight": 0.0}
    assert parse_reasoner_options([]) == {}
    # every listed option is a keyword of the reasoner, with its default's type
    import inspect

    params = inspect.signature(OfflineReasoner).parameters
    for name, kind in REASONER_OPTIONS.items():
        assert isinstance(params[name].default, kind), name
    for items, message in [
        (["room_cost_m"], "reasoner option 'room_cost_m': expected NAME=VALUE"),
        (["=2"], "expected NAME=VALUE"),
        (["rng=1"], "reasoner option 'rng': not an offline reasoner parameter"),
        (["room_cost_m=far"], "reasoner option room_cost_m: expected a number; got 'far'"),
        (["room_cost_m=-1"], "reasoner option room_cost_m must be >= 0"),
        (["accept_threshold=1.5"], r"reasoner option accept_threshold must be in \[0, 1\]"),
        (["continue_threshold=nan"], "reasoner option continue_threshold"),
        (["evidence=votes"], "reasoner option evidence must be one of 'labels', 'confidence'"),
        (["room_cost_m=1", "room_cost_m=2"], "reasoner option 'room_cost_m': given twice"),
    ]:
        with pytest.raises(InputError, match=message):
            parse_reasoner_options(items)
