"""One incremental update that composes the map and the three layers.

``observation + detections -> updated SceneGraph``. The policy, notebooks and other navigation
stacks all enter through :class:`SceneGraphBuilder`; each layer stays usable on its own
(``builder.map``, ``builder.viewpoints``, ``builder.objects``, ``builder.rooms``).

A policy talks to the builder only, through its verbs: :meth:`~SceneGraphBuilder.start_at`,
:meth:`~SceneGraphBuilder.visit_viewpoint`, :meth:`~SceneGraphBuilder.nearest_viewpoint`,
:meth:`~SceneGraphBuilder.room_at` / :meth:`~SceneGraphBuilder.rooms_at`,
:meth:`~SceneGraphBuilder.target_candidates`, :meth:`~SceneGraphBuilder.object_node`,
:meth:`~SceneGraphBuilder.object_points`, :meth:`~SceneGraphBuilder.reject_object`,
:meth:`~SceneGraphBuilder.same_object` and the read-only map views
(:attr:`~SceneGraphBuilder.spec`, :attr:`~SceneGraphBuilder.traversable`,
:attr:`~SceneGraphBuilder.see_through`, :attr:`~SceneGraphBuilder.frontier_clusters`).

Per frame, :meth:`SceneGraphBuilder.integrate` fuses depth into the 2.5-D map and detections
into the object layer (cheap). :meth:`SceneGraphBuilder.refresh` runs the viewpoint selection
(Alg. 1) around the agent, re-segments rooms, classifies frontiers as true or inner and links
the layers — the paper does this each time the agent reaches a viewpoint.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from strive.core._model import FrozenModel
from strive.core.checks import check_array, check_instance
from strive.core.errors import InputTypeError
from strive.core.graph import SceneGraph
from strive.core.grid import GridSpec
from strive.core.labels import canonical_label
from strive.core.nodes import ObjectNode
from strive.core.observation import Observation
from strive.geometry.grid import cells_in_bounds, world_to_cell
from strive.layers.objects import ObjectConfig, ObjectLayer, ObjectUpdate, object_viewpoint_edges
from strive.layers.rooms import RoomLayer, RoomParams, RoomSegmentation
from strive.layers.viewpoints import ViewpointConfig, ViewpointLayer, ViewpointUpdate
from strive.mapping import FrontierCluster, MapConfig, MapUpdate, OccupancyMap
from strive.protocols import Detection

__all__ = ["BuilderConfig", "FrameUpdate", "RefreshResult", "SceneGraphBuilder"]

logger = logging.getLogger(__name__)


class BuilderConfig(FrozenModel):
    """Parameters of every part of the scene-graph builder (defaults: DESIGN.md §4).

    Attributes
    ----------
    map, viewpoints, objects, rooms : configs
        Per-layer parameters.
    frontier_exclude_m : float
        Frontier cells this close to the agent are ignored (0.945 m).
    frontier_link_m : float
        Frontier cells this close join one cluster (0.3 m).
    min_frontier_cells : int
        Smaller frontier clusters are ignored.
    """

    map: MapConfig = Field(default_factory=MapConfig)
    viewpoints: ViewpointConfig = Field(default_factory=ViewpointConfig)
    objects: ObjectConfig = Field(default_factory=ObjectConfig)
    rooms: RoomParams = Field(default_factory=RoomParams)
    frontier_exclude_m: float = Field(default=0.945, ge=0.0)
    frontier_link_m: float = Field(default=0.3, ge=0.0)
    min_frontier_cells: int = Field(default=3, ge=1)


@dataclass(frozen=True)
class FrameUpdate:
    """What :meth:`SceneGraphBuilder.integrate` did with one frame."""

    map: MapUpdate
    objects: ObjectUpdate


@dataclass(frozen=True, eq=False)
class RefreshResult:
    """What :meth:`SceneGraphBuilder.refresh` produced."""

    graph: SceneGraph
    """The new scene graph."""
    viewpoints: ViewpointUpdate
    """The viewpoint layer's report."""
    rooms: RoomSegmentation
    """The room segmentation of the current map."""
    frontier_clusters: list[FrontierCluster]
    """Frontier clusters of the current map (agent neighbourhood excluded)."""
    true_clusters: NDArray[np.bool_]
    """Per cluster, whether it is a true frontier (room boundary) rather than an inner one."""


class SceneGraphBuilder:
    """Builds the STRIVE scene graph incrementally from posed RGB-D frames and detections.

    Parameters
    ----------
    config : BuilderConfig, optional
        Parameters of the map and the layers.
    center_xy : (float, float)
        Where the map starts (it grows as needed).
    """

    def __init__(
        self, config: BuilderConfig | None = None, *, center_xy: tuple[float, float] = (0.0, 0.0)
    ) -> None:
        self.config = config if config is not None else BuilderConfig()
        if not isinstance(self.config, BuilderConfig):
            raise InputTypeError(f"config must be a BuilderConfig; got {type(config).__name__}")
        self.map = OccupancyMap(self.config.map, center_xy=center_xy)
        self.viewpoints = ViewpointLayer(self.config.viewpoints)
        self.objects = ObjectLayer(self.config.objects)
        self.rooms = RoomLayer(self.config.rooms)
        self._graph = SceneGraph()
        self._last: RefreshResult | None = None
        self._step = 0

    @property
    def graph(self) -> SceneGraph:
        """The scene graph of the latest :meth:`refresh`."""
        return self._graph

    @property
    def last_refresh(self) -> RefreshResult | None:
        """The latest :meth:`refresh` result, if any."""
        return self._last

    def integrate(
        self, observation: Observation, detections: Sequence[Detection] = ()
    ) -> FrameUpdate:
        """Fuse one frame: depth into the map, detections into the object layer."""
        check_instance(observation, "observation", Observation)
        map_update = self.map.integrate(observation)
        obj_update = self.objects.integrate(observation, list(detections))
        self._step = max(self._step, observation.step)
        return FrameUpdate(map=map_update, objects=obj_update)

    def refresh(self, *, agent_xy: tuple[float, float], step: int | None = None) -> SceneGraph:
        """Update viewpoints (Alg. 1 around ``agent_xy``), rooms and all edges; new graph."""
        return self.refresh_full(agent_xy=agent_xy, step=step).graph

    def refresh_full(
        self, *, agent_xy: tuple[float, float], step: int | None = None
    ) -> RefreshResult:
        """Like :meth:`refresh`, returning every intermediate result."""
        cfg = self.config
        step = self._step if step is None else step
        m = self.map
        spec = m.spec
        traversable = m.traversable
        clusters = m.frontier_clusters(
            exclude_xy=agent_xy,
            exclude_radius_m=cfg.frontier_exclude_m,
            link_distance_m=cfg.frontier_link_m,
            min_cells=cfg.min_frontier_cells,
        )
        see_through = ~m.obstacle
        vp_update = self.viewpoints.update(
            traversable=traversable,
            frontier_clusters=clusters,
            spec=spec,
            agent_xy=agent_xy,
            step=step,
            see_through=see_through,
        )
        seg = self.rooms.update(
            wall_evidence=m.wall_evidence,
            observed=m.observed,
            obstacle=m.obstacle,
            free=m.free,
            spec=spec,
        )
        true_clusters = np.array(
            [self.rooms.classify_frontier(c.points_xy) == "true" for c in clusters], dtype=bool
        )
        flags = self._true_frontier_flags(clusters, true_clusters)
        self.viewpoints.set_true_frontier(flags)
        vps = self.viewpoints.nodes
        rooms, room_edges = self.rooms.nodes(vps, flags)
        objects = self.objects.nodes
        ov_edges = object_viewpoint_edges(
            objects, vps, see_through, spec, cover_radius_m=cfg.viewpoints.cover_radius_m
        )
        graph = SceneGraph(
            objects=tuple(sorted(objects, key=lambda n: n.id)),
            viewpoints=tuple(sorted(vps, key=lambda n: n.id)),
            rooms=tuple(sorted(rooms, key=lambda n: n.id)),
            object_viewpoint_edges=ov_edges,
            viewpoint_edges=self.viewpoints.edges,
            room_viewpoint_edges=room_edges,
            step=step,
        )
        self._graph = graph
        self._last = RefreshResult(
            graph=graph,
            viewpoints=vp_update,
            rooms=seg,
            frontier_clusters=clusters,
            true_clusters=true_clusters,
        )
        return self._last

    # -- verbs for a policy ---------------------------------------------------------------
    @property
    def spec(self) -> GridSpec:
        """The map's current grid (it grows as frames arrive)."""
        return self.map.spec

    @property
    def traversable(self) -> NDArray[np.bool_]:
        """Cells the agent may stand on (read-only)."""
        return self.map.traversable

    @property
    def see_through(self) -> NDArray[np.bool_]:
        """Cells a line of sight may cross: every cell the map does not call an obstacle."""
        out: NDArray[np.bool_] = ~self.map.obstacle
        return out

    @property
    def frontier_clusters(self) -> list[FrontierCluster]:
        """Frontier clusters of the latest :meth:`refresh` (empty before the first)."""
        return [] if self._last is None else list(self._last.frontier_clusters)

    def start_at(self, xy: ArrayLike, *, step: int = 0) -> int:
        """Add the start pose as a visited viewpoint; returns its id."""
        vid = self.viewpoints.add_viewpoint(xy, step=step)
        self.viewpoints.mark_visited(vid)
        return vid

    def visit_viewpoint(self, viewpoint_id: int) -> None:
        """Mark a viewpoint as visited (``state`` 1 in the prompt)."""
        self.viewpoints.mark_visited(viewpoint_id)

    def nearest_viewpoint(self, xy: ArrayLike) -> int | None:
        """The viewpoint nearest ``xy`` (straight line); ``None`` without viewpoints."""
        return self.viewpoints.nearest_viewpoint(xy)

    def room_at(self, xy: ArrayLike) -> int | None:
        """The room id at world ``(x, y)`` by the latest segmentation, or ``None``."""
        return self.rooms.room_at(xy)

    def rooms_at(self, points_xy: ArrayLike) -> NDArray[np.int64]:
        """Room id at each world point, shape (N,); 0 outside every room (or before a refresh)."""
        pts = check_array(points_xy, "points_xy", ndim=2, dtype=np.float64)
        out = np.zeros(pts.shape[0], dtype=np.int64)
        seg = None if self._last is None else self._last.rooms
        if seg is None or pts.shape[0] == 0:
            return out
        cells = world_to_cell(pts[:, :2], seg.spec)
        ok = cells_in_bounds(cells, seg.spec)
        out[ok] = seg.labels[cells[ok, 0], cells[ok, 1]]
        return out

    def target_candidates(self, label: str) -> list[int]:
        """Non-rejected object nodes whose canonical label is that of ``label``."""
        return self.objects.candidates(canonical_label(label))

    def resolve_object(self, object_id: int) -> int:
        """The node that now holds ``object_id`` (itself unless merged away)."""
        return self.objects.resolve(object_id)

    def same_object(self, a: int, b: int) -> bool:
        """Whether two object ids now name one node (after merges)."""
        return self.objects.resolve(a) == self.objects.resolve(b)

    def object_node(self, object_id: int) -> ObjectNode:
        """The node holding ``object_id``."""
        return self.objects.node(self.objects.resolve(object_id))

    def object_points(self, object_id: int) -> NDArray[np.float64]:
        """A copy of the points of the node holding ``object_id``, shape (N, 3), metres."""
        return self.objects.points(self.objects.resolve(object_id))

    def reject_object(self, object_id: int) -> int:
        """Mark the node holding ``object_id`` as not the target (sticky); returns its id."""
        return self.objects.reject(self.objects.resolve(object_id)).id

    def unreject_object(self, object_id: int) -> int:
        """Clear the rejection of the node holding ``object_id``; returns its id."""
        return self.objects.unreject(self.objects.resolve(object_id)).id

    def _true_frontier_flags(
        self, clusters: Sequence[FrontierCluster], true_clusters: NDArray[np.bool_]
    ) -> dict[int, bool]:
        """Per viewpoint: does any frontier cell it owns belong to a true frontier cluster?"""
        spec = self.map.spec
        label = np.full(spec.shape, -1, dtype=np.int32)
        for i, c in enumerate(clusters):
            label[c.cells[:, 0], c.cells[:, 1]] = i
        flags: dict[int, bool] = {}
        for vp in self.viewpoints.nodes:
            pts = self.viewpoints.frontier_points(vp.id)
            if pts.shape[0] == 0:
                flags[vp.id] = False
                continue
            cells = world_to_cell(pts, spec)
            inside = cells_in_bounds(cells, spec)
            ids = label[cells[inside, 0], cells[inside, 1]]
            ids = ids[ids >= 0]
            flags[vp.id] = bool(ids.size and true_clusters[np.unique(ids)].any())
        return flags
