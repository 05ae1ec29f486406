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

from pydantic import ConfigDict, Field

from strive.core._model import FrozenModel, NonNegFloat, NonNegInt, PosFloat, PosInt, UnitFloat
from strive.core.defaults import CAMERA_HEIGHT_M, SUCCESS_DISTANCE_M

__all__ = ["POLICIES", "PolicyConfig", "PolicyName"]

PolicyName = Literal["strive", "viewpoint", "frontier"]
POLICIES: tuple[PolicyName, ...] = ("strive", "viewpoint", "frontier")


class PolicyConfig(FrozenModel):
    """Parameters of :class:`~strive.policy.Navigator`.

    Each field is documented where it is declared; the descriptions are also the fields'
    ``description`` in :meth:`~pydantic.BaseModel.model_json_schema`.
    """

    model_config = ConfigDict(use_attribute_docstrings=True)

    max_steps: PosInt = 500
    """Step budget (500)."""
    success_distance_m: PosFloat = SUCCESS_DISTANCE_M
    """Success radius around the target (:data:`strive.core.defaults.SUCCESS_DISTANCE_M`,
    1.0 m); the agent aims ``approach_margin_m`` inside it."""
    approach_margin_m: NonNegFloat = 0.5
    """How far inside the success radius the agent aims (0.5 m)."""
    approach_fallback_margin_m: NonNegFloat = 0.1
    """Margin of the second, wider approach region tried when the first holds no reachable
    cell that sees the target (0.1 m)."""
    look_around_turns: NonNegInt = 12
    """Turns of the look-around on arriving at a viewpoint (12 × 30°)."""
    turn_step_rad: PosFloat = math.radians(30.0)
    """The robot's turn angle (used for planning and re-verification sampling)."""
    forward_step_m: PosFloat = 0.25
    """The robot's step length (used for planning and re-verification sampling)."""
    camera_height_m: PosFloat = CAMERA_HEIGHT_M
    """Camera height (:data:`strive.core.defaults.CAMERA_HEIGHT_M`), for re-verification views."""
    penalty_base: float = Field(default=1.1, ge=1.0)
    """Penalised distance: path distance × Π over explored viewpoints on the graph path of
    ``penalty_base · (1 + penalty_time_weight · t / T)``."""
    penalty_time_weight: NonNegFloat = 0.5
    """How the penalty per explored viewpoint grows with the share ``t / T`` of the step budget
    spent (see ``penalty_base``)."""
    time_penalty: bool = True
    """Ablation switch. False: a room's distance is the plain path distance (no penalty)."""
    room_selection: bool = True
    """Ablation switch. False: the next room is the one with the smallest (penalised)
    distance; the VLM is not asked which room to explore."""
    stay_in_room: bool = True
    """True: the room being explored is the one chosen last (at the start, the start room);
    its true frontiers are cleared, its early-stop query asked and the next room chosen
    before the agent moves on, even where a viewpoint at its border lies in the next room.
    False: the room being explored is the room of the agent's current viewpoint, so a
    border viewpoint carries the agent into the next room without a room decision."""
    verify: bool = True
    """Ablation switch for VLM target verification. False: every target detection strong
    enough to act on is approached without asking (``reverify`` is then moot). The
    ``frontier`` baseline never asks."""
    reverify: bool = True
    """Ablation switch for the second look from the re-verification viewpoint."""
    early_stop: bool = True
    """Ablation switch. True: when only inner frontiers remain in the current room the VLM is
    asked once whether to keep exploring it. False: the agent explores every inner
    frontier of the room before it moves on (no query)."""
    max_collisions_per_goal: PosInt = 4
    """Collisions before a goal is given up."""
    arrive_m: PosFloat = 0.2
    """Distance at which a navigation goal counts as reached."""
    retry_after_steps: PosInt = 25
    """A verified target that could not be reached yet is tried again after this many steps."""
    min_target_confidence: UnitFloat = 0.5
    """A target node is acted on (verified or approached) once its mean detector confidence
    reaches this or it has been detected ``min_target_observations`` times; weaker
    detections wait for more evidence. Applies to every policy."""
    min_target_observations: PosInt = 3
    """Detections that make a target node strong enough to act on whatever its confidence
    (see ``min_target_confidence``)."""
    rejected_retry_gain: UnitFloat | None = 0.15
    """A candidate that verification rejected is verified once more when its multi-view
    confidence (:func:`strive.policy.target.multi_view_confidence`) has risen by at least this
    (0.15) since the rejection: the object was found again in new frames. A second rejection
    is final; ``None`` makes the first one final."""
    min_target_views: PosInt = 2
    """Frames a target node must have been detected in before it is acted on (2): a box of
    wall or floor the detector calls a target seldom comes back at the same place."""
    blocked_radius_m: NonNegFloat = 0.15
    """Half-width of the square of cells marked blocked around a bump the map did not show
    (0.15 m)."""
    bump_probe_m: NonNegFloat = 0.2
    """How far ahead of the agent a bump is placed (0.2 m)."""
    boxed_in_m2: NonNegFloat = 1.0
    """When the cells marked blocked around bumps leave the agent less floor than this to
    reach (1.0 m²), the marks are forgotten: drift moved them onto free floor."""
    stuck_ratio: float = Field(default=0.9, gt=0.0, le=1.0)
    """A forward step that moves less than this share of ``forward_step_m`` is a collision."""
    replan_every_steps: PosInt = 8
    """Steps between replans while following a path (8)."""
    path_snap_m: NonNegFloat = 0.5
    """A navigation goal off the traversable cells snaps to one within this distance (0.5 m)."""
    viewpoint_snap_m: NonNegFloat = 0.4
    """The same for viewpoints when their distance is measured (0.4 m)."""
    frontier_snap_m: NonNegFloat = 0.3
    """The same for frontier goals when their distance is measured (0.3 m)."""
    frontier_revisit_m: NonNegFloat = 0.5
    """A frontier goal within this distance of an earlier one is not chosen again (0.5 m)."""
    closest_reachable_max_gap_m: PosFloat = 2.0
    """When nothing is reachable the agent goes to the reachable cell closest to an
    unreachable viewpoint or frontier, if that cell lies within this distance of it
    (2.0 m); see :func:`strive.policy.goals.closest_reachable_goal`."""
    frontier_candidates: PosInt = 5
    """Points per frontier cluster (nearest its centroid first) tried as a goal (5)."""
    navigate_max_steps: PosInt = 250
    """Step limit of one navigation to an exploration goal or to the re-verification viewpoint
    (250)."""
    approach_max_steps: PosInt = 150
    """Step limit of one navigation to the approach goal of a target (150)."""
    approach_retry_max_steps: PosInt = 80
    """Step limit of the one replanned approach after a failed approach (80); when it fails too,
    the target waits ``retry_after_steps``."""
    max_goal_failures: PosInt = 50
    """Failed navigations to exploration goals the episode tolerates (50); the next one ends it
    as exhausted."""
    min_view_depth_m: NonNegFloat = 0.3
    """Object points nearer the camera than this do not count when the object's box in the
    current frame is projected (0.3 m)."""
    min_view_points: PosInt = 5
    """Fewest projected object points that make a box in the current frame (5)."""
