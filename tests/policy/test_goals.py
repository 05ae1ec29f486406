"""The two-stage rule of the STRIVE goal selector, unit by unit, and the baselines' selectors.

The scene is built by hand: an open 12 × 6 m floor (path distance = straight-line distance),
three rooms side by side (0: x < 4, 1: 4–8, 2: x > 8), the agent at (1, 1) in room 0. A
scripted VLM records what it is asked and answers from a queue.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np
import pytest

from strive.core import GridSpec, RoomNode, SceneGraph, ViewpointNode
from strive.core.nodes import RoomViewpointEdge
from strive.policy import (
    ExplorationState,
    FrontierGoals,
    GoalInputs,
    PolicyConfig,
    StriveGoals,
    ViewpointGoals,
    distance_field,
    selector_for,
)
from strive.prompt import PromptContext
from strive.protocols import VLMRequest, VLMResponse

SPEC = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(60, 120))
FIELD = distance_field(np.ones(SPEC.shape, dtype=bool), SPEC, (1.0, 1.0))


class Scripted:
    """Answers from a queue of JSON texts and records every request's purpose."""

    def __init__(self, *answers: str) -> None:
        self.answers = deque(answers)
        self.asked: list[str] = []

    def complete(self, request: VLMRequest) -> VLMResponse:
        self.asked.append(request.purpose)
        return VLMResponse(text=self.answers.popleft(), prompt_tokens=10, completion_tokens=5)


def _vp(vid: int, x: float, *, true: bool = False, inner: bool = False) -> ViewpointNode:
    return ViewpointNode(
        id=vid,
        position=(x, 1.0, 0.0),
        visited=False,
        has_frontier=true or inner,
        has_true_frontier=true,
    )


def _scene(
    vps: list[tuple[ViewpointNode, int]], *, config: PolicyConfig | None = None
) -> GoalInputs:
    """A graph of three rooms holding the viewpoints ``(node, room)``; the agent in room 0."""
    start = ViewpointNode(id=0, position=(1.0, 1.0, 0.0), visited=True)
    nodes = [start] + [v for v, _ in vps]
    rooms = tuple(RoomNode(id=r, centroid=(2.0 + 4 * r, 3.0)) for r in range(3))
    edges = (
        RoomViewpointEdge(room_id=0, viewpoint_id=0),
        *tuple(RoomViewpointEdge(room_id=r, viewpoint_id=v.id) for v, r in vps),
    )
    graph = SceneGraph(viewpoints=tuple(nodes), rooms=rooms, room_viewpoint_edges=edges)
    dist = {v.id: float(np.hypot(v.position[0] - 1.0, v.position[1] - 1.0)) for v, _ in vps}
    return GoalInputs(
        graph=graph,
        field=FIELD,
        viewpoint_distances=dist,
        current_room=0,
        frontier_clusters=(),
        context=PromptContext(target="bed", position=(1.0, 1.0, 0.0), current_room_id=0),
        steps_taken=100,
        config=config or PolicyConfig(),
    )


STATE = ExplorationState(current_viewpoint=0)
CONTINUE = '{"steps": "", "continue_exploring": true, "reason": "beds are in bedrooms"}'
STOP = '{"steps": "", "continue_exploring": false, "reason": "nothing here"}'


def test_true_frontiers_of_the_current_room_come_first_without_asking() -> None:
    inputs = _scene(
        [(_vp(1, 3.0, inner=True), 0), (_vp(2, 2.5, true=True), 0), (_vp(3, 5.0, true=True), 1)]
    )
    vlm = Scripted()
    choice = StriveGoals().select(inputs, STATE, vlm)
    assert choice.goal is not None
    assert (choice.goal.kind, choice.goal.viewpoint_id) == ("true_frontier", 2)
    assert vlm.asked == []
    assert choice.decisions == ()


def test_inner_frontiers_ask_early_stop_once_per_room() -> None:
    inputs = _scene(
        [(_vp(1, 3.0, inner=True), 0), (_vp(2, 2.0, inner=True), 0), (_vp(3, 5.0, true=True), 1)]
    )
    vlm = Scripted(CONTINUE)
    first = StriveGoals().select(inputs, STATE, vlm)
    assert first.goal is not None
    assert (first.goal.kind, first.goal.viewpoint_id) == ("inner_frontier", 2)
    assert [d.purpose for d in first.decisions] == ["early_stop"]
    assert first.state.continue_rooms == {0}
    again = StriveGoals().select(inputs, first.state, vlm)  # same room: no second query
    assert again.goal is not None
    assert again.goal.kind == "inner_frontier"
    assert vlm.asked == ["early_stop"]


def test_early_stop_then_next_room_then_never_asked_again_for_that_room() -> None:
    vps = [(_vp(1, 3.0, inner=True), 0), (_vp(2, 5.0, true=True), 1), (_vp(3, 10.0, true=True), 2)]
    inputs = _scene(vps)
    room_2 = '{"steps": "", "final_answer": 2, "reason": "bedrooms are at the end"}'
    vlm = Scripted(STOP, room_2)
    choice = StriveGoals().select(inputs, STATE, vlm)
    assert [d.purpose for d in choice.decisions] == ["early_stop", "next_room"]
    assert choice.goal is not None
    assert (choice.goal.kind, choice.goal.viewpoint_id) == ("next_room", 3)
    assert choice.state.early_stopped == {0}
    assert choice.state.target_room == 2
    # Still in room 0: the early-stopped room is not asked about again, and the room the VLM
    # chose keeps its true frontiers first (stage 1) without a new room query.
    again = StriveGoals().select(inputs, choice.state, vlm)
    assert again.goal is not None
    assert again.goal.viewpoint_id == 3
    assert again.decisions == ()
    assert vlm.asked == ["early_stop", "next_room"]


def test_one_candidate_room_needs_no_query_and_leftovers_come_last() -> None:
    vlm = Scripted(STOP)
    one = StriveGoals().select(
        _scene([(_vp(1, 3.0, inner=True), 0), (_vp(2, 5.0, true=True), 1)]), STATE, vlm
    )
    assert one.goal is not None
    assert one.goal.kind == "next_room"
    assert [d.purpose for d in one.decisions] == ["early_stop"]
    # only an inner frontier in another room: no room candidate (no true frontier), leftovers
    left = StriveGoals().select(_scene([(_vp(4, 6.0, inner=True), 1)]), STATE, Scripted())
    assert left.goal is not None
    assert (left.goal.kind, left.goal.viewpoint_id) == ("frontier_viewpoint", 4)
    nothing = StriveGoals().select(_scene([]), STATE, Scripted())
    assert nothing.goal is None


def test_the_room_being_explored_is_finished_before_a_border_viewpoint_leads_on() -> None:
    from dataclasses import replace

    room_2 = '{"steps": "", "final_answer": 2, "reason": "bedrooms are at the end"}'
    # the agent arrived at a viewpoint at the border of room 0 that lies in room 1
    border = [(_vp(3, 5.0, true=True), 1), (_vp(4, 10.0, true=True), 2)]
    inputs = replace(_scene([(_vp(2, 2.5, true=True), 0), *border]), current_room=1)
    start = StriveGoals().select(replace(inputs, current_room=0), STATE, Scripted())
    assert start.state.target_room == 0  # at the start: the start room
    vlm = Scripted(room_2)
    first = StriveGoals().select(inputs, start.state, vlm)
    assert first.goal is not None
    assert (first.goal.kind, first.goal.viewpoint_id) == ("true_frontier", 2)  # room 0 first
    assert vlm.asked == []
    # room 0's true frontiers cleared: the next room is a decision among rooms 1 and 2
    done = replace(_scene(border), current_room=1)
    second = StriveGoals().select(done, first.state, vlm)
    assert [d.purpose for d in second.decisions] == ["next_room"]
    assert second.goal is not None
    assert (second.goal.kind, second.goal.viewpoint_id) == ("next_room", 4)
    assert second.state.target_room == 2
    # stay_in_room off: the border viewpoint's room is the room explored, nothing is asked
    loose = replace(done, config=PolicyConfig(stay_in_room=False))
    carried = StriveGoals().select(loose, first.state, Scripted())
    assert carried.goal is not None
    assert (carried.goal.kind, carried.goal.viewpoint_id) == ("true_frontier", 3)
    assert carried.decisions == ()


def test_early_stop_switch_off_explores_inner_frontiers_without_asking() -> None:
    inputs = _scene(
        [(_vp(1, 3.0, inner=True), 0), (_vp(2, 5.0, true=True), 1)],
        config=PolicyConfig(early_stop=False),
    )
    vlm = Scripted()
    choice = StriveGoals().select(inputs, STATE, vlm)
    assert choice.goal is not None
    assert choice.goal.kind == "inner_frontier"
    assert vlm.asked == []


def test_room_selection_switch_off_takes_the_nearest_room_without_asking() -> None:
    vps = [(_vp(2, 10.0, true=True), 2), (_vp(3, 5.0, true=True), 1)]
    inputs = _scene(vps, config=PolicyConfig(room_selection=False))
    vlm = Scripted()
    choice = StriveGoals().select(inputs, STATE, vlm)
    assert choice.goal is not None
    assert (choice.goal.kind, choice.goal.viewpoint_id) == ("next_room", 3)
    assert choice.state.target_room == 1
    assert vlm.asked == []


def test_time_penalty_switch_gives_plain_path_distances() -> None:
    visited = ViewpointNode(id=5, position=(4.5, 1.0, 0.0), visited=True)
    far = _vp(3, 9.0, true=True)
    start = ViewpointNode(id=0, position=(1.0, 1.0, 0.0), visited=True)
    from strive.core.nodes import ViewpointEdge

    graph = SceneGraph(
        viewpoints=(start, far, visited),
        rooms=(RoomNode(id=0), RoomNode(id=2)),
        viewpoint_edges=(
            ViewpointEdge(a=0, b=5, length_m=3.5),
            ViewpointEdge(a=3, b=5, length_m=4.5),
        ),
        room_viewpoint_edges=(
            RoomViewpointEdge(room_id=0, viewpoint_id=0),
            RoomViewpointEdge(room_id=2, viewpoint_id=3),
        ),
    )
    base = _scene([])
    for penalty, expected in ((True, 8.0 * 1.1 * 1.1), (False, 8.0)):
        cfg = PolicyConfig(time_penalty=penalty, max_steps=500)
        inputs = GoalInputs(
            graph=graph,
            field=FIELD,
            viewpoint_distances={3: 8.0},
            current_room=0,
            frontier_clusters=(),
            context=base.context,
            steps_taken=100,
            config=cfg,
        )
        d = inputs.room_distances(STATE)
        assert d[2] == pytest.approx(expected, abs=0.02), penalty
        assert 0 in d
        assert d[0] == pytest.approx(0.0, abs=0.11)


def test_viewpoint_policy_asks_among_all_candidates() -> None:
    inputs = _scene([(_vp(1, 3.0, inner=True), 0), (_vp(2, 5.0, true=True), 1)])
    vlm = Scripted('{"steps": "", "final_answer": 2, "reason": "r"}')
    choice = ViewpointGoals().select(inputs, STATE, vlm)
    assert choice.goal is not None
    assert (choice.goal.kind, choice.goal.viewpoint_id) == ("viewpoint", 2)
    assert vlm.asked == ["viewpoint"]


def test_frontier_policy_never_asks_and_does_not_repeat_a_goal() -> None:
    from strive.mapping import FrontierCluster

    pts = np.array([[6.0, 1.0], [6.0, 1.1]])
    cluster = FrontierCluster(
        id=0, cells=np.array([[10, 60], [11, 60]]), points_xy=pts, centroid_xy=(6.0, 1.05)
    )
    base = _scene([])
    inputs = GoalInputs(
        graph=base.graph,
        field=FIELD,
        viewpoint_distances={},
        current_room=0,
        frontier_clusters=(cluster,),
        context=base.context,
        steps_taken=0,
        config=PolicyConfig(),
    )
    first = FrontierGoals().select(inputs, ExplorationState(), None)
    assert first.goal is not None
    assert first.goal.kind == "frontier"
    second = FrontierGoals().select(inputs, first.state, None)
    assert second.goal is None  # the only frontier was chosen before


@pytest.mark.parametrize("name", ["strive", "viewpoint", "frontier"])
def test_selector_for_each_policy(name: Any) -> None:
    sel = selector_for(name)
    assert sel.name == name
    assert sel.needs_vlm == (name != "frontier")


def test_closest_reachable_goal_walks_up_to_a_cut_in_the_map_once() -> None:
    """A wall with no gap at x = 6 m cuts the map: the viewpoint beyond it is unreachable, and
    the goal is the reachable cell next to it; that cell is not chosen a second time."""
    from strive.policy.goals import closest_reachable_goal

    trav = np.ones(SPEC.shape, dtype=bool)
    trav[:, 58:62] = False  # x in [5.8, 6.2): no way through
    field = distance_field(trav, SPEC, (1.0, 1.0))
    graph = SceneGraph(viewpoints=(ViewpointNode(id=0, position=(7.0, 3.0, 0.0)),))
    base = _scene([])
    inputs = GoalInputs(
        graph=graph,
        field=field,
        viewpoint_distances={},  # the planner reaches no viewpoint
        current_room=0,
        frontier_clusters=(),
        context=base.context,
        steps_taken=0,
        config=PolicyConfig(),
    )
    first = closest_reachable_goal(inputs, ExplorationState(), agent_xy=(1.0, 1.0))
    assert first.goal is not None
    assert first.goal.kind == "closest_reachable"
    x, y = first.goal.xy
    assert 5.6 < x < 5.8  # the last free column before the wall
    assert abs(y - 3.0) < 0.11
    again = closest_reachable_goal(inputs, first.state, agent_xy=(1.0, 1.0))
    assert again.goal is None or math.dist(again.goal.xy, first.goal.xy) >= 0.5
    far = GoalInputs(**{**inputs.__dict__, "config": PolicyConfig(closest_reachable_max_gap_m=0.5)})
    assert closest_reachable_goal(far, ExplorationState(), agent_xy=(1.0, 1.0)).goal is None
