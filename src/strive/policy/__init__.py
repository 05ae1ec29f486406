"""Navigation policies: the two-stage STRIVE policy, baselines, planning and verification.

One job per module: :mod:`~strive.policy.navigator` (the episode loop),
:mod:`~strive.policy.records` (result and state records), :mod:`~strive.policy.goals` (goal
selection per policy), :mod:`~strive.policy.target` and :mod:`~strive.policy.handler`
(verify → re-verify → approach), :mod:`~strive.policy.motion` (actions over a Robot),
:mod:`~strive.policy.decide` (the VLM decisions with repair and fallback),
:mod:`~strive.policy.distances`, :mod:`~strive.policy.planner`, :mod:`~strive.policy.reverify`
and :mod:`~strive.policy.config`.
"""

from strive.policy.config import POLICIES, PolicyConfig, PolicyName
from strive.policy.decide import (
    Decision,
    choose_next_room,
    choose_viewpoint,
    decide_early_stop,
    request_record,
    response_record,
    verify_target,
)
from strive.policy.distances import penalised_room_distances, viewpoint_distances
from strive.policy.goals import (
    FrontierGoals,
    GoalChoice,
    GoalInputs,
    GoalSelector,
    StriveGoals,
    ViewpointGoals,
    selector_for,
)
from strive.policy.history import RefreshRecord, refresh_of_step
from strive.policy.navigator import Navigator
from strive.policy.planner import DistanceField, distance_field, follow_path, path_length_m
from strive.policy.records import ExplorationState, Goal, NavigationResult, Sighting
from strive.policy.reverify import ReverificationView, reverification_viewpoint
from strive.policy.target import TargetBook, approach_goal, depth_contrast, room_context

__all__ = [
    "POLICIES",
    "Decision",
    "DistanceField",
    "ExplorationState",
    "FrontierGoals",
    "Goal",
    "GoalChoice",
    "GoalInputs",
    "GoalSelector",
    "NavigationResult",
    "Navigator",
    "PolicyConfig",
    "PolicyName",
    "RefreshRecord",
    "ReverificationView",
    "Sighting",
    "StriveGoals",
    "TargetBook",
    "ViewpointGoals",
    "approach_goal",
    "choose_next_room",
    "choose_viewpoint",
    "decide_early_stop",
    "depth_contrast",
    "distance_field",
    "follow_path",
    "path_length_m",
    "penalised_room_distances",
    "refresh_of_step",
    "request_record",
    "response_record",
    "reverification_viewpoint",
    "room_context",
    "selector_for",
    "verify_target",
    "viewpoint_distances",
]
