"""Test maps for the viewpoint layer: rasterised floor plans and a look-around exploration.

The viewpoint benchmark, its tests and ``scripts/eval_viewpoints.py`` need realistic partially
observed maps without depending on the simulator. This module builds them from plain data:

* :func:`house_grids` rasterises a ProcTHOR house (JSON dict, ``data/procthor/FORMAT.md``) into
  a ground-truth free / traversable grid: room floor polygons, zero-thickness walls drawn one
  cell thick with door holes cut out (walls marked ``"empty": true`` are open boundaries and
  are not drawn), and floor furniture footprints (asset sizes from
  ``asset-database.json`` when given) that reach into the obstacle band 0.2–1.68 m;
* :func:`synthetic_house` draws a ``rows × cols`` grid of rectangular rooms with doors (used
  when the shared data is absent);
* :func:`look_around` marks what a 360° depth sensor of range ζ_max sees from a point (rays
  through free space; the first blocking cell is observed too);
* :func:`explore` runs a frontier exploration that teleports between viewpoints of a
  :class:`~strive.layers.viewpoints.ViewpointLayer` and records every map on the way.

None of this is a simulator: there is no camera, no motion and no noise.

>>> g = synthetic_house(rows=1, cols=2, room_m=3.0)
>>> g.spec.shape, g.n_rooms, bool(g.traversable[30, 30])
((72, 132), 2, True)
"""

from __future__ import annotations

import gzip
import json
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.core.checks import check_int, check_positive
from strive.core.errors import HouseFormatError
from strive.core.grid import GridSpec
from strive.geometry.grid import cell_to_world, world_to_cell

__all__ = [
    "ExplorationStop",
    "HouseGrids",
    "coverage_quality",
    "explore",
    "house_grids",
    "iter_houses",
    "look_around",
    "synthetic_house",
]

OBSTACLE_MIN_Z_M = 0.2
OBSTACLE_MAX_Z_M = 1.68


@dataclass(frozen=True, eq=False)
class HouseGrids:
    """Ground-truth grids of a floor plan.

    Attributes
    ----------
    spec : GridSpec
    free : ndarray of bool, shape spec.shape
        Floor inside rooms, not wall or furniture.
    traversable : ndarray of bool, shape spec.shape
        ``free`` farther than the agent radius from anything not free.
    n_rooms : int
    start_xy : (float, float)
        A traversable start position.
    """

    spec: GridSpec
    free: NDArray[np.bool_]
    traversable: NDArray[np.bool_]
    n_rooms: int
    start_xy: tuple[float, float]


def _finish(
    spec: GridSpec,
    inside: NDArray[np.bool_],
    obstacle: NDArray[np.bool_],
    n_rooms: int,
    start: tuple[float, float] | None,
    agent_radius_m: float,
) -> HouseGrids:
    from scipy.ndimage import distance_transform_edt

    free = inside & ~obstacle
    clearance = distance_transform_edt(free) * spec.resolution_m
    trav = free & (clearance > agent_radius_m)
    rows, cols = np.nonzero(trav)
    if rows.size == 0:
        raise HouseFormatError("house has no traversable floor at this resolution")
    want = start if start is not None else tuple(cell_to_world([rows[0], cols[0]], spec))
    cells = np.stack([rows, cols], axis=1)
    c = world_to_cell(np.array(want), spec)
    k = int(np.argmin(np.hypot(*(cells - c).T)))
    sx, sy = cell_to_world(cells[k], spec)
    return HouseGrids(
        spec=spec,
        free=free,
        traversable=trav,
        n_rooms=n_rooms,
        start_xy=(float(sx), float(sy)),
    )


def _draw_segment(grid: NDArray[np.bool_], spec: GridSpec, a: Any, b: Any) -> None:
    from skimage.draw import line

    ca, cb = world_to_cell(np.array([a, b], dtype=float), spec)
    rr, cc = line(int(ca[0]), int(ca[1]), int(cb[0]), int(cb[1]))
    ok = (rr >= 0) & (rr < spec.shape[0]) & (cc >= 0) & (cc < spec.shape[1])
    grid[rr[ok], cc[ok]] = True


def _fill_polygon(grid: NDArray[np.bool_], spec: GridSpec, xy: NDArray[np.float64]) -> None:
    from skimage.draw import polygon

    res = spec.resolution_m
    rows = (xy[:, 1] - spec.origin_xy[1]) / res - 0.5
    cols = (xy[:, 0] - spec.origin_xy[0]) / res - 0.5
    rr, cc = polygon(rows, cols, shape=spec.shape)
    grid[rr, cc] = True


def house_grids(
    house: Mapping[str, Any],
    *,
    resolution_m: float = 0.05,
    agent_radius_m: float = 0.18,
    assets: Mapping[str, Any] | None = None,
    margin_m: float = 0.5,
) -> HouseGrids:
    """Rasterise a ProcTHOR house into ground-truth free and traversable grids.

    Parameters
    ----------
    house : mapping
        One house (a line of the ProcTHOR JSON Lines files).
    resolution_m : float
        Cell size, metres.
    agent_radius_m : float
        Clearance from walls and furniture for ``traversable``, metres.
    assets : mapping, optional
        ``asset-database.json`` content; without it furniture is left out.
    margin_m : float
        Border around the house, metres.

    Returns
    -------
    HouseGrids
    """
    res = check_positive(resolution_m, "resolution_m")
    try:
        polys = [
            np.array([(p["x"], p["z"]) for p in r["floorPolygon"]], dtype=float)
            for r in house["rooms"]
        ]
    except (KeyError, TypeError) as exc:
        raise HouseFormatError(f"house rooms lack floorPolygon x/z: {exc}") from exc
    allp = np.concatenate(polys)
    lo = allp.min(axis=0) - margin_m
    hi = allp.max(axis=0) + margin_m
    shape = (math.ceil((hi[1] - lo[1]) / res), math.ceil((hi[0] - lo[0]) / res))
    spec = GridSpec(origin_xy=(float(lo[0]), float(lo[1])), resolution_m=res, shape=shape)
    inside = np.zeros(shape, dtype=bool)
    for poly in polys:
        _fill_polygon(inside, spec, poly)
    obstacle = np.zeros(shape, dtype=bool)
    walls: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    for w in house.get("walls", []):
        if w.get("empty"):
            continue  # an open boundary between two rooms (ProcTHOR ``"empty": true``)
        pts: list[tuple[float, float]] = []
        for q in w["polygon"]:
            xz = (float(q["x"]), float(q["z"]))
            if xz not in pts:
                pts.append(xz)
        if len(pts) < 2:
            continue
        a, b = np.array(pts[0]), np.array(pts[1])
        walls[w["id"]] = (a, b)
        _draw_segment(obstacle, spec, a, b)
    for d in house.get("doors", []):
        wall = walls.get(d.get("wall0", ""))
        if wall is None or d.get("room0") == d.get("room1"):
            continue
        a, b = wall
        length = float(np.hypot(*(b - a)))
        if length <= 0:
            continue
        u = (b - a) / length
        h0, h1 = float(d["holePolygon"][0]["x"]), float(d["holePolygon"][1]["x"])
        t = np.arange(min(h0, h1), max(h0, h1), res / 2)
        cells = world_to_cell(a[None, :] + t[:, None] * u[None, :], spec)
        ok = (cells[:, 0] >= 0) & (cells[:, 0] < shape[0]) & (cells[:, 1] >= 0)
        ok &= cells[:, 1] < shape[1]
        obstacle[cells[ok, 0], cells[ok, 1]] = False
    if assets is not None:
        sizes = {a["assetId"]: a["boundingBox"] for group in assets.values() for a in group}
        for o in house.get("objects", []):
            bb = sizes.get(o.get("assetId", ""))
            if bb is None:
                continue
            y, h = float(o["position"]["y"]), float(bb["y"])
            if y + h / 2 < OBSTACLE_MIN_Z_M or y - h / 2 > OBSTACLE_MAX_Z_M:
                continue
            yaw = math.radians(float(o["rotation"]["y"]))
            cx, cz = float(o["position"]["x"]), float(o["position"]["z"])
            hx, hz = float(bb["x"]) / 2, float(bb["z"]) / 2
            # Unity yaw turns clockwise seen from above: local +z -> (sin θ, cos θ)
            ex = np.array([math.cos(yaw), -math.sin(yaw)])
            ez = np.array([math.sin(yaw), math.cos(yaw)])
            corners = np.array(
                [
                    np.array([cx, cz]) + sx * hx * ex + sz * hz * ez
                    for sx, sz in ((-1, -1), (1, -1), (1, 1), (-1, 1))
                ]
            )
            _fill_polygon(obstacle, spec, corners)
    start = None
    agent = house.get("metadata", {}).get("agent", {}).get("position")
    if agent is not None:
        start = (float(agent["x"]), float(agent["z"]))
    return _finish(spec, inside, obstacle, len(polys), start, agent_radius_m)


def synthetic_house(
    *,
    rows: int = 2,
    cols: int = 5,
    room_m: float = 4.0,
    door_m: float = 0.9,
    resolution_m: float = 0.05,
    agent_radius_m: float = 0.18,
) -> HouseGrids:
    """A ``rows × cols`` grid of square rooms of side ``room_m`` with a door in every inner wall.

    Doors sit at the middle of each shared wall; there is no furniture. The start is the centre
    of the first room.
    """
    nr = check_int(rows, "rows", minimum=1)
    nc = check_int(cols, "cols", minimum=1)
    side = check_positive(room_m, "room_m")
    res = check_positive(resolution_m, "resolution_m")
    margin = 0.3
    shape = (math.ceil((nr * side + 2 * margin) / res), math.ceil((nc * side + 2 * margin) / res))
    spec = GridSpec(origin_xy=(-margin, -margin), resolution_m=res, shape=shape)
    inside = np.zeros(shape, dtype=bool)
    _fill_polygon(
        inside, spec, np.array([(0, 0), (nc * side, 0), (nc * side, nr * side), (0, nr * side)])
    )
    obstacle = np.zeros(shape, dtype=bool)
    half = door_m / 2
    for i in range(nr + 1):
        y = i * side
        for j in range(nc):
            x0, x1 = j * side, (j + 1) * side
            if 0 < i < nr:
                mid = (x0 + x1) / 2
                _draw_segment(obstacle, spec, (x0, y), (mid - half, y))
                _draw_segment(obstacle, spec, (mid + half, y), (x1, y))
            else:
                _draw_segment(obstacle, spec, (x0, y), (x1, y))
    for j in range(nc + 1):
        x = j * side
        for i in range(nr):
            y0, y1 = i * side, (i + 1) * side
            if 0 < j < nc:
                mid = (y0 + y1) / 2
                _draw_segment(obstacle, spec, (x, y0), (x, mid - half))
                _draw_segment(obstacle, spec, (x, mid + half), (x, y1))
            else:
                _draw_segment(obstacle, spec, (x, y0), (x, y1))
    return _finish(spec, inside, obstacle, nr * nc, (side / 2, side / 2), agent_radius_m)


def iter_houses(path: str | Path) -> Iterator[dict[str, Any]]:
    """Houses of a ProcTHOR ``*.jsonl.gz`` (or plain ``.jsonl``) file, one dict per line."""
    p = Path(path)
    opener: Callable[..., Any] = gzip.open if p.suffix == ".gz" else open
    with opener(p, "rt", encoding="utf-8") as fh:
        for i, line in enumerate(fh):
            try:
                yield json.loads(line)
            except json.JSONDecodeError as exc:
                raise HouseFormatError(f"{p}: line {i + 1} is not JSON: {exc}") from exc


def look_around(
    free: NDArray[np.bool_],
    spec: GridSpec,
    xy: tuple[float, float],
    *,
    max_range_m: float = 5.0,
    n_rays: int = 720,
) -> NDArray[np.bool_]:
    """Cells a 360° sensor at ``xy`` observes: rays through ``free`` up to ``max_range_m``.

    Each ray marks the free cells it crosses and the first non-free cell that stops it.
    """
    res = spec.resolution_m
    origin = np.array(
        [(xy[1] - spec.origin_xy[1]) / res - 0.5, (xy[0] - spec.origin_xy[0]) / res - 0.5]
    )
    angles = 2 * np.pi * np.arange(n_rays) / n_rays
    s = np.arange(0.0, max_range_m / res, 0.5)
    rr = np.rint(origin[0] + np.sin(angles)[:, None] * s[None, :]).astype(np.int64)
    cc = np.rint(origin[1] + np.cos(angles)[:, None] * s[None, :]).astype(np.int64)
    h, w = free.shape
    inside = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
    ok = np.zeros(rr.shape, dtype=bool)
    ok[inside] = free[rr[inside], cc[inside]]
    blocked = ~ok
    first = np.where(blocked.any(axis=1), blocked.argmax(axis=1), s.size - 1)
    upto = np.arange(s.size)[None, :] <= first[:, None]
    sel = upto & inside
    out = np.zeros(free.shape, dtype=bool)
    out[rr[sel], cc[sel]] = True
    return out


@dataclass(frozen=True, eq=False)
class ExplorationStop:
    """One stop of :func:`explore`: the map the layer saw and where the agent stood."""

    step: int
    agent_xy: tuple[float, float]
    observed: NDArray[np.bool_]
    traversable: NDArray[np.bool_]
    see_through: NDArray[np.bool_]
    frontier_clusters: list[Any]
    spec: GridSpec | None = None


def explore(
    grids: HouseGrids,
    layer: Any,
    *,
    max_stops: int = 40,
    max_range_m: float = 5.0,
    on_stop: Callable[[ExplorationStop], None] | None = None,
) -> list[ExplorationStop]:
    """Explore a house with ``layer`` (a ViewpointLayer): look around, update, go to the
    nearest unvisited viewpoint with frontier (path distance), repeat.

    Returns the stops (maps as the layer saw them, before its update); the layer holds the
    final viewpoints. Stops early when no unvisited viewpoint with frontier is reachable.
    """
    from skimage.graph import MCP_Geometric

    from strive.mapping import frontier_clusters, frontier_mask

    spec = grids.spec
    observed = np.zeros(spec.shape, dtype=bool)
    xy = grids.start_xy
    stops: list[ExplorationStop] = []
    arrived = layer.add_viewpoint(xy, step=0) if not layer.nodes else layer.nearest_viewpoint(xy)
    for step in range(max_stops):
        if arrived is not None:
            layer.mark_visited(arrived)
        observed |= look_around(grids.free, spec, xy, max_range_m=max_range_m)
        trav = grids.traversable & observed
        see = grids.free & observed
        front = frontier_mask(trav, observed)
        clusters = frontier_clusters(front, spec, exclude_xy=xy)
        stop = ExplorationStop(step, xy, observed.copy(), trav, see, clusters, spec)
        stops.append(stop)
        if on_stop is not None:
            on_stop(stop)
        layer.update(
            traversable=trav,
            frontier_clusters=clusters,
            spec=spec,
            agent_xy=xy,
            step=step,
            see_through=see,
        )
        targets = [n for n in layer.nodes if not n.visited and n.has_frontier]
        if not targets:
            break
        start = world_to_cell(np.array(xy), spec)
        mcp = MCP_Geometric(np.where(trav, 1.0, np.inf))
        cost, _ = mcp.find_costs([tuple(int(v) for v in start)])
        best, best_d = None, math.inf
        for n in targets:
            c = world_to_cell(np.array(n.position[:2]), spec)
            d = float(cost[c[0], c[1]])
            if d < best_d:
                best, best_d = n, d
        if best is None:
            break
        arrived = best.id
        xy = (best.position[0], best.position[1])
    return stops


def coverage_quality(
    layer: Any,
    observed: NDArray[np.bool_],
    free: NDArray[np.bool_],
    spec: GridSpec,
    *,
    cover_radius_m: float = 2.5,
) -> dict[str, float]:
    """Share of the explored free area within ζ_cover and line of sight of some viewpoint,
    and viewpoints per 100 m² of explored free area."""
    known = observed & free
    covered = np.zeros(spec.shape, dtype=bool)
    for n in layer.nodes:
        covered |= look_around(
            known, spec, (n.position[0], n.position[1]), max_range_m=cover_radius_m, n_rays=360
        )
    area = float(known.sum()) * spec.cell_area_m2
    share = float((covered & known).sum()) / max(int(known.sum()), 1)
    n_vp = len(layer.nodes)
    return {
        "explored_free_m2": area,
        "covered_share": share,
        "viewpoints": float(n_vp),
        "viewpoints_per_100m2": 100.0 * n_vp / area if area > 0 else 0.0,
    }
