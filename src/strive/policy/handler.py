"""Acting on a target candidate: the transitions of :mod:`strive.policy.target`'s state machine.

:class:`TargetHandler` runs, for the nearest pending candidate, the first look (VLM
verification of its latest detection), the second look (re-verification from the viewpoint of
the paper's appendix, reached by moving inside the episode loop) and the approach, and calls
STOP at the approach goal. It talks to the navigator through :class:`Host`.
"""

from __future__ import annotations

import logging
from typing import Protocol

import numpy as np

from strive.builder import SceneGraphBuilder
from strive.core.errors import NoPathError
from strive.core.graph import SceneGraph
from strive.geometry.camera import visible_box
from strive.policy.config import PolicyConfig
from strive.policy.decide import Decision, verify_target
from strive.policy.motion import Motion
from strive.policy.planner import DistanceField
from strive.policy.records import NavigationResult
from strive.policy.reverify import reverification_viewpoint
from strive.policy.target import TargetBook, approach_goal, multi_view_confidence, room_context
from strive.prompt import PromptContext
from strive.protocols import VLM

__all__ = ["Host", "TargetHandler"]

logger = logging.getLogger(__name__)


class Host(Protocol):
    """What the handler needs from the navigator."""

    builder: SceneGraphBuilder
    motion: Motion
    targets: TargetBook
    config: PolicyConfig
    result: NavigationResult
    vlm: VLM | None
    asks_vlm: bool

    def refresh(self) -> SceneGraph: ...  # pragma: no cover - protocol

    def context(self, graph: SceneGraph) -> PromptContext: ...  # pragma: no cover

    def current_room(self, graph: SceneGraph) -> int | None: ...  # pragma: no cover

    def record(self, decision: Decision) -> Decision: ...  # pragma: no cover

    def pending(self) -> int | None: ...  # pragma: no cover


class TargetHandler:
    """Verify → re-verify → approach for the host's pending targets."""

    def __init__(self, host: Host) -> None:
        self.host = host

    def handle(self) -> bool:
        """Act on pending targets until none is left; True when STOP was called."""
        h = self.host
        while (nid := h.pending()) is not None:
            h.refresh()
            phase = h.targets.phase(h.builder, nid)
            if phase == "rejected":  # found again with more confidence: one more look
                logger.info("rejected target %d found again: verifying it once more", nid)
                h.builder.unreject_object(nid)
                h.targets.retry(h.builder, nid)
                phase = "new"
            if phase == "new":
                if h.asks_vlm and not self._verify(nid, second_look=False):
                    self._reject(nid)
                    continue
                phase = "looked" if h.asks_vlm else "accepted"
                h.targets.set_phase(nid, phase)
            if phase == "looked" and h.config.reverify:
                outcome = self._second_look(nid)
                if outcome is None:
                    continue  # deferred
                if not outcome:
                    self._reject(nid)
                    continue
            h.targets.set_phase(nid, "accepted")
            if self._approach(nid):
                return True
        return False

    def _goal(self, nid: int) -> tuple[tuple[float, float], DistanceField] | None:
        h = self.host
        f = h.motion.field()
        points = h.builder.object_points(nid)
        goal = approach_goal(h.builder, points, f, h.config) if f is not None else None
        if goal is None or f is None:
            h.targets.defer(nid, h.result.steps)
            return None
        return goal, f

    def _second_look(self, nid: int) -> bool | None:
        """Go to the re-verification view and ask again; ``None`` when deferred, True when
        there is no better view than the first look (appendix rule) or the VLM accepts."""
        h = self.host
        found = self._goal(nid)
        if found is None:
            return None
        goal, f = found
        try:
            path = f.path(goal)
        except NoPathError:
            h.targets.defer(nid, h.result.steps)
            return None
        s = h.targets.sighting(h.builder, nid)
        obs = h.motion.obs
        assert obs is not None
        points = h.builder.object_points(nid)
        view = reverification_viewpoint(
            path,
            points,
            s.box if s is not None else (0, 0, 1, 1),
            intrinsics=obs.intrinsics,
            camera_height_m=h.config.camera_height_m,
            see_through=h.builder.see_through,
            spec=h.builder.spec,
        )
        if view is None:
            return True
        h.motion.navigate(view.xy, max_steps=h.config.navigate_max_steps)
        centre = points.mean(axis=0)
        h.motion.face_point((float(centre[0]), float(centre[1])))
        return self._verify(nid, second_look=True)

    def _approach(self, nid: int) -> bool:
        """Walk to the approach goal (one replan after a failure) and STOP there."""
        h = self.host
        for limit in (h.config.approach_max_steps, h.config.approach_retry_max_steps):
            found = self._goal(nid)
            if found is None:
                return False
            if h.motion.navigate(found[0], max_steps=limit) == "reached":
                h.targets.set_phase(nid, "reached")
                h.result.target_object_id = nid
                h.motion.act("stop", "stop_at_target")
                h.result.end_reason = "stop"
                return True
        h.targets.defer(nid, h.result.steps)
        return False

    def _reject(self, nid: int) -> None:
        h = self.host
        h.builder.reject_object(nid)
        node = h.builder.object_node(nid)
        h.targets.reject(nid, multi_view_confidence(node, h.targets.target))
        h.result.rejected_objects.append(nid)

    def _box_now(self, nid: int) -> tuple[int, int, int, int] | None:
        """The node's box in the latest frame: its detection there, else its projected points."""
        h = self.host
        obs = h.motion.obs
        assert obs is not None
        s = h.targets.sighting(h.builder, nid)
        if s is not None and s.step == obs.step:
            return s.box
        return visible_box(
            h.builder.object_points(nid),
            obs.intrinsics,
            obs.camera2world,
            min_depth_m=h.config.min_view_depth_m,
            min_points=h.config.min_view_points,
        )

    def _verify(self, nid: int, *, second_look: bool) -> bool:
        """Ask the VLM about ``nid``: its latest detection (first look) or the current frame
        (second look, from the re-verification viewpoint)."""
        h = self.host
        obs = h.motion.obs
        assert h.vlm is not None
        assert obs is not None
        graph = h.result.graph
        node = h.builder.object_node(nid)
        latest = h.targets.sighting(h.builder, nid)
        sighting = None if second_look else latest
        if sighting is not None:
            image, box, label, conf = (
                sighting.rgb,
                sighting.box,
                sighting.label,
                sighting.confidence,
            )
            contrast = sighting.depth_contrast_m
        else:
            box_now = self._box_now(nid)
            if box_now is None:
                if second_look:
                    logger.info("target %d not visible at re-verification", nid)
                return not second_look  # nothing to show yet: the second look decides
            image, box, label, conf = obs.rgb, box_now, node.label, node.confidence
            now = latest is not None and latest.step == obs.step
            contrast = latest.depth_contrast_m if now and latest is not None else None
        # the multi-view evidence of the node, not the one detection's score
        conf = multi_view_confidence(node, h.targets.target)
        # the room the candidate stands in (seen through a door: the next room), by the
        # agent's own room layer; the agent's room only when the layer does not place it
        room = h.current_room(graph)
        here = (
            [graph.object(o).label for o in graph.objects_of_room(room)] if room is not None else []
        )
        labels = room_context(h.builder, graph.objects, nid, fallback=here)
        decision = verify_target(
            h.vlm,
            h.context(graph),
            image=np.asarray(image),
            box_xyxy=box,
            label=label,
            object_id=nid,
            second_look=second_look,
            room_labels=labels,
            confidence=round(conf, 2),
            object_box=(node.position, node.size),
            depth_contrast_m=contrast,
        )
        return bool(h.record(decision).choice)
