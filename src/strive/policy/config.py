"""Parameters of the navigation policies (defaults: paper and DESIGN.md §4).

Every number the policy acts on is a field here; nothing is written inline in the loop.

>>> PolicyConfig().success_distance_m
1.0
>>> PolicyConfig(max_steps=0)
Traceback (most recent call last):
...
strive.core.errors.ConfigurationError: PolicyConfig: max_steps: Input should be greater than or equal to 1 (got 0)
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from strive.core._model import FrozenModel
from strive.core.defaults import CAMERA_HEIGHT_M, SUCCESS_DISTANCE_M

__all__ = ["POLICIES", "PolicyConfig", "PolicyName"]

PolicyName = Literal["strive", "viewpoint", "frontier"]
POLICIES: tuple[PolicyName, ...] = ("strive", "viewpoint", "frontier")


class PolicyConfig(FrozenModel):
    """Parameters of :class:`~strive.policy.Navigator`.

    Attributes
    ----------
    max_steps : int
        Step budget (500).
    success_distance_m : float
        Success radius around the target (:data:`strive.core.defaults.SUCCESS_DISTANCE_M`,
        1.0 m); the agent aims ``approach_margin_m`` inside it.
    approach_margin_m : float
        How far inside the success radius the agent aims (0.5 m).
    approach_fallback_margin_m : float
        Margin of the second, wider approach region tried when the first holds no reachable
        cell that sees the target (0.1 m).
    look_around_turns : int
        Turns of the look-around on arriving at a viewpoint (12 × 30°).
    turn_step_rad, forward_step_m : float
        The robot's action sizes (used for planning and re-verification sampling).
    camera_height_m : float
        Camera height (:data:`strive.core.defaults.CAMERA_HEIGHT_M`), for re-verification views.
    penalty_base, penalty_time_weight : float
        Penalised distance: path distance × Π over explored viewpoints on the graph path of
        ``penalty_base · (1 + penalty_time_weight · t / T)``.
    time_penalty : bool
        Ablation switch. False: a room's distance is the plain path distance (no penalty).
    room_selection : bool
        Ablation switch. False: the next room is the one with the smallest (penalised)
        distance; the VLM is not asked which room to explore.
    stay_in_room : bool
        True: the room being explored is the one chosen last (at the start, the start room);
        its true frontiers are cleared, its early-stop query asked and the next room chosen
        before the agent moves on, even where a viewpoint at its border lies in the next room.
        False: the room being explored is the room of the agent's current viewpoint, so a
        border viewpoint carries the agent into the next room without a room decision.
    verify, reverify : bool
        Ablation switches for VLM target verification and for the second look from the
        re-verification viewpoint. With ``verify`` False every target detection strong enough
        to act on is approached without asking (``reverify`` is then moot). The ``frontier``
        baseline never asks.
    early_stop : bool
        Ablation switch. True: when only inner frontiers remain in the current room the VLM is
        asked once whether to keep exploring it. False: the agent explores every inner
        frontier of the room before it moves on (no query).
    max_collisions_per_goal : int
        Collisions before a goal is given up.
    arrive_m : float
        Distance at which a navigation goal counts as reached.
    retry_after_steps : int
        A verified target that could not be reached yet is tried again after this many steps.
    min_target_confidence, min_target_observations, min_target_views : float, int, int
        A target node is acted on (verified or approached) once its mean detector confidence
        reaches ``min_target_confidence`` or it has been detected ``min_target_observations``
        times; weaker detections wait for more evidence. Either way it must have been
        detected in at least ``min_target_views`` frames (2): a box of wall or floor the
        detector calls a target seldom comes back at the same place. Applies to every policy.
    blocked_radius_m : float
        Half-width of the square of cells marked blocked around a bump the map did not show
        (0.15 m).
    boxed_in_m2 : float
        When the cells marked blocked around bumps leave the agent less floor than this to
        reach (1.0 m²), the marks are forgotten: drift moved them onto free floor.
    bump_probe_m : float
        How far ahead of the agent a bump is placed (0.2 m).
    stuck_ratio : float
        A forward step that moves less than this share of ``forward_step_m`` is a collision.
    replan_every_steps : int
        Steps between replans while following a path (8).
    path_snap_m : float
        A navigation goal off the traversable cells snaps to one within this distance (0.5 m).
    viewpoint_snap_m, frontier_snap_m : float
        The same for viewpoints (0.4 m) and frontier goals (0.3 m) when their distance is
        measured.
    frontier_revisit_m : float
        A frontier goal within this distance of an earlier one is not chosen again (0.5 m).
    closest_reachable_max_gap_m : float
        When nothing is reachable the agent goes to the reachable cell closest to an
        unreachable viewpoint or frontier, if that cell lies within this distance of it
        (2.0 m); see :func:`strive.policy.goals.closest_reachable_goal`.
    frontier_candidates : int
        Points per frontier cluster (nearest its centroid first) tried as a goal (5).
    navigate_max_steps, approach_max_steps, approach_retry_max_steps : int
        Step limits of one navigation: to an exploration goal (250), to the approach goal of
        a target (150) and of the one replanned approach after a failure (80).
    max_goal_failures : int
        Failed navigations after which the episode ends as exhausted (50).
    min_view_depth_m : float
        Object points nearer the camera than this do not count when the object's box in the
        current frame is projected (0.3 m).
    min_view_points : int
        Fewest projected object points that make a box in the current frame (5).
    """

    max_steps: int = Field(default=500, ge=1)
    success_distance_m: float = Field(default=SUCCESS_DISTANCE_M, gt=0.0)
    approach_margin_m: float = Field(default=0.5, ge=0.0)
    approach_fallback_margin_m: float = Field(default=0.1, ge=0.0)
    look_around_turns: int = Field(default=12, ge=0)
    turn_step_rad: float = Field(default=math.radians(30.0), gt=0.0)
    forward_step_m: float = Field(default=0.25, gt=0.0)
    camera_height_m: float = Field(default=CAMERA_HEIGHT_M, gt=0.0)
    penalty_base: float = Field(default=1.1, ge=1.0)
    penalty_time_weight: float = Field(default=0.5, ge=0.0)
    time_penalty: bool = True
    room_selection: bool = True
    stay_in_room: bool = True
    verify: bool = True
    reverify: bool = True
    early_stop: bool = True
    max_collisions_per_goal: int = Field(default=4, ge=1)
    arrive_m: float = Field(default=0.2, gt=0.0)
    retry_after_steps: int = Field(default=25, ge=1)
    min_target_confidence: float = Field(default=0.5, ge=0.0, le=1.0)
    min_target_observations: int = Field(default=3, ge=1)
    min_target_views: int = Field(default=2, ge=1)
    blocked_radius_m: float = Field(default=0.15, ge=0.0)
    bump_probe_m: float = Field(default=0.2, ge=0.0)
    boxed_in_m2: float = Field(default=1.0, ge=0.0)
    stuck_ratio: float = Field(default=0.9, gt=0.0, le=1.0)
    replan_every_steps: int = Field(default=8, ge=1)
    path_snap_m: float = Field(default=0.5, ge=0.0)
    viewpoint_snap_m: float = Field(default=0.4, ge=0.0)
    frontier_snap_m: float = Field(default=0.3, ge=0.0)
    frontier_revisit_m: float = Field(default=0.5, ge=0.0)
    closest_reachable_max_gap_m: float = Field(default=2.0, gt=0.0)
    frontier_candidates: int = Field(default=5, ge=1)
    navigate_max_steps: int = Field(default=250, ge=1)
    approach_max_steps: int = Field(default=150, ge=1)
    approach_retry_max_steps: int = Field(default=80, ge=1)
    max_goal_failures: int = Field(default=50, ge=1)
    min_view_depth_m: float = Field(default=0.3, ge=0.0)
    min_view_points: int = Field(default=5, ge=1)
