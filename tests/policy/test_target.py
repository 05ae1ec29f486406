"""Target handling: the approach goal never lies across a wall, and the state machine's book."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
import pytest

from strive.core import GridSpec
from strive.geometry import cell_to_world, line_of_sight, world_to_cell
from strive.policy import PolicyConfig, TargetBook, approach_goal, distance_field
from strive.policy.target import multi_view_confidence

SPEC = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=(80, 140))  # 7 × 4 m


class FloorPlan:
    """The part of the builder :func:`approach_goal` uses, over a hand-made floor plan:
    two rooms split by a wall at x = 3.5 m with a door at y in [3.0, 3.8] m."""

    def __init__(self, *, rooms_known: bool = True) -> None:
        self.spec = SPEC
        free = np.ones(SPEC.shape, dtype=bool)
        wall_c = int(world_to_cell(np.array([3.5, 0.0]), SPEC)[1])
        door = slice(int(3.0 / 0.05), int(3.8 / 0.05))
        free[:, wall_c - 1 : wall_c + 1] = False
        free[door, wall_c - 1 : wall_c + 1] = True
        self.see_through = free.copy()
        self.traversable = free.copy()
        self.rooms_known = rooms_known

    def rooms_at(self, points_xy: Any) -> Any:
        pts = np.asarray(points_xy, dtype=float)
        if not self.rooms_known:
            return np.zeros(len(pts), dtype=np.int64)
        return np.where(pts[:, 0] < 3.5, 1, 2).astype(np.int64)


def _object_behind_the_wall() -> Any:
    # a 0.3 m object standing 0.2 m behind the wall, at y ≈ 1 m (far from the door)
    xs, ys = np.meshgrid(np.linspace(3.7, 4.0, 4), np.linspace(0.9, 1.2, 4))
    return np.stack([xs.ravel(), ys.ravel(), np.full(16, 0.5)], axis=1)


@pytest.mark.parametrize("rooms_known", [True, False])
def test_the_approach_goal_is_never_across_the_wall(rooms_known: bool) -> None:
    plan = FloorPlan(rooms_known=rooms_known)
    field = distance_field(plan.traversable, SPEC, (2.5, 1.0))  # agent in room 1, 1 m away
    points = _object_behind_the_wall()
    goal = approach_goal(plan, points, field, PolicyConfig())  # type: ignore[arg-type]
    assert goal is not None
    assert goal[0] > 3.5  # on the object's side: reached through the door
    # within the success radius of the object and with a clear line of sight to it
    nearest = points[np.argmin(np.hypot(points[:, 0] - goal[0], points[:, 1] - goal[1]))]
    assert math.dist(goal, nearest[:2]) <= 1.0 - 0.5 + 0.05
    assert line_of_sight(
        plan.see_through, world_to_cell(np.array(goal), SPEC), world_to_cell(nearest[:2], SPEC)
    )


def test_without_the_checks_the_nearest_cell_would_be_across_the_wall() -> None:
    """The rule the checks replace (nearest reachable cell within the radius) does pick the
    far side of the wall here, so the test above can fail."""
    plan = FloorPlan()
    field = distance_field(plan.traversable, SPEC, (2.5, 1.0))
    from scipy.ndimage import distance_transform_edt

    cells = world_to_cell(_object_behind_the_wall()[:, :2], SPEC)
    on = np.zeros(SPEC.shape, dtype=bool)
    on[cells[:, 0], cells[:, 1]] = True
    near = (distance_transform_edt(~on) * SPEC.resolution_m <= 0.5) & plan.traversable
    lengths = np.where(near, field.lengths_m, np.inf)
    best = np.unravel_index(int(np.argmin(lengths)), lengths.shape)
    assert cell_to_world(np.array(best), SPEC)[0] < 3.5


def test_no_goal_when_the_object_is_out_of_reach() -> None:
    plan = FloorPlan()
    plan.traversable[:, 70:] = False  # the far room is not known to be traversable
    field = distance_field(plan.traversable, SPEC, (2.5, 1.0))
    assert approach_goal(plan, _object_behind_the_wall(), field, PolicyConfig()) is None  # type: ignore[arg-type]


class Merges:
    """Builder stand-in for the book: node 3 was merged into node 1."""

    alias: ClassVar[dict[int, int]] = {3: 1}

    def resolve_object(self, i: int) -> int:
        return self.alias.get(i, i)

    def same_object(self, a: int, b: int) -> bool:
        return self.resolve_object(a) == self.resolve_object(b)


def test_book_phases_follow_merges_and_the_furthest_phase_wins() -> None:
    book = TargetBook("bed")
    b = Merges()
    assert book.phase(b, 1) == "new"  # type: ignore[arg-type]
    book.set_phase(3, "looked")
    assert book.phase(b, 1) == "looked"  # type: ignore[arg-type]
    book.set_phase(1, "rejected")
    assert book.phase(b, 3) == "rejected"  # type: ignore[arg-type]
    assert book.phase(b, 2) == "new"  # type: ignore[arg-type]


class _Placed(FloorPlan):
    """The floor plan with object points, for :func:`room_context`."""

    def __init__(self, points: dict[int, Any], *, rooms_known: bool = True) -> None:
        super().__init__(rooms_known=rooms_known)
        self.points = points

    def object_points(self, object_id: int) -> Any:
        return self.points[object_id]


def _node(nid: int, label: str, xy: tuple[float, float]) -> Any:
    from strive.core import ObjectNode

    return ObjectNode(
        id=nid, label=label, confidence=0.9, position=(xy[0], xy[1], 0.4), size=(0.4, 0.4, 0.8)
    )


def test_the_room_context_is_the_candidates_room_not_the_agents() -> None:
    from strive.policy import room_context

    toilet = _object_behind_the_wall()  # in room 2 (x > 3.5 m)
    objects = [
        _node(1, "toilet", (3.85, 1.05)),
        _node(2, "sink", (5.0, 2.0)),  # room 2
        _node(3, "sofa", (1.0, 2.0)),  # room 1, where the agent stands
        _node(4, "towel", (6.5, 0.5)),  # room 2
    ]
    plan = _Placed({1: toilet})
    got = room_context(plan, objects, 1, fallback=["sofa"])  # type: ignore[arg-type]
    assert got == ["sink", "towel"]  # the candidate itself is not its own context
    # a room layer that places nothing: the agent's room it was given
    unknown = _Placed({1: toilet}, rooms_known=False)
    assert room_context(unknown, objects, 1, fallback=["sofa"]) == ["sofa"]  # type: ignore[arg-type]


class _Candidates(Merges):
    """Builder stand-in for :meth:`TargetBook.pending`: nodes 1 and 2 are beds; node 3 was
    merged into 1. ``rejected`` mirrors the builder's mark (rejected nodes are no candidates)."""

    def __init__(self) -> None:
        self.rejected: set[int] = set()
        self.nodes = {1: _bed(1, 0.45, 3, (1.0, 0.0)), 2: _bed(2, 0.9, 4, (5.0, 0.0))}

    def target_candidates(self, label: str) -> list[int]:
        return [i for i in sorted(self.nodes) if i not in self.rejected]

    def object_node(self, i: int) -> Any:
        return self.nodes[self.resolve_object(i)]


def _bed(nid: int, confidence: float, n: int, xy: tuple[float, float]) -> Any:
    from strive.core import ObjectNode

    return ObjectNode(
        id=nid,
        label="bed",
        confidence=confidence,
        position=(xy[0], xy[1], 0.4),
        size=(2.0, 1.6, 0.6),
        label_votes={"bed": float(n)},
        n_observations=n,
    )


@pytest.mark.parametrize("gain", [None, 0.15])
def test_a_rejected_candidate_is_asked_again_only_on_new_evidence(gain: float | None) -> None:
    cfg = PolicyConfig(rejected_retry_gain=gain)
    b = _Candidates()
    book = TargetBook("bed")
    assert book.pending(b, (0.0, 0.0), step=0, config=cfg) == 1  # type: ignore[arg-type]
    first = multi_view_confidence(b.nodes[1], "bed")
    book.reject(3, first)  # rejected under the id of a node merged into 1
    b.rejected.add(1)
    assert book.phase(b, 1) == "rejected"  # type: ignore[arg-type]
    assert book.pending(b, (0.0, 0.0), step=1, config=cfg) == 2  # type: ignore[arg-type]
    # found again in one more frame: not enough of a rise yet for a gain of 0.15
    b.nodes[1] = _bed(1, 0.45, 4, (1.0, 0.0))
    assert multi_view_confidence(b.nodes[1], "bed") < first + 0.15
    assert book.pending(b, (0.0, 0.0), step=2, config=cfg) == 2  # type: ignore[arg-type]
    b.nodes[1] = _bed(1, 0.45, 8, (1.0, 0.0))
    assert multi_view_confidence(b.nodes[1], "bed") >= first + 0.15
    again = book.pending(b, (0.0, 0.0), step=3, config=cfg)  # type: ignore[arg-type]
    if gain is None:
        assert again == 2  # a rejection is final
        return
    assert again == 1
    book.retry(b, 1)  # type: ignore[arg-type]
    assert book.phase(b, 3) == "new"  # type: ignore[arg-type]
    b.rejected.discard(1)
    book.reject(1, multi_view_confidence(b.nodes[1], "bed"))  # the second look says no
    b.rejected.add(1)
    b.nodes[1] = _bed(1, 0.9, 20, (1.0, 0.0))
    assert book.pending(b, (0.0, 0.0), step=4, config=cfg) == 2  # type: ignore[arg-type]
