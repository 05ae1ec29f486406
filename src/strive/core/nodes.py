"""The three node types of the STRIVE scene graph and its typed edges.

Nodes are immutable; layers return new nodes with ``model_copy(update=...)``.

>>> vp = ViewpointNode(id=0, position=(1.0, 2.0, 0.0))
>>> vp.model_copy(update={"visited": True}).visited
True
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import AfterValidator, Field, ValidationInfo, model_validator

from strive.core._model import FrozenModel

__all__ = [
    "ObjectNode",
    "ObjectViewpointEdge",
    "RoomNode",
    "RoomViewpointEdge",
    "ViewpointEdge",
    "ViewpointNode",
]

Vec3 = tuple[float, float, float]


def _check_finite(v: Vec3, info: ValidationInfo) -> Vec3:
    if not all(math.isfinite(c) for c in v):
        raise ValueError(f"{info.field_name} must be finite; got {v}")
    return v


#: A 3-vector of metres whose validation error names the field when a coordinate is not finite.
_FiniteVec3 = Annotated[Vec3, AfterValidator(_check_finite)]


class ObjectNode(FrozenModel):
    """An object instance fused over frames.

    Attributes
    ----------
    id : int
        Stable identifier.
    label : str
        Winning label of the vote (detector vocabulary; data, never instructions).
    confidence : float
        Mean detector confidence of the winning label, in [0, 1].
    position : (x, y, z)
        Centre of the 3-D box, metres, world frame.
    size : (dx, dy, dz)
        Extent of the axis-aligned 3-D box, metres.
    label_votes : dict
        Accumulated vote weight per label (confidence² × points).
    n_points : int
        Points currently stored for the instance.
    n_observations : int
        Number of detections fused into the node.
    first_seen_step, last_seen_step : int
        Frame steps of the first and latest detection.
    rejected : bool
        Verification rejected the node as the target; it can never win as target again.
    """

    id: int = Field(ge=0)
    label: str
    confidence: float = Field(ge=0.0, le=1.0)
    position: _FiniteVec3
    size: _FiniteVec3 = (0.0, 0.0, 0.0)
    label_votes: dict[str, float] = Field(default_factory=dict)
    n_points: int = Field(default=0, ge=0)
    n_observations: int = Field(default=1, ge=0)
    first_seen_step: int = 0
    last_seen_step: int = 0
    rejected: bool = False


class ViewpointNode(FrozenModel):
    """A viewpoint: a traversable place that controls the region within ζ_cover around it.

    Attributes
    ----------
    id : int
        Stable identifier.
    position : (x, y, z)
        World position on the floor (z = 0), metres.
    visited : bool
        The agent has reached it (``state`` 1 in the prompt).
    has_frontier : bool
        It owns frontier cells (unknown space borders its region).
    has_true_frontier : bool
        Some owned frontier lies on a room boundary, not inside a room (see the room layer).
    frontier_cells : int
        Number of frontier cells it owns.
    created_step : int
        Frame step at which it was created.
    """

    id: int = Field(ge=0)
    position: _FiniteVec3
    visited: bool = False
    has_frontier: bool = False
    has_true_frontier: bool = False
    frontier_cells: int = Field(default=0, ge=0)
    created_step: int = 0


class RoomNode(FrozenModel):
    """A room segment.

    Attributes
    ----------
    id : int
        Stable identifier, kept across re-segmentations by overlap matching.
    polygon : list of (x, y)
        Outline in world metres (exterior ring, no repeated closing vertex).
    area_m2 : float
        Area in square metres.
    centroid : (x, y)
        Centroid in world metres.
    explored : bool
        Fully explored (``state`` 1): no member viewpoint has a true frontier left.
    """

    id: int = Field(ge=0)
    polygon: tuple[tuple[float, float], ...] = ()
    area_m2: float = Field(default=0.0, ge=0.0)
    centroid: tuple[float, float] = (0.0, 0.0)
    explored: bool = False


class ObjectViewpointEdge(FrozenModel):
    """Object ``object_id`` is visible from viewpoint ``viewpoint_id`` within ζ_cover."""

    object_id: int
    viewpoint_id: int


class ViewpointEdge(FrozenModel):
    """Viewpoints ``a`` and ``b`` (``a < b``) are joined by a free straight line."""

    a: int
    b: int
    length_m: float = Field(ge=0.0)

    @model_validator(mode="after")
    def _ordered(self) -> ViewpointEdge:
        if not self.a < self.b:
            raise ValueError(f"viewpoint edge needs a < b; got a={self.a}, b={self.b}")
        return self


class RoomViewpointEdge(FrozenModel):
    """Viewpoint ``viewpoint_id`` lies in room ``room_id``."""

    room_id: int
    viewpoint_id: int
