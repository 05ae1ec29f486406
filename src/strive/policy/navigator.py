"""The episode loop of the STRIVE-family policies: perceive → refresh → target → goal → move.

* ``strive``: on arriving at a viewpoint the agent looks around (12 × 30°); the next goal comes
  from :class:`~strive.policy.goals.StriveGoals` (true frontiers of the current room, one
  early-stop query per room, the next room, leftovers). A target detection is verified by the
  VLM, re-verified from the viewpoint of the appendix, approached, and STOP is called within
  the success distance (:mod:`strive.policy.target`). A rejected target gets one more
  look when new frames raise its confidence (``rejected_retry_gain``); then it stays rejected.
* ``viewpoint``: the VLM picks among all unvisited viewpoints at every decision (the paper's
  ablation); verification as for ``strive``.
* ``frontier``: nearest frontier, no VLM; the first target detection is approached.

The navigator owns the loop and the accounting; goal selection, target handling, motion and
the VLM decisions live in their own modules, and the scene is reached through the builder's
verbs only.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence

from strive.builder import BuilderConfig, SceneGraphBuilder
from strive.core.checks import check_option
from strive.core.errors import InputError, InputTypeError
from strive.core.graph import SceneGraph
from strive.core.labels import canonical_label
from strive.core.observation import Observation
from strive.policy.config import POLICIES, PolicyConfig, PolicyName
from strive.policy.decide import Decision
from strive.policy.distances import viewpoint_distances
from strive.policy.goals import GoalChoice, GoalInputs, closest_reachable_goal, selector_for
from strive.policy.handler import TargetHandler
from strive.policy.history import RefreshRecord
from strive.policy.motion import BudgetExhausted, Motion
from strive.policy.records import ExplorationState, Goal, NavigationResult
from strive.policy.target import TargetBook
from strive.prompt import PromptContext
from strive.protocols import VLM, Detector, Robot, check_detector, check_robot, check_vlm

__all__ = ["NavigationResult", "Navigator"]

logger = logging.getLogger(__name__)


class Navigator:
    """Runs one ObjectNav episode with a STRIVE-family policy.

    Parameters
    ----------
    robot : Robot
        Observes and acts (nothing else of it is used).
    detector : Detector
        Finds objects in frames.
    vlm : VLM or None
        Answers the policy's questions (``None`` only for ``frontier``).
    target : str
        Target category: any phrase; it is canonicalised once with
        :func:`strive.core.labels.canonical_label` and matched against canonical node labels.
    policy : {"strive", "viewpoint", "frontier"}
        Which policy.
    config : PolicyConfig, optional
        Policy parameters.
    builder_config : BuilderConfig, optional
        Map and layer parameters.
    vocabulary : sequence of str
        Classes the detector is asked for (empty: everything it knows).
    """

    def __init__(
        self,
        robot: Robot,
        detector: Detector,
        vlm: VLM | None,
        *,
        target: str,
        policy: PolicyName = "strive",
        config: PolicyConfig | None = None,
        builder_config: BuilderConfig | None = None,
        vocabulary: Sequence[str] = (),
    ) -> None:
        self.robot = check_robot(robot)
        self.detector = check_detector(detector)
        self.policy: PolicyName = check_option(policy, "policy", POLICIES)
        self.selector = selector_for(self.policy)
        if self.selector.needs_vlm and vlm is None:
            raise InputError(f"policy {policy!r} needs a vlm; got None")
        self.vlm: VLM | None = check_vlm(vlm) if vlm is not None else None
        if not isinstance(target, str) or not target.strip():
            raise InputError(f"target must be a non-empty string; got {target!r}")
        self.target = canonical_label(target)
        if config is not None and not isinstance(config, PolicyConfig):
            raise InputTypeError(f"config must be a PolicyConfig; got {type(config).__name__}")
        self.config = config if config is not None else PolicyConfig()
        self.asks_vlm = self.selector.needs_vlm and self.config.verify
        self.vocabulary = tuple(vocabulary)
        self.builder = SceneGraphBuilder(builder_config)
        self.result = NavigationResult()
        self.targets = TargetBook(self.target)
        self.motion = Motion(self.robot, self.builder, self.config, self.result, self._on_frame)
        self.state = ExplorationState()
        #: One record per scene-graph refresh, in order (for pictures and replays).
        self.refreshes: list[RefreshRecord] = []
        self._handler = TargetHandler(self)
        self._trajectory: list[tuple[float, float, float]] = []
        self._turns_left = 0

    # -- perception and scene ----------------------------------------------------------------
    def _on_frame(self, obs: Observation) -> None:
        """Perceive: detect, fuse into the builder, remember target sightings."""
        dets = list(self.detector.detect(obs, vocabulary=self.vocabulary))
        update = self.builder.integrate(obs, dets)
        hits = [canonical_label(d.label) == self.target for d in dets]
        self.targets.record(obs, dets, update.objects.assignments, hits)
        p = obs.camera2world.position
        self._trajectory.append((round(p[0], 2), round(p[1], 2), 0.0))

    def refresh(self) -> SceneGraph:
        """Refresh the builder around the agent; the new graph."""
        xy, _ = self.motion.pose()
        graph = self.builder.refresh(agent_xy=xy, step=self.result.steps)
        self.result.graph = graph
        self.refreshes.append(
            RefreshRecord.from_builder(self.builder, step=self.result.steps, agent_xy=xy)
        )
        return graph

    def current_room(self, graph: SceneGraph) -> int | None:
        """The room of the current viewpoint, else the room under the agent."""
        vid = self.state.current_viewpoint
        if vid is not None and any(v.id == vid for v in graph.viewpoints):
            room = graph.room_of_viewpoint(vid)
            if room is not None:
                return room
        xy, _ = self.motion.pose()
        return self.builder.room_at(xy)

    def context(self, graph: SceneGraph) -> PromptContext:
        """Target and agent state for a VLM request."""
        xy, _ = self.motion.pose()
        return PromptContext(
            target=self.target,
            current_viewpoint_id=self.state.current_viewpoint,
            position=(round(xy[0], 2), round(xy[1], 2), 0.0),
            current_room_id=self.current_room(graph),
            trajectory=tuple(self._trajectory),
            steps_taken=min(self.result.steps, self.config.max_steps),
            max_steps=self.config.max_steps,
        )

    def record(self, decision: Decision) -> Decision:
        """Account one VLM decision in the result."""
        self.result.decisions.append(
            {"step": self.result.steps, **decision.model_dump(mode="json")}
        )
        self.result.vlm_calls += decision.calls
        self.result.prompt_tokens += decision.prompt_tokens
        self.result.completion_tokens += decision.completion_tokens
        return decision

    def pending(self) -> int | None:
        """The target candidate to act on now, if any."""
        xy, _ = self.motion.pose()
        return self.targets.pending(self.builder, xy, step=self.result.steps, config=self.config)

    # -- exploration -------------------------------------------------------------------------
    def _look_around(self, *, resume: bool = False) -> None:
        """Turn a full circle (or finish an interrupted one); a target candidate interrupts."""
        n = self._turns_left if resume else self.config.look_around_turns
        self._turns_left = self.motion.turns(n, interrupt=lambda: self.pending() is not None)

    def _next_goal(self, graph: SceneGraph) -> Goal | None:
        f = self.motion.field()
        if f is None:
            return None
        # viewpoints the field does not reach now are asked again on the next map
        dist, _ = viewpoint_distances(
            graph, f, skip=self.state.unreachable, snap_m=self.config.viewpoint_snap_m
        )
        inputs = GoalInputs(
            graph=graph,
            field=f,
            viewpoint_distances=dist,
            current_room=self.current_room(graph),
            frontier_clusters=self.builder.frontier_clusters,
            context=self.context(graph),
            steps_taken=self.result.steps,
            config=self.config,
        )
        choice = self.selector.select(inputs, self.state, self.vlm)
        if choice.goal is None:
            xy, _ = self.motion.pose()
            fallback = closest_reachable_goal(inputs, choice.state, agent_xy=xy)
            choice = GoalChoice(fallback.goal, fallback.state, choice.decisions)
        self.state = choice.state
        for d in choice.decisions:
            self.record(d)
        if choice.goal is not None:
            g = choice.goal
            self.result.goals.append(
                {"step": self.result.steps, "kind": g.kind, "viewpoint_id": g.viewpoint_id}
            )
        return choice.goal

    def _arrive(self, goal: Goal) -> None:
        """At a goal: mark its viewpoint visited (or adopt the nearest one) and look around."""
        if goal.viewpoint_id is not None:
            self.builder.visit_viewpoint(goal.viewpoint_id)
            self.state = self.state.evolve(current_viewpoint=goal.viewpoint_id)
        else:
            xy, _ = self.motion.pose()
            nearest = self.builder.nearest_viewpoint(xy)
            if nearest is not None:
                self.state = self.state.evolve(current_viewpoint=nearest)
        self._look_around()

    def _loop(self) -> None:
        failures = 0
        while True:
            graph = self.refresh()
            if self._handler.handle():
                return
            if self._turns_left > 0:
                self._look_around(resume=True)
                continue
            goal = self._next_goal(graph)
            if goal is None:
                self.result.end_reason = "exhausted"
                return
            outcome = self.motion.navigate(
                goal.xy,
                max_steps=self.config.navigate_max_steps,
                interrupt=lambda: self.pending() is not None,
            )
            if outcome == "target":
                continue
            if outcome == "failed":
                failures += 1
                if goal.viewpoint_id is not None:
                    lost = self.state.unreachable | {goal.viewpoint_id}
                    self.state = self.state.evolve(unreachable=lost)
                if failures > self.config.max_goal_failures:
                    self.result.end_reason = "exhausted"
                    return
                continue
            self._arrive(goal)

    def run(self) -> NavigationResult:
        """Run the episode until STOP, the step budget, or nothing is left to explore."""
        t0 = time.perf_counter()
        self.motion.observe()
        xy, _ = self.motion.pose()
        self.state = self.state.evolve(current_viewpoint=self.builder.start_at(xy, step=0))
        try:
            self._look_around()
            self._loop()
        except BudgetExhausted:
            self.result.end_reason = "budget"
        self.result.graph = self.builder.graph
        logger.info(
            "episode ended (%s) after %d steps in %.1f s",
            self.result.end_reason,
            self.result.steps,
            time.perf_counter() - t0,
        )
        return self.result
