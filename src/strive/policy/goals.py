"""Goal selection: one :class:`GoalSelector` per policy, each a function of what it is given.

A selector receives the scene as the agent knows it (:class:`GoalInputs`) and the frozen
:class:`~strive.policy.records.ExplorationState`, and returns a :class:`GoalChoice`: the goal,
the new state and the VLM decisions it took. It never moves the robot and never changes the
scene graph.

* :class:`StriveGoals`: the two-stage rule of the paper. In order: (1) the nearest viewpoint
  with a *true* frontier in the room being explored (``PolicyConfig.stay_in_room``: the start
  room, then the room chosen last; else the agent's room, then the room chosen last); (2) when
  only *inner* frontiers remain in that room, ONE early-stop query for it, and
  its nearest inner-frontier viewpoint unless the answer was stop; (3) the next room among the
  partially explored ones with a true frontier (the VLM chooses when there are several, given
  the penalised distances); (4) leftovers: any frontier viewpoint, any frontier, any unvisited
  viewpoint.
* :class:`ViewpointGoals`: the VLM picks among all unvisited viewpoints (the paper's ablation).
* :class:`FrontierGoals`: the nearest frontier; no VLM.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from strive.core.graph import SceneGraph
from strive.geometry.grid import cell_to_world
from strive.mapping import FrontierCluster
from strive.policy.config import PolicyConfig, PolicyName
from strive.policy.decide import Decision, choose_next_room, choose_viewpoint, decide_early_stop
from strive.policy.distances import penalised_room_distances
from strive.policy.planner import DistanceField
from strive.policy.records import ExplorationState, Goal, GoalKind
from strive.prompt import PromptContext
from strive.protocols import VLM

__all__ = [
    "FrontierGoals",
    "GoalChoice",
    "GoalInputs",
    "GoalSelector",
    "StriveGoals",
    "ViewpointGoals",
    "closest_reachable_goal",
    "frontier_goal",
    "selector_for",
]


@dataclass(frozen=True, eq=False)
class GoalInputs:
    """The scene as the agent knows it when it picks a goal.

    Attributes
    ----------
    graph : SceneGraph
        The latest scene graph.
    field : DistanceField
        Path lengths from the agent on its own map.
    viewpoint_distances : dict of int to float
        Path distance to every reachable unvisited viewpoint.
    current_room : int or None
        The agent's room.
    frontier_clusters : sequence of FrontierCluster
        Frontier clusters of the latest refresh.
    context : PromptContext
        Target and agent state for the VLM.
    steps_taken : int
        Actions so far (for the time penalty).
    config : PolicyConfig
        Policy parameters.
    """

    graph: SceneGraph
    field: DistanceField
    viewpoint_distances: dict[int, float]
    current_room: int | None
    frontier_clusters: Sequence[FrontierCluster]
    context: PromptContext
    steps_taken: int
    config: PolicyConfig

    def room_distances(self, state: ExplorationState) -> dict[int, float]:
        """Penalised distance to every reachable room (plain path distance without the
        time penalty)."""
        cfg = self.config
        return penalised_room_distances(
            self.graph,
            self.field,
            current_viewpoint=state.current_viewpoint,
            steps_taken=self.steps_taken,
            max_steps=cfg.max_steps,
            penalty_base=cfg.penalty_base,
            time_weight=cfg.penalty_time_weight,
            exclude_viewpoints=state.unreachable,
            time_penalty=cfg.time_penalty,
        )

    def goal_at(self, viewpoint_id: int, kind: GoalKind) -> Goal:
        """A goal at viewpoint ``viewpoint_id``."""
        p = self.graph.viewpoint(viewpoint_id).position
        return Goal(xy=(p[0], p[1]), kind=kind, viewpoint_id=viewpoint_id)

    def nearest(self, ids: Sequence[int]) -> int | None:
        """The reachable viewpoint of ``ids`` nearest by path (ties by id), or ``None``."""
        dist = self.viewpoint_distances
        ok = [i for i in ids if i in dist]
        return min(ok, key=lambda i: (dist[i], i)) if ok else None


@dataclass(frozen=True)
class GoalChoice:
    """A selector's answer: the goal (``None``: nothing left), the new state, the decisions."""

    goal: Goal | None
    state: ExplorationState
    decisions: tuple[Decision, ...] = ()


class GoalSelector(Protocol):
    """Picks the next exploration goal of one policy."""

    name: PolicyName
    needs_vlm: bool

    def select(
        self, inputs: GoalInputs, state: ExplorationState, vlm: VLM | None
    ) -> GoalChoice:  # pragma: no cover - protocol
        """The next goal given the scene and the state."""
        ...


def frontier_goal(
    clusters: Sequence[FrontierCluster],
    field: DistanceField,
    *,
    previous: Sequence[tuple[float, float]],
    config: PolicyConfig,
) -> tuple[float, float] | None:
    """The reachable frontier point nearest by path: per cluster, the first of its
    ``frontier_candidates`` points nearest its centroid that is not within
    ``frontier_revisit_m`` of a ``previous`` goal."""
    best: tuple[float, tuple[float, float]] | None = None
    for c in clusters:
        pts = c.points_xy
        order = np.argsort(np.hypot(*(pts - np.asarray(c.centroid_xy)).T))
        for i in order[: config.frontier_candidates]:
            xy = (float(pts[i, 0]), float(pts[i, 1]))
            if any(math.dist(xy, g) < config.frontier_revisit_m for g in previous):
                continue
            d = field.distance_m(xy, snap_m=config.frontier_snap_m)
            if math.isfinite(d) and (best is None or d < best[0]):
                best = (d, xy)
            break
    return None if best is None else best[1]


def closest_reachable_goal(
    inputs: GoalInputs, state: ExplorationState, *, agent_xy: tuple[float, float]
) -> GoalChoice:
    """When no frontier or viewpoint is reachable: go to the reachable cell closest to one
    that is not, and look again from there.

    Under actuation noise and a half-seen doorway the map often shows a frontier or a
    viewpoint in a patch of floor the agent's map does not (yet) connect. Targets, in order
    of path distance to their closest reachable cell: every unvisited viewpoint the field
    does not reach and every frontier cluster's points. A cell within ``frontier_revisit_m``
    of the agent or of an earlier such goal is not chosen (each is tried once); ``None`` when
    nothing is left anywhere.
    """
    f = inputs.field
    lengths = f.lengths_m
    rows, cols = np.nonzero(np.isfinite(lengths))
    if rows.size == 0:
        return GoalChoice(None, state)
    cells_xy = cell_to_world(np.stack([rows, cols], axis=1), f.spec)
    cell_len = lengths[rows, cols]
    points: list[tuple[float, float]] = [
        (v.position[0], v.position[1])
        for v in inputs.graph.viewpoints
        if not v.visited and v.id not in inputs.viewpoint_distances
    ]
    for c in inputs.frontier_clusters:
        points.extend((float(x), float(y)) for x, y in c.points_xy)
    if not points:
        return GoalChoice(None, state)
    cfg = inputs.config
    avoid = np.asarray([agent_xy, *state.closest_reachable_goals], dtype=np.float64)
    far = np.min(np.hypot(*(cells_xy[:, None, :] - avoid[None, :, :]).transpose(2, 0, 1)), axis=1)
    ok = far >= cfg.frontier_revisit_m
    if not ok.any():
        return GoalChoice(None, state)
    cells_xy, cell_len = cells_xy[ok], cell_len[ok]
    best: tuple[float, tuple[float, float]] | None = None
    for p in points:
        gap = np.hypot(cells_xy[:, 0] - p[0], cells_xy[:, 1] - p[1])
        i = int(np.argmin(gap))
        if gap[i] > cfg.closest_reachable_max_gap_m:
            continue
        cost = float(cell_len[i] + gap[i])
        if best is None or cost < best[0]:
            best = (cost, (float(cells_xy[i, 0]), float(cells_xy[i, 1])))
    if best is None:
        return GoalChoice(None, state)
    xy = best[1]
    new = state.evolve(closest_reachable_goals=(*state.closest_reachable_goals, xy))
    return GoalChoice(Goal(xy=xy, kind="closest_reachable"), new)


def _frontier_choice(inputs: GoalInputs, state: ExplorationState) -> GoalChoice:
    xy = frontier_goal(
        inputs.frontier_clusters,
        inputs.field,
        previous=state.frontier_goals,
        config=inputs.config,
    )
    if xy is None:
        return GoalChoice(None, state)
    new = state.evolve(frontier_goals=(*state.frontier_goals, xy))
    return GoalChoice(Goal(xy=xy, kind="frontier"), new)


class FrontierGoals:
    """Nearest-frontier exploration (no VLM)."""

    name: PolicyName = "frontier"
    needs_vlm = False

    def select(self, inputs: GoalInputs, state: ExplorationState, vlm: VLM | None) -> GoalChoice:
        """The nearest reachable frontier point not chosen before."""
        return _frontier_choice(inputs, state)


class ViewpointGoals:
    """Viewpoint-level policy: the VLM picks among every unvisited reachable viewpoint."""

    name: PolicyName = "viewpoint"
    needs_vlm = True

    def select(self, inputs: GoalInputs, state: ExplorationState, vlm: VLM | None) -> GoalChoice:
        """One VLM choice among the candidates (none: a frontier; one: that viewpoint)."""
        cands = sorted(inputs.viewpoint_distances)
        if not cands:
            return _frontier_choice(inputs, state)
        if len(cands) == 1 or vlm is None:
            nearest = inputs.nearest(cands)
            return GoalChoice(
                inputs.goal_at(cands[0] if nearest is None else nearest, "viewpoint"), state
            )
        decision = choose_viewpoint(
            vlm,
            inputs.graph,
            inputs.context,
            candidate_viewpoints=cands,
            viewpoint_distances=inputs.viewpoint_distances,
            room_distances=inputs.room_distances(state),
        )
        return GoalChoice(inputs.goal_at(int(decision.choice), "viewpoint"), state, (decision,))


def graph_for_choice(graph: SceneGraph, candidates: set[int]) -> SceneGraph:
    """The graph as the VLM sees it: rooms it cannot usefully explore are marked explored."""
    rooms = tuple(
        r
        if (r.id in candidates) == (not r.explored)
        else r.model_copy(update={"explored": r.id not in candidates})
        for r in graph.rooms
    )
    return graph.model_copy(update={"rooms": rooms})


class StriveGoals:
    """The two-stage STRIVE rule (module docstring)."""

    name: PolicyName = "strive"
    needs_vlm = True

    def select(self, inputs: GoalInputs, state: ExplorationState, vlm: VLM | None) -> GoalChoice:
        """Stages 1–4 in order; the first that yields a goal decides."""
        g = inputs.graph
        dist = inputs.viewpoint_distances
        true_vps = [v.id for v in g.viewpoints if v.id in dist and v.has_true_frontier]
        inner_vps = [
            v.id
            for v in g.viewpoints
            if v.id in dist and v.has_frontier and not v.has_true_frontier
        ]
        here = self._room_explored(inputs, state)
        if inputs.config.stay_in_room and here is not None and state.target_room != here:
            state = state.evolve(target_room=here)  # the start room, or one that was merged
        inputs = replace(inputs, current_room=here)
        goal = self._true_frontier_here(inputs, state, true_vps)
        if goal is not None:
            return GoalChoice(goal, state)
        choice = self._inner_frontier_here(inputs, state, inner_vps, vlm)
        if choice.goal is not None:
            return choice
        state, decisions = choice.state, choice.decisions
        nxt = self._next_room(inputs, state, true_vps, vlm)
        if nxt.goal is not None:
            return GoalChoice(nxt.goal, nxt.state, decisions + nxt.decisions)
        vid = inputs.nearest(true_vps + inner_vps)
        if vid is not None:
            return GoalChoice(inputs.goal_at(vid, "frontier_viewpoint"), state, decisions)
        frontier = _frontier_choice(inputs, state)
        if frontier.goal is not None:
            return GoalChoice(frontier.goal, frontier.state, decisions)
        vid = inputs.nearest(list(dist))
        goal = inputs.goal_at(vid, "unvisited_viewpoint") if vid is not None else None
        return GoalChoice(goal, state, decisions)

    @staticmethod
    def _room_explored(inputs: GoalInputs, state: ExplorationState) -> int | None:
        """The room being explored: with ``stay_in_room`` the room chosen last while it
        exists, else the agent's room."""
        committed = state.target_room
        if inputs.config.stay_in_room and any(r.id == committed for r in inputs.graph.rooms):
            return committed
        return inputs.current_room

    @staticmethod
    def _true_frontier_here(
        inputs: GoalInputs, state: ExplorationState, true_vps: list[int]
    ) -> Goal | None:
        """Stage 1: true frontiers of the current room, then of the room chosen last."""
        rooms = {r.id for r in inputs.graph.rooms}
        for rid in (inputs.current_room, state.target_room):
            if rid is None or rid not in rooms:
                continue
            members = set(inputs.graph.viewpoints_of_room(rid))
            vid = inputs.nearest([v for v in true_vps if v in members])
            if vid is not None:
                return inputs.goal_at(vid, "true_frontier")
        return None

    @staticmethod
    def _inner_frontier_here(
        inputs: GoalInputs, state: ExplorationState, inner_vps: list[int], vlm: VLM | None
    ) -> GoalChoice:
        """Stage 2: inner frontiers of the current room, after one early-stop query per room."""
        room = inputs.current_room
        if room is None or room in state.early_stopped:
            return GoalChoice(None, state)
        members = set(inputs.graph.viewpoints_of_room(room))
        inner_here = [v for v in inner_vps if v in members]
        if not inner_here:
            return GoalChoice(None, state)
        decisions: tuple[Decision, ...] = ()
        asked = room in state.continue_rooms
        if not asked and inputs.config.early_stop and vlm is not None:
            distances = inputs.room_distances(state)
            decision = decide_early_stop(
                vlm, inputs.graph, inputs.context, room_id=room, room_distances=distances
            )
            decisions = (decision,)
            if decision.choice:
                return GoalChoice(
                    None, state.evolve(early_stopped=state.early_stopped | {room}), decisions
                )
            state = state.evolve(continue_rooms=state.continue_rooms | {room})
        vid = inputs.nearest(inner_here)
        goal = inputs.goal_at(vid, "inner_frontier") if vid is not None else None
        return GoalChoice(goal, state, decisions)

    @staticmethod
    def _next_room(
        inputs: GoalInputs, state: ExplorationState, true_vps: list[int], vlm: VLM | None
    ) -> GoalChoice:
        """Stage 3: the next room among the partially explored ones with a true frontier."""
        g = inputs.graph
        candidates: dict[int, list[int]] = {}
        for r in g.rooms:
            if r.id == inputs.current_room or r.explored:
                continue
            members = [v for v in g.viewpoints_of_room(r.id) if v in inputs.viewpoint_distances]
            if any(v in true_vps for v in members):
                candidates[r.id] = members
        if not candidates:
            return GoalChoice(None, state)
        decisions: tuple[Decision, ...] = ()
        distances = inputs.room_distances(state)
        if len(candidates) == 1:
            chosen = next(iter(candidates))
        elif not inputs.config.room_selection or vlm is None:
            chosen = min(candidates, key=lambda r: (distances.get(r, math.inf), r))
        else:
            view = graph_for_choice(g, set(candidates))
            context = inputs.context
            decision = choose_next_room(vlm, view, context, room_distances=distances)
            decisions = (decision,)
            chosen = int(decision.choice)
        state = state.evolve(target_room=chosen)
        members = candidates[chosen]
        vid = inputs.nearest([v for v in members if v in true_vps])
        if vid is None:
            vid = inputs.nearest(members)
        goal = inputs.goal_at(vid, "next_room") if vid is not None else None
        return GoalChoice(goal, state, decisions)


def selector_for(policy: PolicyName) -> GoalSelector:
    """The selector of ``policy``."""
    table: dict[str, type[StriveGoals] | type[ViewpointGoals] | type[FrontierGoals]] = {
        "strive": StriveGoals,
        "viewpoint": ViewpointGoals,
        "frontier": FrontierGoals,
    }
    return table[policy]()
