"""The viewpoint layer: frontier segments, frontier cliques, region centres and traversability.

Implements paper §"Viewpoint Nodes" and Alg. 1. Around the agent at ``p``:

1. the *controlled region* is the polygon of ``n_rays`` rays cast on the traversable grid up to
   ``min(ζ_cover, frontier_factor × distance to the nearest frontier)``
   (:func:`controlled_region`);
2. the known traversable space minus the controlled regions (the agent's and every existing
   viewpoint's, so that what is already controlled is not controlled twice) falls into
   connected *regions*; regions under ``min_region_area_m2`` are dropped;
3. in a region with frontiers the frontier clusters are split into edge segments
   (:func:`frontier_segments`), joined in ``G_frontier`` when mutually visible
   (:func:`frontier_visibility_graph`), and maximum cliques are removed one after another
   (:func:`strive.layers.cliques.iterative_max_cliques`); each clique yields one viewpoint
   (:func:`clique_viewpoint`);
4. a region without frontiers yields one viewpoint at its centre (:func:`region_center`);
5. a new viewpoint within ``merge_distance_m`` path distance of an existing one is merged into
   it; every frontier segment is then owned by the viewpoint that sees it within ζ_cover
   (unvisited first, then nearest), else by the nearest reachable viewpoint;
6. viewpoints are joined when the straight line between them is traversable
   (:func:`viewpoint_edges`); only pairs that can have changed are rechecked.

The stateful :class:`ViewpointLayer` keeps its state in world coordinates, so the map may grow
between calls. Rays, regions and visibility run on a ``work_resolution_m`` (0.1 m) grid derived
from the map (a coarse cell is traversable only when all its fine cells are); viewpoint
positions and edges are checked on the map's own grid.

>>> import numpy as np
>>> from shapely.geometry import Point
>>> from strive.core.grid import GridSpec
>>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(40, 40))
>>> trav = np.ones((40, 40), dtype=bool)
>>> poly = controlled_region(trav, spec, (2.0, 2.0), cover_radius_m=1.0)
>>> round(poly.area, 1), poly.contains(Point(2.0, 2.0))
(3.1, True)
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, Protocol, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field

from strive.core._model import FrozenModel
from strive.core.checks import check_array, check_int, check_option, check_positive
from strive.core.errors import InputError
from strive.core.grid import GridSpec
from strive.core.nodes import ViewpointEdge, ViewpointNode
from strive.geometry.grid import cell_to_world, cells_in_bounds, world_to_cell
from strive.geometry.raycast import free_at, lines_of_sight
from strive.layers.cliques import (
    DEFAULT_MAX_STEPS,
    clique_partition,
    overlapping_maximal_cliques,
)

if TYPE_CHECKING:
    import networkx as nx
    from shapely.geometry import Polygon

__all__ = [
    "CLIQUE_METHODS",
    "FrontierSegment",
    "ViewpointConfig",
    "ViewpointLayer",
    "ViewpointUpdate",
    "clique_viewpoint",
    "controlled_region",
    "frontier_segments",
    "frontier_visibility_graph",
    "region_center",
    "viewpoint_edges",
]

logger = logging.getLogger(__name__)

#: Side of the change-detection tiles, in map cells.
_TILE = 16

CliqueMethod = Literal["iterative", "maximal"]
#: ``"iterative"``: the paper's iterative maximum-clique partition; ``"maximal"``: one
#: viewpoint per (overlapping) maximal clique, the shortcut kept for comparison.
CLIQUE_METHODS: tuple[CliqueMethod, ...] = ("iterative", "maximal")


class _ClusterLike(Protocol):
    """Anything with frontier ``points_xy`` (N, 2), e.g. :class:`strive.mapping.FrontierCluster`."""

    @property
    def points_xy(self) -> NDArray[np.float64]: ...


# --------------------------------------------------------------------------------------------
# configuration and results


class ViewpointConfig(FrozenModel):
    """Parameters of the viewpoint layer (defaults: DESIGN.md §4 and the paper).

    Attributes
    ----------
    cover_radius_m : float
        ζ_cover, the radius a viewpoint controls (2.5 m).
    n_rays : int
        Rays cast for a controlled region (72).
    frontier_factor : float
        The controlled radius is at most this times the distance to the nearest frontier (1.2).
    merge_distance_m : float
        A new viewpoint within this path distance of an existing one is merged into it (0.945 m).
    min_region_area_m2 : float
        Regions smaller than this are dropped (0.5 m²: slivers left between ray polygons and
        walls; anything smaller lies within ζ_cover of a neighbouring viewpoint anyway).
    max_segment_length_m : float
        Frontier clusters longer than this are split into edge segments (1.0 m, a doorway).
    visibility_max_distance_m : float
        ζ_max, the depth range (5.0 m): segments farther apart are not mutually visible.
    clique_max_steps : int
        Work budget of one iterative maximum-clique partition (see
        :data:`strive.layers.cliques.DEFAULT_MAX_STEPS`).
    clique_search_radius_m : float
        Radius around a clique's mean searched for a cell that sees its members (1.5 m).
    work_resolution_m : float
        Cell size of the grid used for rays, regions and visibility (0.1 m; never finer than
        the map's own cells).
    clique_method : {"iterative", "maximal"}
        The paper's partition or the overlapping maximal cliques (for comparison only).
    """

    cover_radius_m: float = Field(default=2.5, gt=0)
    n_rays: int = Field(default=72, ge=3)
    frontier_factor: float = Field(default=1.2, gt=0)
    merge_distance_m: float = Field(default=0.945, ge=0)
    min_region_area_m2: float = Field(default=0.5, ge=0)
    max_segment_length_m: float = Field(default=1.0, gt=0)
    visibility_max_distance_m: float = Field(default=5.0, gt=0)
    clique_max_steps: int = Field(default=DEFAULT_MAX_STEPS, ge=0)
    clique_search_radius_m: float = Field(default=1.5, gt=0)
    work_resolution_m: float = Field(default=0.1, gt=0)
    clique_method: CliqueMethod = "iterative"


@dataclass(frozen=True, eq=False)
class FrontierSegment:
    """An edge segment of frontier cells.

    Attributes
    ----------
    id : int
        Index in the list it came from.
    cluster_id : int
        Index of the cluster it was split from.
    points_xy : ndarray of float64, shape (N, 2)
        World ``(x, y)`` of its cells' centres, metres.
    center_xy : (float, float)
        Mean of ``points_xy``.
    anchor_xy : (float, float)
        The member point nearest ``center_xy`` (a frontier cell; used for visibility).
    """

    id: int
    cluster_id: int
    points_xy: NDArray[np.float64]
    center_xy: tuple[float, float]
    anchor_xy: tuple[float, float]

    @property
    def size(self) -> int:
        """Number of cells."""
        return int(self.points_xy.shape[0])

    @classmethod
    def from_points(
        cls, points_xy: ArrayLike, *, id: int = 0, cluster_id: int = 0
    ) -> FrontierSegment:
        """A segment of the given world points ``(N, 2)`` (N >= 1).

        >>> FrontierSegment.from_points([[0.0, 0.0], [0.2, 0.0], [0.1, 0.0]]).anchor_xy
        (0.1, 0.0)
        """
        pts = check_array(points_xy, "points_xy", shape=(None, 2), dtype=np.float64, finite=True)
        if pts.shape[0] == 0:
            raise InputError("points_xy must hold at least one point; got none")
        return _make_segment(id, cluster_id, pts.copy())


@dataclass(frozen=True)
class ViewpointUpdate:
    """What one :meth:`ViewpointLayer.update` did.

    Attributes
    ----------
    added : tuple of int
        Ids of the viewpoints created.
    merged : tuple of int
        Ids of existing viewpoints into which a candidate was merged (one entry per merge).
    controlled_region : shapely.geometry.Polygon
        The agent's controlled region, world metres.
    n_regions : int
        Regions kept after removing the controlled regions.
    n_segments : int
        Frontier segments.
    clique_sizes : tuple of int
        Sizes of the frontier cliques that produced candidates.
    clique_exact : bool
        Every clique search finished within its budget.
    edges_checked : int
        Viewpoint pairs whose line was tested.
    graph_sizes : tuple of int
        Nodes of each region's ``G_frontier``.
    clique_steps : int
        Branch-and-bound work spent on the cliques (see :mod:`strive.layers.cliques`).
    timings_ms : dict
        Wall time of each stage, milliseconds.
    """

    added: tuple[int, ...]
    merged: tuple[int, ...]
    controlled_region: Polygon
    n_regions: int
    n_segments: int
    clique_sizes: tuple[int, ...]
    clique_exact: bool
    edges_checked: int
    graph_sizes: tuple[int, ...] = ()
    clique_steps: int = 0
    timings_ms: dict[str, float] = field(default_factory=dict)


# --------------------------------------------------------------------------------------------
# helpers


def _bool_grid(value: ArrayLike, name: str, spec: GridSpec) -> NDArray[np.bool_]:
    arr = check_array(value, name, ndim=2, dtype=bool)
    if arr.shape != spec.shape:
        raise InputError(f"{name} must have shape {spec.shape} to match spec; got {arr.shape}")
    return arr


def _xy(value: ArrayLike, name: str) -> NDArray[np.float64]:
    return check_array(value, name, shape=(2,), dtype=np.float64, finite=True)


def _fractional_cell(xy: NDArray[np.float64], spec: GridSpec) -> NDArray[np.float64]:
    """Continuous ``(row, col)`` with cell ``(r, c)``'s centre at ``(r, c)``."""
    res = spec.resolution_m
    return np.array(
        [(xy[..., 1] - spec.origin_xy[1]) / res - 0.5, (xy[..., 0] - spec.origin_xy[0]) / res - 0.5]
    ).T


def _ray_ranges(
    free: NDArray[np.bool_],
    origins: NDArray[np.float64],
    radii_cells: NDArray[np.float64],
    n_rays: int,
    *,
    step_cells: float = 0.5,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Free length of ``n_rays`` rays from each origin (V, 2), up to its radius; (V, n_rays).

    Ranges are at least half a cell so the polygon always contains its origin.
    """
    angles = 2.0 * np.pi * np.arange(n_rays) / n_rays
    v = origins.shape[0]
    if v == 0:
        return angles, np.zeros((0, n_rays))
    r_max = float(radii_cells.max())
    s = np.arange(0.0, r_max + 1e-9, step_cells)
    sin, cos = np.sin(angles), np.cos(angles)
    rr = origins[:, 0, None, None] + sin[None, :, None] * s[None, None, :]
    cc = origins[:, 1, None, None] + cos[None, :, None] * s[None, None, :]
    ok = free_at(free, np.stack([rr, cc], axis=-1))
    ok &= s[None, None, :] <= radii_cells[:, None, None] + 1e-9
    blocked = ~ok
    first = np.where(blocked.any(axis=2), blocked.argmax(axis=2), s.size)
    ranges = np.where(first > 0, s[np.maximum(first - 1, 0)], 0.0)
    ranges = np.minimum(ranges, radii_cells[:, None])
    # a hair short of the last sample, so that an end point on a cell boundary falls in the
    # free cell the sample rounded to
    return angles, np.maximum(ranges - 1e-6, 0.5 - 1e-6)


def _star_vertices(
    origin: NDArray[np.float64], angles: NDArray[np.float64], ranges: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Vertices ``(row, col)`` (fractional cells) of the ray polygon."""
    return np.stack(
        [origin[0] + np.sin(angles) * ranges, origin[1] + np.cos(angles) * ranges], axis=1
    )


def _radius_m(cover: float, nearest: float | None, factor: float) -> float:
    if nearest is None or not math.isfinite(nearest):
        return cover
    return min(cover, factor * max(nearest, 0.0))


# --------------------------------------------------------------------------------------------
# pure functions


def controlled_region(
    traversable: ArrayLike,
    spec: GridSpec,
    agent_xy: ArrayLike,
    *,
    cover_radius_m: float = 2.5,
    n_rays: int = 72,
    nearest_frontier_m: float | None = None,
    frontier_factor: float = 1.2,
) -> Polygon:
    """The region a viewpoint at ``agent_xy`` controls: a polygon of rays on the traversable grid.

    ``n_rays`` rays at angles ``2πk/n_rays`` (counter-clockwise from +x) run through traversable
    cells up to ``min(cover_radius_m, frontier_factor × nearest_frontier_m)``; the polygon joins
    their end points. Every ray is at least half a cell long, so the polygon always contains
    ``agent_xy``; its vertices lie in traversable cells (unless the agent's own cell is not).

    Parameters
    ----------
    traversable : array_like of bool, shape (H, W)
        Known traversable cells.
    spec : GridSpec
        The grid of ``traversable``.
    agent_xy : (x, y)
        Ray origin, world metres.
    cover_radius_m : float
        ζ_cover, metres.
    n_rays : int
        Number of rays (at least 3).
    nearest_frontier_m : float or None
        Distance from ``agent_xy`` to the nearest frontier, metres; ``None`` when there is none.
    frontier_factor : float
        Multiplier of ``nearest_frontier_m``.

    Returns
    -------
    shapely.geometry.Polygon
        World metres.
    """
    from shapely.geometry import Polygon

    trav = _bool_grid(traversable, "traversable", spec)
    p = _xy(agent_xy, "agent_xy")
    cover = check_positive(cover_radius_m, "cover_radius_m")
    rays = check_int(n_rays, "n_rays", minimum=3)
    factor = check_positive(frontier_factor, "frontier_factor")
    nearest = None
    if nearest_frontier_m is not None:
        nearest = check_positive(nearest_frontier_m, "nearest_frontier_m", allow_zero=True)
    radius_cells = max(_radius_m(cover, nearest, factor) / spec.resolution_m, 0.5)
    origin = _fractional_cell(p[None, :], spec)
    angles, ranges = _ray_ranges(trav, origin, np.array([radius_cells]), rays)
    res = spec.resolution_m
    r = ranges[0].copy()
    for _ in range(8):
        # a ray end on a cell boundary may fall in a blocked cell beside the one its sample
        # rounded to (rays may graze obstacle corners): pull such ends back half a cell
        verts = _star_vertices(origin[0], angles, r)
        xy = np.stack(
            [
                spec.origin_xy[0] + (verts[:, 1] + 0.5) * res,
                spec.origin_xy[1] + (verts[:, 0] + 0.5) * res,
            ],
            axis=1,
        )
        cells = world_to_cell(xy, spec)
        inb = cells_in_bounds(cells, spec)
        ok = np.zeros(r.shape, dtype=bool)
        ok[inb] = trav[cells[inb, 0], cells[inb, 1]]
        bad = ~ok & (r > 0.5)
        if not bad.any():
            break
        r[bad] = np.maximum(r[bad] - 0.5, 0.5 - 1e-6)
    poly = Polygon(xy)
    if not poly.is_valid:
        poly = poly.buffer(0)
    return poly


def frontier_segments(
    frontier: Sequence[_ClusterLike] | ArrayLike,
    spec: GridSpec,
    *,
    max_segment_length_m: float = 1.0,
) -> list[FrontierSegment]:
    """Split frontier clusters into edge segments no longer than about ``max_segment_length_m``.

    Rule: a cluster whose bounding-box diagonal ``d`` exceeds ``max_segment_length_m`` is cut
    into ``k = ceil(d / max_segment_length_m)`` segments by farthest-point seeding (the first
    seed is the cell farthest from the cluster mean, each next one the cell farthest from all
    seeds) refined by up to ten Lloyd (k-means) steps. This follows curved and L-shaped
    frontiers, gives parts of similar length, is deterministic and keeps every cell in exactly
    one segment.

    Parameters
    ----------
    frontier : sequence of FrontierCluster, or array_like of bool, shape (H, W)
        Clusters (anything with ``points_xy``), or a frontier mask which is then clustered by
        8-connectivity (:func:`strive.mapping.frontier_clusters` with no link distance).
    spec : GridSpec
        The grid (used for a mask input and for the cell size).
    max_segment_length_m : float
        Longest segment, metres.

    Returns
    -------
    list of FrontierSegment
        Ordered by cluster, then by seed.

    Examples
    --------
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(5, 40))
    >>> f = np.zeros((5, 40), dtype=bool); f[2, 5:25] = True
    >>> [s.size for s in frontier_segments(f, spec, max_segment_length_m=1.0)]
    [10, 10]
    """
    max_len = check_positive(max_segment_length_m, "max_segment_length_m")
    clusters: list[NDArray[np.float64]]
    if isinstance(frontier, np.ndarray) or (
        isinstance(frontier, list | tuple) and frontier and not hasattr(frontier[0], "points_xy")
    ):
        from strive.mapping import frontier_clusters

        mask = _bool_grid(frontier, "frontier", spec)
        clusters = [
            c.points_xy for c in frontier_clusters(mask, spec, link_distance_m=0.0, min_cells=1)
        ]
    else:
        clusters = []
        items = cast("Sequence[_ClusterLike]", frontier)
        for i, c in enumerate(items):
            pts = check_array(c.points_xy, f"frontier[{i}].points_xy", ndim=2, dtype=np.float64)
            if pts.shape[0] and pts.shape[1] != 2:
                raise InputError(f"frontier[{i}].points_xy must have shape (N, 2); got {pts.shape}")
            if pts.shape[0]:
                clusters.append(pts)
    out: list[FrontierSegment] = []
    for cid, pts in enumerate(clusters):
        for part in _split_cluster(pts, max_len):
            out.append(_make_segment(len(out), cid, part))
    return out


def _nearest_centre(pts: NDArray[np.float64], centres: NDArray[np.float64]) -> NDArray[np.intp]:
    d2 = (pts[:, None, 0] - centres[None, :, 0]) ** 2 + (pts[:, None, 1] - centres[None, :, 1]) ** 2
    out: NDArray[np.intp] = np.argmin(d2, axis=1)
    return out


def _split_cluster(pts: NDArray[np.float64], max_len: float) -> list[NDArray[np.float64]]:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    diag = float(np.hypot(*(hi - lo)))
    k = max(1, math.ceil(diag / max_len - 1e-9))
    k = min(k, pts.shape[0])
    if k == 1:
        return [pts]
    mean = pts.mean(axis=0)
    # seeds and Lloyd steps on an even subsample of at most 256 points; all points at the end
    sample = pts[:: max(1, pts.shape[0] // 256)]
    seeds = [int(np.argmax(np.hypot(*(sample - mean).T)))]
    d = np.hypot(*(sample - sample[seeds[0]]).T)
    for _ in range(k - 1):
        nxt = int(np.argmax(d))
        seeds.append(nxt)
        d = np.minimum(d, np.hypot(*(sample - sample[nxt]).T))
    centres = sample[seeds]
    owner = _nearest_centre(sample, centres)
    for _ in range(10):  # a few Lloyd (k-means) steps even the parts out
        count = np.bincount(owner, minlength=k)
        sx = np.bincount(owner, weights=sample[:, 0], minlength=k)
        sy = np.bincount(owner, weights=sample[:, 1], minlength=k)
        filled = count > 0
        centres = centres.copy()
        centres[filled] = np.stack([sx[filled], sy[filled]], axis=1) / count[filled, None]
        new_owner = _nearest_centre(sample, centres)
        if np.array_equal(new_owner, owner):
            break
        owner = new_owner
    owner = _nearest_centre(pts, centres)
    parts = [pts[owner == j] for j in range(k) if np.any(owner == j)]
    # Order the parts along the cluster's principal axis.
    centred = pts - mean
    _, vecs = np.linalg.eigh(centred.T @ centred)
    axis = vecs[:, -1]
    if axis[np.argmax(np.abs(axis))] < 0:
        axis = -axis
    parts.sort(key=lambda q: float((q.mean(axis=0) - mean) @ axis))
    return parts


def _make_segment(sid: int, cid: int, pts: NDArray[np.float64]) -> FrontierSegment:
    center = pts.mean(axis=0)
    anchor = pts[int(np.argmin(np.hypot(*(pts - center).T)))]
    return FrontierSegment(
        id=sid,
        cluster_id=cid,
        points_xy=pts,
        center_xy=(float(center[0]), float(center[1])),
        anchor_xy=(float(anchor[0]), float(anchor[1])),
    )


def _see_grid(
    see_through: NDArray[np.bool_], segments: Sequence[FrontierSegment], spec: GridSpec
) -> NDArray[np.bool_]:
    """Copy of ``see_through`` with the segments' own cells marked see-through."""
    grid = see_through.copy()
    if segments:
        cells = world_to_cell(np.concatenate([s.points_xy for s in segments]), spec)
        cells = cells[cells_in_bounds(cells, spec)]
        grid[cells[:, 0], cells[:, 1]] = True
    return grid


def frontier_visibility_graph(
    segments: Sequence[FrontierSegment],
    see_through: ArrayLike,
    spec: GridSpec,
    *,
    max_distance_m: float | None = None,
) -> nx.Graph:
    """``G_frontier``: one node per segment, an edge where two segments see each other.

    Two segments are mutually visible when the straight line between their anchor cells passes
    only through see-through cells (segment cells count as see-through) and, with
    ``max_distance_m``, their anchors are at most that far apart.

    Parameters
    ----------
    segments : sequence of FrontierSegment
    see_through : array_like of bool, shape (H, W)
        ``True`` where sight passes (known free space).
    spec : GridSpec
        The grid of ``see_through``.
    max_distance_m : float, optional
        Longest visible distance (ζ_max), metres.

    Returns
    -------
    networkx.Graph
        Nodes are the segment ids (attribute ``segment``), edges carry ``distance_m``.

    Examples
    --------
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(20, 20))
    >>> f = np.zeros((20, 20), dtype=bool); f[0, 2:6] = True; f[19, 2:6] = True
    >>> segs = frontier_segments(f, spec)
    >>> G = frontier_visibility_graph(segs, np.ones((20, 20), dtype=bool), spec)
    >>> G.number_of_nodes(), G.number_of_edges()
    (2, 1)
    """
    import networkx as nx

    see = _bool_grid(see_through, "see_through", spec)
    limit = None if max_distance_m is None else check_positive(max_distance_m, "max_distance_m")
    G = nx.Graph()
    for s in segments:
        G.add_node(s.id, segment=s)
    n = len(segments)
    if n < 2:
        return G
    anchors = np.array([s.anchor_xy for s in segments])
    ii, jj = np.triu_indices(n, k=1)
    dist = np.hypot(*(anchors[ii] - anchors[jj]).T)
    if limit is not None:
        keep = dist <= limit
        ii, jj, dist = ii[keep], jj[keep], dist[keep]
    if ii.size == 0:
        return G
    grid = _see_grid(see, segments, spec)
    cells = world_to_cell(anchors, spec)
    ok = lines_of_sight(grid, cells[ii], cells[jj])
    ids = [s.id for s in segments]
    G.add_edges_from(
        (ids[a], ids[b], {"distance_m": float(d)})
        for a, b, d in zip(ii[ok], jj[ok], dist[ok], strict=True)
    )
    return G


def clique_viewpoint(
    segments: Sequence[FrontierSegment],
    traversable: ArrayLike,
    spec: GridSpec,
    *,
    see_through: ArrayLike | None = None,
    search_radius_m: float = 1.5,
) -> tuple[int, int] | None:
    """The viewpoint cell of a frontier clique: a traversable cell that sees its members.

    The cell of the members' mean (of their centres) is used when it is traversable and sees
    every member's anchor. Otherwise, among the traversable cells within ``search_radius_m`` of
    the mean (every cell up to 400 candidates, else a regular subsample), the one that sees the
    most members wins, ties going to the one nearest the mean. With no traversable cell in that
    disc the traversable cell nearest the mean is returned.

    Parameters
    ----------
    segments : sequence of FrontierSegment
        The clique's members (at least one).
    traversable : array_like of bool, shape (H, W)
    spec : GridSpec
    see_through : array_like of bool, shape (H, W), optional
        Where sight passes; defaults to ``traversable``.
    search_radius_m : float
        Radius of the candidate disc, metres.

    Returns
    -------
    (row, col) or None
        ``None`` only when the grid has no traversable cell.

    Examples
    --------
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(20, 20))
    >>> f = np.zeros((20, 20), dtype=bool); f[0, 2:6] = True; f[19, 2:6] = True
    >>> clique_viewpoint(frontier_segments(f, spec), np.ones((20, 20), dtype=bool), spec)
    (10, 4)
    """
    trav = _bool_grid(traversable, "traversable", spec)
    see = trav if see_through is None else _bool_grid(see_through, "see_through", spec)
    radius = check_positive(search_radius_m, "search_radius_m")
    if not segments:
        raise InputError("segments must hold at least one FrontierSegment; got none")
    grid = _see_grid(see, segments, spec)
    centres = np.array([s.center_xy for s in segments])
    mean = centres.mean(axis=0)
    anchors = world_to_cell(np.array([s.anchor_xy for s in segments]), spec)
    m = len(segments)
    mc = world_to_cell(mean, spec)
    if (
        bool(cells_in_bounds(mc, spec))
        and trav[mc[0], mc[1]]
        and lines_of_sight(grid, np.repeat(mc[None], m, axis=0), anchors).all()
    ):
        return int(mc[0]), int(mc[1])
    rc = _fractional_cell(mean, spec)
    rad_c = radius / spec.resolution_m
    r0, r1 = max(0, int(rc[0] - rad_c)), min(spec.shape[0], int(rc[0] + rad_c) + 2)
    c0, c1 = max(0, int(rc[1] - rad_c)), min(spec.shape[1], int(rc[1] + rad_c) + 2)
    sub = trav[r0:r1, c0:c1]
    rr, cc = np.nonzero(sub)
    rr, cc = rr + r0, cc + c0
    d = np.hypot(rr - rc[0], cc - rc[1])
    inside = d <= rad_c
    rr, cc, d = rr[inside], cc[inside], d[inside]
    if rr.size == 0:
        all_r, all_c = np.nonzero(trav)
        if all_r.size == 0:
            return None
        k = int(np.argmin(np.hypot(all_r - rc[0], all_c - rc[1])))
        return int(all_r[k]), int(all_c[k])
    if rr.size > 400:
        stride = math.ceil(math.sqrt(rr.size / 400))
        keep = (rr % stride == 0) & (cc % stride == 0)
        keep[int(np.argmin(d))] = True
        rr, cc, d = rr[keep], cc[keep], d[keep]
    cand = np.stack([rr, cc], axis=1)
    starts = np.repeat(cand, m, axis=0)
    ends = np.tile(anchors, (cand.shape[0], 1))
    seen = lines_of_sight(grid, starts, ends).reshape(cand.shape[0], m).sum(axis=1)
    order = np.lexsort((d, -seen))
    best = cand[order[0]]
    return int(best[0]), int(best[1])


def region_center(region_mask: ArrayLike, traversable: ArrayLike) -> tuple[int, int]:
    """The cell deepest inside a region: the maximum of its distance transform.

    Ties go to the cell nearest the region's centroid, so the result is a traversable cell well
    away from walls even where the centroid itself falls in a wall.

    Parameters
    ----------
    region_mask : array_like of bool, shape (H, W)
    traversable : array_like of bool, shape (H, W)

    Returns
    -------
    (row, col)

    Raises
    ------
    InputError
        When ``region_mask & traversable`` is empty.

    Examples
    --------
    >>> m = np.zeros((7, 9), dtype=bool); m[1:6, 1:8] = True
    >>> region_center(m, np.ones((7, 9), dtype=bool))
    (3, 4)
    """
    from scipy.ndimage import distance_transform_edt

    reg = check_array(region_mask, "region_mask", ndim=2, dtype=bool)
    trav = check_array(traversable, "traversable", ndim=2, dtype=bool)
    if reg.shape != trav.shape:
        raise InputError(
            f"region_mask and traversable must have the same shape; got {reg.shape} and {trav.shape}"
        )
    m = reg & trav
    rows, cols = np.nonzero(m)
    if rows.size == 0:
        raise InputError("region_mask has no traversable cell")
    r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    crop = np.pad(m[r0:r1, c0:c1], 1)
    dt = distance_transform_edt(crop)[1:-1, 1:-1]
    best = dt.max()
    br, bc = np.nonzero(dt >= best - 1e-9)
    cr, cc = rows.mean() - r0, cols.mean() - c0
    k = int(np.argmin(np.hypot(br - cr, bc - cc)))
    return int(br[k] + r0), int(bc[k] + c0)


def viewpoint_edges(
    viewpoints: Sequence[ViewpointNode],
    traversable: ArrayLike,
    spec: GridSpec,
    *,
    pairs: Sequence[tuple[int, int]] | None = None,
) -> list[ViewpointEdge]:
    """Edges between viewpoints whose straight line is traversable.

    ``traversable`` already keeps the agent radius away from obstacles, so a free line means the
    agent can drive it. The line is sampled every half cell through cell centres (see
    :func:`strive.geometry.lines_of_sight`); a viewpoint outside the grid has no edges.

    Parameters
    ----------
    viewpoints : sequence of ViewpointNode
    traversable : array_like of bool, shape (H, W)
    spec : GridSpec
    pairs : sequence of (id, id), optional
        Only test these pairs of viewpoint ids (default: all pairs).

    Returns
    -------
    list of ViewpointEdge
        With ``a < b`` and the straight length in metres, sorted by ``(a, b)``.

    Examples
    --------
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(10, 30))
    >>> trav = np.ones((10, 30), dtype=bool); trav[:, 15] = False
    >>> vps = [ViewpointNode(id=i, position=(x, 0.5, 0.0)) for i, x in enumerate([0.5, 1.0, 2.5])]
    >>> [(e.a, e.b) for e in viewpoint_edges(vps, trav, spec)]
    [(0, 1)]
    """
    trav = _bool_grid(traversable, "traversable", spec)
    by_id = {v.id: v for v in viewpoints}
    if pairs is None:
        ids = sorted(by_id)
        todo = [(a, b) for i, a in enumerate(ids) for b in ids[i + 1 :]]
    else:
        todo = []
        for a, b in pairs:
            if a not in by_id or b not in by_id:
                raise InputError(f"pairs names unknown viewpoint ids; got ({a}, {b})")
            if a != b:
                todo.append((min(a, b), max(a, b)))
        todo = sorted(set(todo))
    if not todo:
        return []
    pa = np.array([by_id[a].position[:2] for a, _ in todo])
    pb = np.array([by_id[b].position[:2] for _, b in todo])
    ca, cb = world_to_cell(pa, spec), world_to_cell(pb, spec)
    ok = lines_of_sight(trav, ca, cb)
    length = np.hypot(*(pa - pb).T)
    return [
        ViewpointEdge(a=a, b=b, length_m=float(length[k])) for k, (a, b) in enumerate(todo) if ok[k]
    ]


# --------------------------------------------------------------------------------------------
# the stateful layer


@dataclass
class _Coarse:
    """The work grid derived from the map grid (factor ``k`` fine cells per coarse cell)."""

    k: int
    spec: GridSpec
    trav: NDArray[np.bool_]
    see: NDArray[np.bool_]


def _block_all(grid: NDArray[np.bool_], k: int) -> NDArray[np.bool_]:
    """``True`` where all ``k × k`` cells of a block are (blocks past the edge are padded False)."""
    if k == 1:
        return grid.copy()
    h, w = grid.shape
    hp, wp = -(-h // k) * k, -(-w // k) * k
    pad = np.zeros((hp, wp), dtype=bool)
    pad[:h, :w] = grid
    out = pad[0::k, 0::k].copy()
    for i in range(k):
        for j in range(k):
            if i or j:
                out &= pad[i::k, j::k]
    return out


def _los_chunked(
    free: NDArray[np.bool_],
    a: NDArray[np.int64],
    b: NDArray[np.int64],
    *,
    step_cells: float = 1.0,
    chunk: int = 64,
) -> NDArray[np.bool_]:
    """A lenient line-of-sight prefilter: samples every ``step_cells`` in length-sorted chunks
    (so short lines are not padded to the longest); ``True`` may still be blocked."""
    n = a.shape[0]
    out = np.zeros(n, dtype=bool)
    if n == 0:
        return out
    af, bf = a.astype(np.float64), b.astype(np.float64)
    length = np.hypot(*(bf - af).T)
    order = np.argsort(length)
    for lo in range(0, n, chunk):
        idx = order[lo : lo + chunk]
        k = math.ceil(float(length[idx].max()) / step_cells) + 1
        t = np.linspace(0.0, 1.0, k + 1)
        pts = af[idx, None, :] + (bf[idx] - af[idx])[:, None, :] * t[None, :, None]
        out[idx] = free_at(free, pts).all(axis=1)
    return out


def _star_windows(
    origins: NDArray[np.float64],
    angles: NDArray[np.float64],
    ranges: NDArray[np.float64],
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
    """Raster the star polygons (origin + ray end points) into square windows.

    A cell centre is inside when it lies on the origin's side of the chord joining the two rays
    around it, i.e. inside the polygon :func:`controlled_region` returns.

    Returns
    -------
    r0, c0 : ndarray of int64, shape (V,)
        Grid cell of each window's ``[0, 0]`` (may lie outside the grid).
    inside : ndarray of bool, shape (V, S, S)
    """
    v, n = ranges.shape
    rad = math.ceil(float(ranges.max())) + 1 if v else 1
    off = np.arange(-rad, rad + 1)
    base_r = np.floor(origins[:, 0]).astype(np.int64)
    base_c = np.floor(origins[:, 1]).astype(np.int64)
    dy = (base_r - origins[:, 0])[:, None, None] + off[None, :, None]
    dx = (base_c - origins[:, 1])[:, None, None] + off[None, None, :]
    dy, dx = np.broadcast_arrays(dy, dx)
    theta = np.arctan2(dy, dx)
    step = 2 * np.pi / n
    i0 = (np.floor(theta / step).astype(np.int64)) % n
    i1 = (i0 + 1) % n
    # chord end points relative to the origin, (x, y) = (col, row)
    ex = np.cos(angles)[None, :] * ranges
    ey = np.sin(angles)[None, :] * ranges
    flat0 = i0 + n * np.arange(v)[:, None, None]
    flat1 = i1 + n * np.arange(v)[:, None, None]
    x0, y0 = ex.ravel()[flat0], ey.ravel()[flat0]
    x1, y1 = ex.ravel()[flat1], ey.ravel()[flat1]
    inside = (x1 - x0) * (dy - y0) - (y1 - y0) * (dx - x0) >= -1e-9
    return base_r - rad, base_c - rad, inside


def _paste(out: NDArray[np.bool_], r0: int, c0: int, win: NDArray[np.bool_]) -> None:
    """``out[r0:, c0:] |= win`` clipped to ``out``."""
    h, w = out.shape
    sh, sw = win.shape
    a0, b0 = max(0, r0), max(0, c0)
    a1, b1 = min(h, r0 + sh), min(w, c0 + sw)
    if a1 > a0 and b1 > b0:
        out[a0:a1, b0:b1] |= win[a0 - r0 : a1 - r0, b0 - c0 : b1 - c0]


def _coarsen(
    trav: NDArray[np.bool_], see: NDArray[np.bool_], spec: GridSpec, work_res: float
) -> _Coarse:
    k = max(1, round(work_res / spec.resolution_m))
    h, w = spec.shape
    cspec = GridSpec(
        origin_xy=spec.origin_xy,
        resolution_m=spec.resolution_m * k,
        shape=(-(-h // k), -(-w // k)),
    )
    return _Coarse(k=k, spec=cspec, trav=_block_all(trav, k), see=_block_all(see, k))


class ViewpointLayer:
    """Incremental viewpoint layer (Alg. 1) with state in world coordinates.

    Parameters
    ----------
    config : ViewpointConfig, optional

    Examples
    --------
    >>> import numpy as np
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=(100, 200))
    >>> trav = np.zeros((100, 200), dtype=bool); trav[10:90, 10:190] = True
    >>> layer = ViewpointLayer()
    >>> layer.add_viewpoint((1.0, 2.5), step=0)
    0
    >>> up = layer.update(traversable=trav, frontier_clusters=[], spec=spec,
    ...                   agent_xy=(1.0, 2.5), step=1)
    >>> len(layer.nodes), len(up.added), len(layer.edges)
    (2, 1, 1)
    """

    def __init__(self, config: ViewpointConfig | None = None) -> None:
        self.config = config if config is not None else ViewpointConfig()
        self._nodes: dict[int, ViewpointNode] = {}
        self._owned: dict[int, NDArray[np.float64]] = {}
        self._edges: dict[tuple[int, int], ViewpointEdge] = {}
        self._pending: set[int] = set()
        self._next_id = 0
        self._prev_trav: NDArray[np.bool_] | None = None
        self._prev_spec: GridSpec | None = None
        self._coarse: _Coarse | None = None
        self._ctrl_cache: dict[int, tuple[float, tuple[float, float], NDArray[np.bool_]]] = {}

    # -- read access ---------------------------------------------------------------------

    @property
    def nodes(self) -> tuple[ViewpointNode, ...]:
        """Viewpoints sorted by id."""
        return tuple(self._nodes[i] for i in sorted(self._nodes))

    @property
    def edges(self) -> tuple[ViewpointEdge, ...]:
        """Viewpoint edges sorted by ``(a, b)``."""
        return tuple(self._edges[k] for k in sorted(self._edges))

    def node(self, viewpoint_id: int) -> ViewpointNode:
        """The viewpoint with this id."""
        self._check_id(viewpoint_id)
        return self._nodes[viewpoint_id]

    def frontier_points(self, viewpoint_id: int) -> NDArray[np.float64]:
        """World ``(x, y)`` of the frontier cells the viewpoint owns, shape (N, 2), a copy."""
        self._check_id(viewpoint_id)
        return self._owned.get(viewpoint_id, np.zeros((0, 2))).copy()

    def nearest_viewpoint(self, xy: ArrayLike) -> int | None:
        """Id of the viewpoint nearest ``xy`` (straight-line distance); ``None`` when empty."""
        p = _xy(xy, "xy")
        if not self._nodes:
            return None
        ids = sorted(self._nodes)
        pos = np.array([self._nodes[i].position[:2] for i in ids])
        return ids[int(np.argmin(np.hypot(*(pos - p).T)))]

    # -- mutation ------------------------------------------------------------------------

    def _check_id(self, viewpoint_id: int) -> None:
        if viewpoint_id not in self._nodes:
            raise InputError(f"viewpoint_id {viewpoint_id!r} is not a viewpoint of this layer")

    def add_viewpoint(self, xy: ArrayLike, *, step: int) -> int:
        """Add a viewpoint at ``xy`` unconditionally (e.g. the start pose); returns its id.

        Its edges are computed at the next :meth:`update`.
        """
        p = _xy(xy, "xy")
        s = check_int(step, "step")
        vid = self._next_id
        self._next_id += 1
        self._nodes[vid] = ViewpointNode(
            id=vid, position=(float(p[0]), float(p[1]), 0.0), created_step=s
        )
        self._pending.add(vid)
        return vid

    def mark_visited(self, viewpoint_id: int) -> None:
        """Mark a viewpoint as visited (``state`` 1 in the prompt)."""
        self._check_id(viewpoint_id)
        self._nodes[viewpoint_id] = self._nodes[viewpoint_id].model_copy(update={"visited": True})

    def set_true_frontier(self, flags: Mapping[int, bool]) -> None:
        """Set ``has_true_frontier`` of the given viewpoints (from the room layer)."""
        for vid in flags:
            self._check_id(vid)
        for vid, flag in flags.items():
            self._nodes[vid] = self._nodes[vid].model_copy(update={"has_true_frontier": bool(flag)})

    # -- the update ----------------------------------------------------------------------

    def update(
        self,
        *,
        traversable: ArrayLike,
        frontier_clusters: Sequence[_ClusterLike],
        spec: GridSpec,
        agent_xy: ArrayLike,
        step: int,
        see_through: ArrayLike | None = None,
    ) -> ViewpointUpdate:
        """Run Alg. 1 around ``agent_xy`` and refresh ownership and edges.

        Parameters
        ----------
        traversable : array_like of bool, shape spec.shape
            Known traversable cells (agent radius included).
        frontier_clusters : sequence of FrontierCluster
            Current frontier clusters (anything with ``points_xy`` in world metres).
        spec : GridSpec
            Grid of ``traversable``; may differ from the previous call's (the map grew).
        agent_xy : (x, y)
            Agent position, world metres.
        step : int
            Frame step, stored as ``created_step`` of new viewpoints.
        see_through : array_like of bool, shape spec.shape, optional
            Where sight passes (e.g. known free space); defaults to ``traversable``.

        Returns
        -------
        ViewpointUpdate
        """
        import time

        from scipy.ndimage import label

        cfg = self.config
        t0 = time.perf_counter()
        timings: dict[str, float] = {}

        def lap(name: str) -> None:
            nonlocal t0
            t1 = time.perf_counter()
            timings[name] = (t1 - t0) * 1e3
            t0 = t1

        trav = _bool_grid(traversable, "traversable", spec)
        see = trav if see_through is None else _bool_grid(see_through, "see_through", spec)
        p = _xy(agent_xy, "agent_xy")
        s = check_int(step, "step")
        check_option(cfg.clique_method, "clique_method", CLIQUE_METHODS)

        segments = frontier_segments(
            list(frontier_clusters), spec, max_segment_length_m=cfg.max_segment_length_m
        )
        fpts = np.concatenate([sg.points_xy for sg in segments]) if segments else np.zeros((0, 2))
        co = _coarsen(trav, see, spec, cfg.work_resolution_m)
        self._coarse = co
        cs = co.spec
        changed = self._changed_tiles(trav, spec, tile=_TILE)
        # frontier cells join the base of regions and are see-through
        fcells = world_to_cell(fpts, cs)
        fcells = fcells[cells_in_bounds(fcells, cs)]
        base = co.trav.copy()
        base[fcells[:, 0], fcells[:, 1]] = True
        see_c = co.see | co.trav
        see_c[fcells[:, 0], fcells[:, 1]] = True
        lap("prepare")

        # 1. controlled regions: the agent's and every existing viewpoint's
        ids = sorted(self._nodes)
        origins_xy = np.vstack(
            [p[None, :]] + [np.array(self._nodes[i].position[:2])[None] for i in ids]
        )
        if fpts.shape[0]:
            from scipy.spatial import cKDTree

            nearest = np.asarray(cKDTree(fpts).query(origins_xy)[0], dtype=np.float64)
            radii = np.minimum(cfg.cover_radius_m, cfg.frontier_factor * nearest)
        else:
            radii = np.full(origins_xy.shape[0], cfg.cover_radius_m)
        radii_c = np.maximum(radii / cs.resolution_m, 0.5)
        origins_c = _fractional_cell(origins_xy, cs)
        controlled = self._controlled_union(ids, origins_c, radii_c, co, changed)
        agent_poly = controlled_region(
            trav,
            spec,
            p,
            cover_radius_m=cfg.cover_radius_m,
            n_rays=cfg.n_rays,
            nearest_frontier_m=float(nearest[0]) if fpts.shape[0] else None,
            frontier_factor=cfg.frontier_factor,
        )
        lap("controlled")

        # 2. regions
        remaining = base & ~controlled
        labels, n_lab = label(remaining, structure=np.ones((3, 3), dtype=bool))
        min_cells = cfg.min_region_area_m2 / cs.cell_area_m2
        counts = np.bincount(labels.ravel(), minlength=n_lab + 1)
        kept = [i for i in range(1, n_lab + 1) if counts[i] >= min_cells]
        lap("regions")

        # 3./4. candidates
        seg_cells = world_to_cell(np.array([sg.anchor_xy for sg in segments]).reshape(-1, 2), cs)
        seg_label = np.zeros(len(segments), dtype=np.int64)
        if segments:
            inb = cells_in_bounds(seg_cells, cs)
            seg_label[inb] = labels[seg_cells[inb, 0], seg_cells[inb, 1]]
        candidates: list[tuple[int, int]] = []
        clique_sizes: list[int] = []
        graph_sizes: list[int] = []
        steps = 0
        exact = True
        for lab in kept:
            members = [sg for sg, lb in zip(segments, seg_label, strict=True) if lb == lab]
            if members:
                cs_sizes, ex, cells, used = self._frontier_candidates(members, co, see_c)
                exact &= ex
                graph_sizes.append(len(members))
                steps += used
                clique_sizes.extend(cs_sizes)
                candidates.extend(cells)
            else:
                rmask = labels == lab
                if (rmask & co.trav).any():  # a region of bare frontier cells has no centre
                    candidates.append(region_center(rmask, co.trav))
        lap("candidates")

        # 5. add with merging
        added: list[int] = []
        merged: list[int] = []
        for cell in candidates:
            xy = self._fine_xy(cell, co, trav, spec)
            if xy is None:
                continue
            into = self._merge_target(xy, co)
            if into is not None:
                merged.append(into)
                continue
            vid = self._next_id
            self._next_id += 1
            self._nodes[vid] = ViewpointNode(
                id=vid, position=(float(xy[0]), float(xy[1]), 0.0), created_step=s
            )
            self._pending.add(vid)
            added.append(vid)
        lap("merge")

        self._assign(segments, co, see_c, base)
        lap("assign")
        checked = self._update_edges(trav, spec, changed)
        lap("edges")
        return ViewpointUpdate(
            added=tuple(added),
            merged=tuple(merged),
            controlled_region=agent_poly,
            n_regions=len(kept),
            n_segments=len(segments),
            clique_sizes=tuple(clique_sizes),
            clique_exact=exact,
            graph_sizes=tuple(graph_sizes),
            clique_steps=steps,
            edges_checked=checked,
            timings_ms=timings,
        )

    # -- update steps --------------------------------------------------------------------

    def _frontier_candidates(
        self, members: list[FrontierSegment], co: _Coarse, see_c: NDArray[np.bool_]
    ) -> tuple[list[int], bool, list[tuple[int, int]], int]:
        cfg = self.config
        G = frontier_visibility_graph(
            members, see_c, co.spec, max_distance_m=cfg.visibility_max_distance_m
        )
        if cfg.clique_method == "iterative":
            part = clique_partition(G, max_steps=cfg.clique_max_steps)
            cliques, exact, used = part.cliques, part.exact, part.steps
        else:
            cliques, exact, used = overlapping_maximal_cliques(G), True, 0
        by_id = {sg.id: sg for sg in members}
        cells: list[tuple[int, int]] = []
        sizes: list[int] = []
        for c in cliques:
            segs = [by_id[i] for i in sorted(by_id) if i in c]
            cell = clique_viewpoint(
                segs,
                co.trav,
                co.spec,
                see_through=see_c,
                search_radius_m=cfg.clique_search_radius_m,
            )
            if cell is not None:
                cells.append(cell)
                sizes.append(len(c))
        return sizes, exact, cells, used

    @staticmethod
    def _fine_xy(
        cell: tuple[int, int], co: _Coarse, trav: NDArray[np.bool_], spec: GridSpec
    ) -> NDArray[np.float64] | None:
        """World xy of a traversable fine cell inside coarse ``cell`` (nearest its centre)."""
        k = co.k
        r0, c0 = cell[0] * k, cell[1] * k
        block = trav[r0 : r0 + k, c0 : c0 + k]
        rr, cc = np.nonzero(block)
        if rr.size == 0:
            return None
        mid = (k - 1) / 2.0
        j = int(np.argmin(np.hypot(rr - mid, cc - mid)))
        out: NDArray[np.float64] = cell_to_world(np.array([r0 + rr[j], c0 + cc[j]]), spec)
        return out

    def _merge_target(self, xy: NDArray[np.float64], co: _Coarse) -> int | None:
        """Existing viewpoint within ``merge_distance_m`` path distance of ``xy``, if any."""
        cfg = self.config
        limit = cfg.merge_distance_m
        if not self._nodes or limit <= 0:
            return None
        ids = sorted(self._nodes)
        pos = np.array([self._nodes[i].position[:2] for i in ids])
        d = np.hypot(*(pos - xy).T)
        near = np.flatnonzero(d <= limit)
        if near.size == 0:
            return None
        near = near[np.argsort(d[near], kind="stable")]
        cs = co.spec
        a = world_to_cell(xy, cs)
        b = world_to_cell(pos[near], cs)
        ok = lines_of_sight(co.trav, np.repeat(a[None], near.size, axis=0), b)
        if ok.any():
            return ids[int(near[int(np.argmax(ok))])]
        # geodesic within a window around xy
        from skimage.graph import MCP_Geometric

        rad = math.ceil(limit / cs.resolution_m) + 2
        r0, c0 = max(0, a[0] - rad), max(0, a[1] - rad)
        r1, c1 = min(cs.shape[0], a[0] + rad + 1), min(cs.shape[1], a[1] + rad + 1)
        win = co.trav[r0:r1, c0:c1]
        start = (int(a[0] - r0), int(a[1] - c0))
        if not (0 <= start[0] < win.shape[0] and 0 <= start[1] < win.shape[1]) or not win[start]:
            return None
        costs = np.where(win, 1.0, np.inf)
        mcp = MCP_Geometric(costs)
        cum, _ = mcp.find_costs([start])
        for j, cell in zip(near, b, strict=True):
            rr, cc = int(cell[0] - r0), int(cell[1] - c0)
            inside = 0 <= rr < win.shape[0] and 0 <= cc < win.shape[1]
            if inside and cum[rr, cc] * cs.resolution_m <= limit:
                return ids[int(j)]
        return None

    def _assign(
        self,
        segments: list[FrontierSegment],
        co: _Coarse,
        see_c: NDArray[np.bool_],
        base: NDArray[np.bool_],
    ) -> None:
        """Give every segment to the viewpoint that sees it within ζ_cover, else the nearest
        reachable one; refresh ``has_frontier`` and ``frontier_cells``."""
        from scipy.ndimage import label

        cfg = self.config
        ids = sorted(self._nodes)
        owned: dict[int, list[NDArray[np.float64]]] = {i: [] for i in ids}
        if segments and ids:
            cs = co.spec
            pos = np.array([self._nodes[i].position[:2] for i in ids])
            visited = np.array([self._nodes[i].visited for i in ids])
            anchors = np.array([sg.anchor_xy for sg in segments])
            dist = np.hypot(
                anchors[:, None, 0] - pos[None, :, 0], anchors[:, None, 1] - pos[None, :, 1]
            )
            si, vi = np.nonzero(dist <= cfg.cover_radius_m)
            sees = np.zeros(dist.shape, dtype=bool)
            if si.size:
                sa = world_to_cell(anchors[si], cs)
                va = world_to_cell(pos[vi], cs)
                sees[si, vi] = lines_of_sight(see_c, va, sa)
            comp, _ = label(base, structure=np.ones((3, 3), dtype=bool))
            vcell = world_to_cell(pos, cs)
            vin = cells_in_bounds(vcell, cs)
            vcomp = np.zeros(len(ids), dtype=np.int64)
            vcomp[vin] = comp[vcell[vin, 0], vcell[vin, 1]]
            scell = world_to_cell(anchors, cs)
            sin_ = cells_in_bounds(scell, cs)
            scomp = np.zeros(len(segments), dtype=np.int64)
            scomp[sin_] = comp[scell[sin_, 0], scell[sin_, 1]]
            big = 1e9
            for k, sg in enumerate(segments):
                # seeing: unvisited first, then nearest; else same component nearest; else nearest
                score = np.where(sees[k], dist[k] + np.where(visited, big / 2, 0.0), np.inf)
                if not np.isfinite(score).any():
                    same = (vcomp == scomp[k]) & (scomp[k] > 0)
                    score = np.where(same, dist[k], big + dist[k])
                owned[ids[int(np.argmin(score))]].append(sg.points_xy)
        self._owned = {}
        for i in ids:
            pts = np.concatenate(owned[i]) if owned[i] else np.zeros((0, 2))
            self._owned[i] = pts
            n = int(pts.shape[0])
            node = self._nodes[i]
            if node.frontier_cells != n or node.has_frontier != (n > 0):
                self._nodes[i] = node.model_copy(
                    update={"frontier_cells": n, "has_frontier": n > 0}
                )

    def _changed_tiles(
        self, trav: NDArray[np.bool_], spec: GridSpec, tile: int
    ) -> tuple[NDArray[np.bool_], GridSpec] | None:
        """Tiles (``tile`` cells a side, dilated by one) where ``trav`` differs from last call.

        ``None`` when everything must be rechecked (first call or a new cell size).
        """
        prev, pspec = self._prev_trav, self._prev_spec
        if prev is None or pspec is None or not math.isclose(pspec.resolution_m, spec.resolution_m):
            return None
        res = spec.resolution_m
        dr = round((pspec.origin_xy[1] - spec.origin_xy[1]) / res)
        dc = round((pspec.origin_xy[0] - spec.origin_xy[0]) / res)
        old = np.zeros(spec.shape, dtype=bool)
        known = np.zeros(spec.shape, dtype=bool)
        h, w = prev.shape
        r0, c0 = max(0, dr), max(0, dc)
        r1, c1 = min(spec.shape[0], dr + h), min(spec.shape[1], dc + w)
        if r1 > r0 and c1 > c0:
            old[r0:r1, c0:c1] = prev[r0 - dr : r1 - dr, c0 - dc : c1 - dc]
            known[r0:r1, c0:c1] = True
        changed = (old != trav) | (~known & trav)
        tiles = ~_block_all(~changed, tile)
        from scipy.ndimage import binary_dilation

        tiles = binary_dilation(tiles, structure=np.ones((3, 3), dtype=bool))
        tspec = GridSpec(origin_xy=spec.origin_xy, resolution_m=res * tile, shape=tiles.shape)
        return tiles, tspec

    def _controlled_union(
        self,
        ids: list[int],
        origins_c: NDArray[np.float64],
        radii_c: NDArray[np.float64],
        co: _Coarse,
        changed: tuple[NDArray[np.bool_], GridSpec] | None,
    ) -> NDArray[np.bool_]:
        """Union of the controlled regions of the agent (row 0) and viewpoints ``ids``.

        A viewpoint's raster is cached (anchored in world coordinates) and reused while its
        radius stays within half a work cell and no map change touches its window.
        """
        cs = co.spec
        res = cs.resolution_m
        need = [0]
        for j, vid in enumerate(ids, start=1):
            hit = self._ctrl_cache.get(vid)
            if hit is None or changed is None or abs(hit[0] - radii_c[j]) > 0.5:
                need.append(j)
                continue
            x0, y0 = hit[1]
            size = hit[2].shape[0] * res
            tiles, tspec = changed
            lo = world_to_cell(np.array([x0, y0]), tspec)
            hi = world_to_cell(np.array([x0 + size, y0 + size]), tspec)
            r0, c0 = max(0, int(lo[0])), max(0, int(lo[1]))
            r1, c1 = min(tiles.shape[0], int(hi[0]) + 1), min(tiles.shape[1], int(hi[1]) + 1)
            if r1 <= r0 or c1 <= c0 or tiles[r0:r1, c0:c1].any():
                need.append(j)
        angles, ranges = _ray_ranges(co.trav, origins_c[need], radii_c[need], self.config.n_rays)
        r0s, c0s, wins = _star_windows(origins_c[need], angles, ranges)
        fresh = {j: (int(r0s[k]), int(c0s[k]), wins[k]) for k, j in enumerate(need)}
        out = np.zeros(cs.shape, dtype=bool)
        cache: dict[int, tuple[float, tuple[float, float], NDArray[np.bool_]]] = {}
        for j in range(len(ids) + 1):
            if j in fresh:
                r0, c0, win = fresh[j]
                if j > 0:
                    corner = (cs.origin_xy[0] + c0 * res, cs.origin_xy[1] + r0 * res)
                    cache[ids[j - 1]] = (float(radii_c[j]), corner, win)
            else:
                rad, corner, win = self._ctrl_cache[ids[j - 1]]
                cache[ids[j - 1]] = (rad, corner, win)
                cell = world_to_cell(np.array([corner[0] + res / 2, corner[1] + res / 2]), cs)
                r0, c0 = int(cell[0]), int(cell[1])
            _paste(out, r0, c0, win)
        self._ctrl_cache = cache
        return out

    def _update_edges(
        self,
        trav: NDArray[np.bool_],
        spec: GridSpec,
        changed: tuple[NDArray[np.bool_], GridSpec] | None,
    ) -> int:
        ids = sorted(self._nodes)
        all_pairs = [(a, b) for i, a in enumerate(ids) for b in ids[i + 1 :]]
        if changed is None:
            todo = all_pairs
        else:
            tiles, tspec = changed
            todo = [pr for pr in all_pairs if pr[0] in self._pending or pr[1] in self._pending]
            rest = [
                pr for pr in all_pairs if pr[0] not in self._pending and pr[1] not in self._pending
            ]
            if rest and tiles.any():
                pa = np.array([self._nodes[a].position[:2] for a, _ in rest])
                pb = np.array([self._nodes[b].position[:2] for _, b in rest])
                ta, tb = world_to_cell(pa, tspec), world_to_cell(pb, tspec)
                # a line crossing no changed tile (and staying inside the grid) is unchanged
                clear = lines_of_sight(~tiles, ta, tb)
                todo += [pr for pr, c in zip(rest, clear, strict=True) if not c]
        found = self._edges_coarse_first(todo, trav, spec)
        for pr in todo:
            self._edges.pop(pr, None)
        for e in found:
            self._edges[(e.a, e.b)] = e
        self._pending.clear()
        self._prev_trav = trav.copy()
        self._prev_spec = spec
        return len(todo)

    def _edges_coarse_first(
        self, todo: list[tuple[int, int]], trav: NDArray[np.bool_], spec: GridSpec
    ) -> list[ViewpointEdge]:
        """Reject clearly blocked pairs on a lenient coarse grid, then test the rest exactly
        on the map grid (the result equals testing every pair on the map grid)."""
        if not todo:
            return []
        co = self._coarse
        if co is not None and co.k > 1:
            pa = np.array([self._nodes[a].position[:2] for a, _ in todo])
            pb = np.array([self._nodes[b].position[:2] for _, b in todo])
            import cv2

            # lenient on purpose: a coarse cell passes when any fine cell in it or in a
            # neighbouring block is traversable, so no line the fine test accepts is rejected
            any_c = ~_block_all(~trav, co.k)
            free_c = cv2.dilate(any_c.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool)
            ok = _los_chunked(free_c, world_to_cell(pa, co.spec), world_to_cell(pb, co.spec))
            todo = [pr for pr, k in zip(todo, ok, strict=True) if k]
        return viewpoint_edges(self.nodes, trav, spec, pairs=todo)

    def to_dict(self) -> dict[str, Any]:
        """Nodes and edges as plain data (for logging and tests)."""
        return {
            "nodes": [n.model_dump() for n in self.nodes],
            "edges": [e.model_dump() for e in self.edges],
        }
