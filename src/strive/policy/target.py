"""Target handling: verify → re-verify → approach, as a small state machine per object node.

Each target candidate (an object node whose canonical label is the target's) moves through
the phases of :data:`TargetPhase`::

    new ──verify──▶ looked ──re-verify (or no better view)──▶ accepted ──approach──▶ reached
     │                │
     └──── rejected ◀─┘   (sticky: the builder marks the node, merges keep it)

A rejected node whose multi-view confidence has risen by ``PolicyConfig.rejected_retry_gain``
(0.15) since its rejection goes back to ``new`` once (the builder's mark is cleared) and is
verified again; a second rejection is final (``rejected_retry_gain=None``: the first one is).

Without verification (``PolicyConfig.verify`` False, or the ``frontier`` baseline) a node
goes from ``new`` straight to ``accepted``; without ``reverify`` from ``looked`` to
``accepted``. A node whose approach goal cannot be found or reached yet is *deferred*: it
keeps its phase and is tried again after ``retry_after_steps`` steps, without asking the VLM
again.

The approach goal is a reachable traversable cell of the agent's map within the success radius
(minus a margin) of the object's points that sees the object (a straight line over cells the
map does not call obstacles) and lies in the object's room by the agent's room layer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from strive.builder import SceneGraphBuilder
from strive.core.labels import canonical_label
from strive.core.nodes import ObjectNode
from strive.core.observation import Observation
from strive.geometry.grid import cell_to_world, cells_in_bounds, world_to_cell
from strive.geometry.raycast import lines_of_sight
from strive.policy.config import PolicyConfig
from strive.policy.planner import DistanceField
from strive.policy.records import Sighting
from strive.protocols import Detection

__all__ = [
    "TargetBook",
    "TargetPhase",
    "approach_goal",
    "depth_contrast",
    "multi_view_confidence",
    "object_room",
    "room_context",
]

TargetPhase = Literal["new", "looked", "accepted", "rejected", "reached"]


def depth_contrast(
    depth: NDArray[np.floating[Any]], mask: NDArray[np.bool_], *, ring_px: int = 6
) -> float | None:
    """How far the surroundings of a detection lie behind it: the 75th percentile of the
    depth in a ring around the mask minus the median depth of the mask, metres (``None``
    without valid depth).

    A picture on a wall is coplanar with the wall around it (≈ 0); an object stands in front of
    what surrounds it, at least in part (a plant on a table against a wall has the wall behind
    it above the table), so the upper quartile of the ring lies behind it (> 0.1 m).
    """
    import cv2

    k = np.ones((2 * ring_px + 1, 2 * ring_px + 1), np.uint8)
    ring = cv2.dilate(mask.astype(np.uint8), k).astype(bool) & ~mask
    valid = np.isfinite(depth) & (depth > 0)
    inner = depth[mask & valid]
    outer = depth[ring & valid]
    if inner.size < 5 or outer.size < 5:
        return None
    return float(np.percentile(outer, 75) - np.median(inner))


def object_room(builder: SceneGraphBuilder, points: NDArray[np.float64]) -> int | None:
    """The room most of the object's points fall in by the agent's room layer (``None``: none)."""
    if points.shape[0] == 0:
        return None
    rooms = builder.rooms_at(points[:, :2])
    rooms = rooms[rooms > 0]
    if rooms.size == 0:
        return None
    ids, counts = np.unique(rooms, return_counts=True)
    return int(ids[int(np.argmax(counts))])


def room_context(
    builder: SceneGraphBuilder,
    objects: Sequence[ObjectNode],
    object_id: int,
    *,
    fallback: Sequence[str] = (),
) -> list[str]:
    """The labels of the other objects in the room of object ``object_id``, by the agent's room
    layer: the room the verifier is told the candidate stands in.

    An object seen through a doorway stands in the next room, not in the agent's: a toilet seen
    from the hall is judged by the bathroom's sink, not by the hall's sofa. The object's room is
    the one most of its points fall in (:func:`object_room`); an object is in it when its
    centre is. ``fallback`` (the labels of the agent's room) is returned when the room layer
    does not place the candidate.
    """
    room = object_room(builder, builder.object_points(object_id))
    others = [o for o in objects if o.id != object_id]
    if room is None:
        return list(fallback)
    if not others:
        return []
    where = builder.rooms_at(np.asarray([o.position[:2] for o in others], dtype=np.float64))
    return [o.label for o, r in zip(others, where, strict=True) if int(r) == room]


def approach_goal(
    builder: SceneGraphBuilder,
    points: NDArray[np.float64],
    field_: DistanceField,
    config: PolicyConfig,
) -> tuple[float, float] | None:
    """The approach goal of an object (module docstring), nearest by path; ``None`` if none.

    Two radii are tried: ``success_distance_m − approach_margin_m``, then
    ``success_distance_m − approach_fallback_margin_m``.
    """
    from scipy.ndimage import distance_transform_edt

    spec = builder.spec
    if points.shape[0] == 0:
        return None
    cells = world_to_cell(points[:, :2], spec)
    cells = cells[cells_in_bounds(cells, spec)]
    if cells.shape[0] == 0:
        return None
    on_object = np.zeros(spec.shape, dtype=bool)
    on_object[cells[:, 0], cells[:, 1]] = True
    dist_cells, (near_r, near_c) = distance_transform_edt(~on_object, return_indices=True)
    dist_m = dist_cells * spec.resolution_m
    reachable = builder.traversable & np.isfinite(field_.lengths_m)
    room = object_room(builder, points)
    see = builder.see_through | on_object
    for margin in (config.approach_margin_m, config.approach_fallback_margin_m):
        region = reachable & (dist_m <= config.success_distance_m - margin)
        cand = np.argwhere(region)
        if cand.shape[0] == 0:
            continue
        if room is not None:
            in_room = builder.rooms_at(cell_to_world(cand, spec)) == room
            cand = cand[in_room]
        cand = cand[np.argsort(field_.lengths_m[cand[:, 0], cand[:, 1]], kind="stable")]
        ends = np.stack([near_r[cand[:, 0], cand[:, 1]], near_c[cand[:, 0], cand[:, 1]]], axis=1)
        clear = lines_of_sight(see, cand, ends)
        if clear.any():
            xy = cell_to_world(cand[int(np.argmax(clear))][None, :], spec)[0]
            return (float(xy[0]), float(xy[1]))
    return None


def multi_view_confidence(node: ObjectNode, target: str) -> float:
    """The node's evidence for being ``target``, from all its detections, in [0, 1].

    ``share · (1 − (1 − c)^n)``: ``share`` is the target's part of the node's label votes
    (look-alike confusions lower it), ``c`` the mean confidence of the winning label and
    ``n`` the number of detections fused into the node (each a view that could have missed
    it). One weak detection stays weak; the same object found again and again from
    different frames approaches ``share``.

    >>> from strive.core.nodes import ObjectNode
    >>> n = ObjectNode(id=0, label="bed", confidence=0.6, position=(0, 0, 0),
    ...                label_votes={"bed": 3.0, "sofa": 1.0}, n_observations=3)
    >>> round(multi_view_confidence(n, "bed"), 3)
    0.702
    """
    want = canonical_label(target)
    votes = node.label_votes
    total = sum(votes.values())
    share = (
        sum(v for k, v in votes.items() if canonical_label(k) == want) / total
        if total > 0
        else float(canonical_label(node.label) == want)
    )
    n = max(1, node.n_observations)
    return float(share * (1.0 - (1.0 - node.confidence) ** n))


@dataclass
class TargetBook:
    """The phases, sightings and deferrals of every target candidate of one episode."""

    target: str
    phases: dict[int, TargetPhase] = field(default_factory=dict)
    sightings: dict[int, Sighting] = field(default_factory=dict)
    deferred: dict[int, int] = field(default_factory=dict)
    rejected_confidence: dict[int, float] = field(default_factory=dict)
    """Multi-view confidence of each rejected node when it was rejected."""
    retried: set[int] = field(default_factory=set)
    """Nodes that went back from ``rejected`` to ``new`` once."""

    def record(
        self,
        observation: Observation,
        detections: list[Detection],
        assignments: tuple[int | None, ...],
        is_target: list[bool],
    ) -> None:
        """Keep the latest detection of every target candidate (with its frame)."""
        for det, node, hit in zip(detections, assignments, is_target, strict=False):
            if node is None or not hit or det.box_xyxy is None:
                continue
            self.sightings[node] = Sighting(
                observation.step,
                observation.rgb,
                det.box_xyxy,
                det.label,
                det.confidence,
                depth_contrast(observation.depth, det.mask),
            )

    def phase(self, builder: SceneGraphBuilder, node_id: int) -> TargetPhase:
        """The phase of ``node_id`` (phases of ids merged into it count: the furthest wins)."""
        order: tuple[TargetPhase, ...] = ("new", "looked", "accepted", "reached", "rejected")
        best: TargetPhase = "new"
        for k, p in self.phases.items():
            if builder.same_object(k, node_id) and order.index(p) > order.index(best):
                best = p
        return best

    def set_phase(self, node_id: int, phase: TargetPhase) -> None:
        """Move ``node_id`` to ``phase``."""
        self.phases[node_id] = phase

    def sighting(self, builder: SceneGraphBuilder, node_id: int) -> Sighting | None:
        """The latest detection of ``node_id`` or of any node merged into it."""
        best: Sighting | None = None
        for k, s in self.sightings.items():
            if builder.same_object(k, node_id) and (best is None or s.step > best.step):
                best = s
        return best

    def reject(self, node_id: int, confidence: float) -> None:
        """Move ``node_id`` to ``rejected``, with its multi-view confidence at that moment."""
        self.phases[node_id] = "rejected"
        self.rejected_confidence[node_id] = float(confidence)

    def retry(self, builder: SceneGraphBuilder, node_id: int) -> None:
        """Move ``node_id`` (and the ids merged into it) from ``rejected`` back to ``new``."""
        for k, p in list(self.phases.items()):
            if p == "rejected" and builder.same_object(k, node_id):
                self.phases[k] = "new"
        self.retried.add(node_id)

    def _retryable(self, builder: SceneGraphBuilder, gain: float | None) -> set[int]:
        """Rejected nodes whose multi-view confidence rose by ``gain`` and not retried yet."""
        if gain is None:
            return set()
        out: set[int] = set()
        for k, c in self.rejected_confidence.items():
            nid = builder.resolve_object(k)
            if nid in out or self.phase(builder, nid) != "rejected":
                continue
            if any(builder.same_object(r, nid) for r in self.retried):
                continue
            if multi_view_confidence(builder.object_node(nid), self.target) >= c + gain:
                out.add(nid)
        return out

    def defer(self, node_id: int, step: int) -> None:
        """The target cannot be reached on the map yet: retry once the map has grown."""
        self.deferred[node_id] = step

    def pending(
        self,
        builder: SceneGraphBuilder,
        xy: tuple[float, float],
        *,
        step: int,
        config: PolicyConfig,
    ) -> int | None:
        """The nearest candidate to act on now: not rejected or reached, not waiting after a
        deferral, and with enough evidence (confidence or observations); a rejected node that
        may be verified again (``config.rejected_retry_gain``) counts too."""
        retry = self._retryable(builder, config.rejected_retry_gain)
        done = {
            builder.resolve_object(k)
            for k, p in self.phases.items()
            if p in ("rejected", "reached")
        }
        waiting = {
            builder.resolve_object(k)
            for k, s in self.deferred.items()
            if step - s < config.retry_after_steps
        }
        best: tuple[float, int] | None = None
        # the builder's candidates are never rejected; the ones to verify again are
        for nid in [*builder.target_candidates(self.target), *sorted(retry)]:
            if (nid in done and nid not in retry) or nid in waiting:
                continue
            node = builder.object_node(nid)
            if node.n_observations < config.min_target_views or (
                node.confidence < config.min_target_confidence
                and node.n_observations < config.min_target_observations
            ):
                continue  # too weak a detection to act on yet
            d = math.hypot(node.position[0] - xy[0], node.position[1] - xy[1])
            if best is None or d < best[0]:
                best = (d, nid)
        return None if best is None else best[1]
