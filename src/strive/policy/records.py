"""Typed records of an episode: the result, goals, sightings and the frozen exploration state.

:class:`ExplorationState` is immutable: goal selection returns a new state next to its goal,
so a selector is a function of what it is given (see :mod:`strive.policy.goals`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from strive.core.graph import SceneGraph

__all__ = [
    "EndReason",
    "ExplorationState",
    "Goal",
    "GoalKind",
    "NavigationResult",
    "Sighting",
]

EndReason = Literal["stop", "budget", "exhausted"]
GoalKind = Literal[
    "true_frontier",
    "inner_frontier",
    "next_room",
    "frontier_viewpoint",
    "frontier",
    "unvisited_viewpoint",
    "viewpoint",
    "closest_reachable",
]


@dataclass
class NavigationResult:
    """What one episode of a policy did.

    Attributes
    ----------
    called_stop : bool
        The agent called STOP.
    steps : int
        Actions taken (STOP included).
    end_reason : {"stop", "budget", "exhausted"}
        STOP called, step budget spent, or nothing left to explore.
    target_object_id : int or None
        The object node the agent stopped at.
    log : list of dict
        One record per action: step, action, estimated x, y, yaw, event.
    decisions : list of dict
        Every VLM decision (:class:`~strive.policy.decide.Decision` as JSON plus ``step``;
        ``room_id`` or ``object_id`` name what an early stop or a verification was about).
    vlm_calls, prompt_tokens, completion_tokens : int
        VLM accounting.
    graph : SceneGraph
        The final scene graph.
    rejected_objects : list of int
        Object nodes verification rejected, in order.
    goals : list of dict
        Every goal the selector chose, in order: ``step``, ``kind`` (:data:`GoalKind`) and
        ``viewpoint_id`` (or ``None``). A ``next_room`` goal (a move to another room) whose step
        has no ``next_room`` decision was not asked: it had one candidate room, or the policy
        does not ask (``room_selection=False``).
    """

    called_stop: bool = False
    steps: int = 0
    end_reason: EndReason = "budget"
    target_object_id: int | None = None
    log: list[dict[str, Any]] = field(default_factory=list)
    decisions: list[dict[str, Any]] = field(default_factory=list)
    vlm_calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    graph: SceneGraph = field(default_factory=SceneGraph)
    rejected_objects: list[int] = field(default_factory=list)
    goals: list[dict[str, Any]] = field(default_factory=list)


@dataclass(frozen=True)
class Goal:
    """Where the agent goes next and why (``viewpoint_id`` when the goal is a viewpoint)."""

    xy: tuple[float, float]
    kind: GoalKind
    viewpoint_id: int | None = None


@dataclass(frozen=True, eq=False)
class Sighting:
    """One detection of a target candidate: the frame, the box and what the detector said."""

    step: int
    rgb: NDArray[np.uint8]
    box: tuple[int, int, int, int]
    label: str
    confidence: float
    depth_contrast_m: float | None = None


@dataclass(frozen=True)
class ExplorationState:
    """What exploration remembers between decisions (immutable; update with :meth:`evolve`).

    Attributes
    ----------
    current_viewpoint : int or None
        The viewpoint the agent last arrived at.
    target_room : int or None
        The room the VLM chose last; its true frontiers are explored before any other room's.
    early_stopped, continue_rooms : frozenset of int
        Rooms whose early-stop query said stop / keep exploring (asked once per room).
    unreachable : frozenset of int
        Viewpoints a navigation to them failed (the planner's own "no path" is not
        remembered: it is asked again on every new map).
    frontier_goals : tuple of (x, y)
        Frontier goals already chosen (never chosen again).
    closest_reachable_goals : tuple of (x, y)
        Cells chosen as the reachable cell closest to something out of reach (never chosen
        again).
    """

    current_viewpoint: int | None = None
    target_room: int | None = None
    early_stopped: frozenset[int] = frozenset()
    continue_rooms: frozenset[int] = frozenset()
    unreachable: frozenset[int] = frozenset()
    frontier_goals: tuple[tuple[float, float], ...] = ()
    closest_reachable_goals: tuple[tuple[float, float], ...] = ()

    def evolve(self, **changes: Any) -> ExplorationState:
        """A copy with ``changes`` applied."""
        return replace(self, **changes)
