"""Accuracy of the room segmentation on the shared ProcTHOR houses (Bormann protocol).

Each house is rasterised into an occupancy map at 0.05 m: walls are 0.1 m thick occupied strips
centred on ProcTHOR's zero-thickness walls, door and doorway holes are cut open, every cell
inside a room polygon is free, everything outside is unknown. With ``furniture=True`` the
footprints of floor-standing objects (asset bounding box rotated by the yaw; Objaverse assets,
which have no size, are skipped) are occupied too. The ground truth is the room polygons
restricted to the free cells of that map.

Scores (Bormann et al., "Room segmentation: survey, implementation, and analysis", 2016):
per ground-truth room *recall* = its largest overlap with one segment / its area; per segment
*precision* = its largest overlap with one room / its area; unweighted means over rooms and
segments; regions of <= 100 cells are ignored. Also a matched-IoU F1: segments and rooms are
matched one to one when IoU > 0.5 (then unique), F1 = 2·matches / (rooms + segments).

Run ``python scripts/eval_rooms.py`` for the table in ``docs/rooms.md``.
"""

from __future__ import annotations

import gzip
import json
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from strive.core.errors import FileFormatError, HouseFormatError
from strive.core.grid import GridSpec
from strive.geometry.grid import resample_to_grid

__all__ = [
    "HOUSE_FILES",
    "ROSE2_FULL",
    "ROSE2_MAPS",
    "RasterHouse",
    "RobotMap",
    "SyntheticFloor",
    "agent_map_scores",
    "evaluate",
    "evaluate_maps",
    "iter_houses",
    "load_assets",
    "load_rose2",
    "perturb",
    "rasterize_house",
    "reference_labels",
    "robot_maps_dir",
    "run",
    "score_segmentation",
    "shared_data_dir",
    "synthetic_office",
    "synthetic_wing_floor",
]

#: The three house files of the shared data, by short name.
HOUSE_FILES: dict[str, str] = {
    "2to3rooms": "houses/procthor-2to3rooms.jsonl.gz",
    "multiroom": "houses/procthor-multiroom.jsonl.gz",
    "objaverse": "houses/procthor-multiroom-objaverse.jsonl.gz",
}


def shared_data_dir() -> Path:
    """``$STRIVE_SHARED/data/procthor``, else ``shared/data/procthor`` in the nearest folder
    above the repository that has one (``<repo>/../shared`` in a checkout beside it)."""
    env = os.environ.get("STRIVE_SHARED")
    if env:
        return Path(env) / "data" / "procthor"
    repo = Path(__file__).resolve().parents[3]
    for up in repo.parents:
        cand = up / "shared" / "data" / "procthor"
        if cand.is_dir():
            return cand
    return repo.parent / "shared" / "data" / "procthor"


@dataclass(frozen=True)
class RasterHouse:
    """One house as an occupancy map with its ground-truth rooms.

    Attributes
    ----------
    occupied, free : ndarray of bool, shape spec.shape
        Occupancy (unknown = neither).
    gt_labels : ndarray of int32, shape spec.shape
        Ground-truth room index + 1 on free cells, 0 elsewhere.
    spec : GridSpec
        The grid (world x = Unity x, world y = Unity z).
    """

    occupied: NDArray[np.bool_]
    free: NDArray[np.bool_]
    gt_labels: NDArray[np.int32]
    spec: GridSpec


def load_assets(
    path: str | os.PathLike[str] | None = None,
) -> dict[str, tuple[float, float, float]]:
    """``assetId -> (size_x, size_y, size_z)`` in the asset's own frame (y up), metres."""
    p = Path(path) if path is not None else shared_data_dir() / "asset-database.json"
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise FileFormatError(f"{p}: cannot read the asset database: {exc}") from exc
    out: dict[str, tuple[float, float, float]] = {}
    for assets in data.values():
        for a in assets:
            bb = a["boundingBox"]
            out[a["assetId"]] = (float(bb["x"]), float(bb["y"]), float(bb["z"]))
    return out


def iter_houses(
    path: str | os.PathLike[str], *, limit: int | None = None
) -> Iterator[dict[str, Any]]:
    """Houses (parsed JSON) of one ``*.jsonl.gz`` file."""
    with gzip.open(path, "rt", encoding="utf-8") as fh:
        for i, line in enumerate(fh):
            if limit is not None and i >= limit:
                return
            yield json.loads(line)


def _segment_of(wall: dict[str, Any]) -> tuple[tuple[float, float], tuple[float, float]]:
    pts: list[tuple[float, float]] = []
    for q in wall["polygon"]:
        xy = (float(q["x"]), float(q["z"]))
        if not any(math.isclose(xy[0], a) and math.isclose(xy[1], b) for a, b in pts):
            pts.append(xy)
    if len(pts) != 2:
        raise HouseFormatError(
            f"wall {wall.get('id')!r}: expected 2 distinct floor points, got {len(pts)}"
        )
    return pts[0], pts[1]


def _strip(
    p0: NDArray[np.float64], p1: NDArray[np.float64], half_w: float, spec: GridSpec
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Cells whose centres lie within ``half_w`` of the segment p0-p1 (axis-aligned or not)."""
    from skimage.draw import polygon as fill

    d = p1 - p0
    n = float(np.hypot(*d))
    if n == 0:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    t = d / n
    nrm = np.array([-t[1], t[0]]) * half_w
    corners = np.stack([p0 + nrm, p1 + nrm, p1 - nrm, p0 - nrm])
    res = spec.resolution_m
    cols = (corners[:, 0] - spec.origin_xy[0]) / res - 0.5
    rows = (corners[:, 1] - spec.origin_xy[1]) / res - 0.5
    rr, cc = fill(rows, cols, shape=spec.shape)
    return rr, cc


def rasterize_house(
    house: dict[str, Any],
    assets: dict[str, tuple[float, float, float]],
    *,
    resolution_m: float = 0.05,
    furniture: bool = False,
    wall_thickness_m: float = 0.1,
    margin_m: float = 0.5,
) -> RasterHouse:
    """Rasterise one ProcTHOR house into an occupancy map and ground-truth room labels.

    Walls are occupied strips along their segments, cut open at the doors' holes (and, with
    ``furniture``, floor-standing footprints are occupied); the other cells whose centres lie in
    a room's floor polygon are free, everything else is unknown. The ground truth is the room
    index + 1 on the free cells.

    Parameters
    ----------
    house : dict
        One parsed house.
    assets : dict
        Footprints from :func:`load_assets`.
    resolution_m : float
        Cell size, metres.
    furniture : bool
        Mark floor-standing object footprints occupied.
    wall_thickness_m : float
        Thickness of the occupied wall strips, metres.
    margin_m : float
        Unknown border around the house, metres.

    Returns
    -------
    RasterHouse
    """
    from shapely.geometry import Polygon

    from strive.geometry.polygons import polygon_to_mask

    try:
        rooms = house["rooms"]
        polys = [
            Polygon([(float(q["x"]), float(q["z"])) for q in r["floorPolygon"]]) for r in rooms
        ]
        walls = {w["id"]: w for w in house["walls"]}
    except (KeyError, TypeError, ValueError) as exc:
        raise HouseFormatError(f"house is missing rooms or walls: {exc}") from exc
    xs = [c for p in polys for c in p.bounds[0::2]]
    ys = [c for p in polys for c in p.bounds[1::2]]
    x0, y0 = min(xs) - margin_m, min(ys) - margin_m
    w = int(math.ceil((max(xs) + margin_m - x0) / resolution_m))
    h = int(math.ceil((max(ys) + margin_m - y0) / resolution_m))
    spec = GridSpec(origin_xy=(x0, y0), resolution_m=resolution_m, shape=(h, w))
    inside = np.zeros(spec.shape, dtype=np.int32)
    for i, p in enumerate(polys):
        inside[polygon_to_mask(p, spec)] = i + 1
    occupied = np.zeros(spec.shape, dtype=bool)
    half = wall_thickness_m / 2
    for wall in walls.values():
        a, b = _segment_of(wall)
        rr, cc = _strip(np.array(a), np.array(b), half, spec)
        occupied[rr, cc] = True
    for door in house.get("doors", []):
        w0 = walls.get(door["wall0"])
        if w0 is None:
            raise HouseFormatError(f"door {door.get('id')!r}: wall0 {door['wall0']!r} not in walls")
        s0, s1 = _segment_of(w0)
        p0, p1 = np.array(s0), np.array(s1)
        t = (p1 - p0) / np.hypot(*(p1 - p0))
        lo, hi = float(door["holePolygon"][0]["x"]), float(door["holePolygon"][1]["x"])
        rr, cc = _strip(p0 + t * lo, p0 + t * hi, half + resolution_m, spec)
        occupied[rr, cc] = False
    if furniture:
        for obj in house.get("objects", []):
            size = assets.get(obj.get("assetId", ""))
            if size is None:
                continue
            sx, sy, sz = size
            bottom = float(obj["position"]["y"]) - sy / 2
            if bottom > 0.1:  # hung on a wall (paintings, shelves), not a floor footprint
                continue
            yaw = math.radians(float(obj["rotation"]["y"]))
            cx, cz = float(obj["position"]["x"]), float(obj["position"]["z"])
            # Unity yaw turns clockwise seen from above; local +z points to (sin, cos).
            ex = np.array([math.cos(yaw), -math.sin(yaw)]) * sx / 2
            ez = np.array([math.sin(yaw), math.cos(yaw)]) * sz / 2
            c = np.array([cx, cz])
            corners = np.stack([c + ex + ez, c - ex + ez, c - ex - ez, c + ex - ez])
            from skimage.draw import polygon as fill

            cols = (corners[:, 0] - x0) / resolution_m - 0.5
            rows = (corners[:, 1] - y0) / resolution_m - 0.5
            rr, cc = fill(rows, cols, shape=spec.shape)
            occupied[rr, cc] = True
    free = (inside > 0) & ~occupied
    gt = np.where(free, inside, 0).astype(np.int32)
    return RasterHouse(occupied=occupied, free=free, gt_labels=gt, spec=spec)


def score_segmentation(
    pred_labels: NDArray[np.integer[Any]],
    gt_labels: NDArray[np.integer[Any]],
    *,
    min_region_px: int = 100,
) -> dict[str, float]:
    """Bormann recall/precision and one-to-one matched-IoU F1 of one segmentation.

    The evaluation domain is the ground-truth room cells (``gt_labels > 0``): a segment's size,
    its overlaps and its IoUs count only its cells inside ground-truth rooms (free space the
    annotators left unlabelled does not count against it). Regions of at most
    ``min_region_px`` cells *in that domain* are dropped, ground-truth rooms and segments alike,
    before anything is scored.

    Parameters
    ----------
    pred_labels, gt_labels : ndarray of int, same shape
        0 = none.
    min_region_px : int
        Regions of at most this many cells are ignored.

    Returns
    -------
    dict
        ``recall`` (mean over rooms of the largest share of the room inside one segment),
        ``precision`` (mean over segments of the largest share of the segment inside one room),
        ``f1`` (2·matches / (rooms + segments), a match being a room–segment pair with
        IoU > 0.5), ``n_gt``, ``n_pred``, ``matches``.

    Examples
    --------
    >>> gt = np.repeat([1, 2], 200).reshape(20, 20)
    >>> score_segmentation(gt * 3, gt)
    {'recall': 1.0, 'precision': 1.0, 'f1': 1.0, 'n_gt': 2, 'n_pred': 2, 'matches': 2}
    """
    g = np.asarray(gt_labels).astype(np.int64)
    p = np.where(g > 0, np.asarray(pred_labels).astype(np.int64), 0)
    if p.shape != g.shape:
        raise ValueError(f"label shapes differ: {p.shape} vs {g.shape}")
    pa = np.bincount(p.ravel())
    ga = np.bincount(g.ravel())
    p_ok = pa > min_region_px
    g_ok = ga > min_region_px
    p_ok[0] = g_ok[0] = False
    p_ids = np.flatnonzero(p_ok)
    g_ids = np.flatnonzero(g_ok)
    width = int(p.max()) + 1
    both = (p > 0) & (g > 0)
    codes, counts = np.unique(g[both] * width + p[both], return_counts=True)
    gi, pi = codes // width, codes % width
    keep = g_ok[gi] & p_ok[pi]
    gi, pi, counts = gi[keep], pi[keep], counts[keep]
    best_g = np.zeros(ga.size)
    best_p = np.zeros(pa.size)
    np.maximum.at(best_g, gi, counts)
    np.maximum.at(best_p, pi, counts)
    iou = counts / (ga[gi] + pa[pi] - counts)
    matches = int(np.count_nonzero(iou > 0.5))
    recall = float(np.mean(best_g[g_ids] / ga[g_ids])) if g_ids.size else 1.0
    precision = float(np.mean(best_p[p_ids] / pa[p_ids])) if p_ids.size else 1.0
    denom = len(g_ids) + len(p_ids)
    f1 = 2 * matches / denom if denom else 1.0
    return {
        "recall": recall,
        "precision": precision,
        "f1": f1,
        "n_gt": len(g_ids),
        "n_pred": len(p_ids),
        "matches": matches,
    }


def evaluate(
    files: Sequence[str] = tuple(HOUSE_FILES),
    *,
    furniture: bool = False,
    limit: int | None = None,
    params: Any = None,
) -> dict[str, Any]:
    """Score :func:`strive.layers.rooms.segment_occupancy` over the shared houses.

    Returns
    -------
    dict
        ``{"houses", "recall", "precision", "f1", "per_file": {name: {...}}}`` (means over houses
        of the per-house scores).
    """
    from strive.layers.rooms import segment_occupancy

    root = shared_data_dir()
    assets = load_assets(root / "asset-database.json")
    rows: dict[str, list[dict[str, float]]] = {}
    for name in files:
        rows[name] = []
        for house in iter_houses(root / HOUSE_FILES[name], limit=limit):
            r = rasterize_house(house, assets, furniture=furniture)
            seg = segment_occupancy(r.occupied, r.free, r.spec, params=params)
            rows[name].append(score_segmentation(seg.labels, r.gt_labels))

    def mean(rs: list[dict[str, float]]) -> dict[str, float]:
        return {
            "houses": len(rs),
            "recall": float(np.mean([x["recall"] for x in rs])),
            "precision": float(np.mean([x["precision"] for x in rs])),
            "f1": float(np.mean([x["f1"] for x in rs])),
        }

    all_rows = [x for rs in rows.values() for x in rs]
    out: dict[str, Any] = mean(all_rows)
    out["per_file"] = {k: mean(v) for k, v in rows.items() if v}
    return out


def run(*, quick: bool = False) -> dict[str, Any]:
    """Accuracy entry (bare and furnished maps); ``quick`` scores 5 houses per file."""
    limit = 5 if quick else None
    return {
        "bare": evaluate(furniture=False, limit=limit),
        "furnished": evaluate(furniture=True, limit=limit),
    }


# --------------------------------------------------------------------------- real robot maps

#: The ROSE² development maps (``../shared/data/robot_maps``): ``name -> (folder, m/px)``. The
#: resolutions are the registration-derived figure (g4s_y2) and the estimates of that folder's
#: FORMAT.md; the maps carry no metadata of their own.
ROSE2_MAPS: dict[str, tuple[str, float]] = {
    "g4s_y2": ("rose2/full_maps/g4s_y2", 0.036),
    "map17": ("rose2/full_maps/map17", 0.05),
    "map_with_clutter": ("rose2/full_maps/map_with_clutter", 0.03),
    "photo_2020-01-08": ("rose2/full_maps/photo_2020-01-08_09-53-31", 0.04),
    "cartesium-demo4": ("rose2/full_maps/ubremen-cartesium-demo4", 0.041),
    **{
        f"incremental-map{i}": (f"rose2/incremental_ubremen_cartesium/map{i}", 0.05)
        for i in range(3, 18)
    },
}

#: The five full maps (the incremental ones are partial maps of one building).
ROSE2_FULL = ("g4s_y2", "map17", "map_with_clutter", "photo_2020-01-08", "cartesium-demo4")


def robot_maps_dir() -> Path:
    """``$STRIVE_SHARED/data/robot_maps`` or ``<repo>/../shared/data/robot_maps``."""
    return shared_data_dir().parent / "robot_maps"


@dataclass(frozen=True)
class RobotMap:
    """One real robot map with its ground truth (strive orientation, row 0 = smallest y).

    Attributes
    ----------
    name : str
    occupied, free : ndarray of bool
        As :func:`strive.io.occupancy.load_occupancy_map` reads ``derived_map.png``.
    gt_labels : ndarray of int32
        ``derived_labels.png`` flipped the same way (0 = not a room).
    spec : GridSpec
    """

    name: str
    occupied: NDArray[np.bool_]
    free: NDArray[np.bool_]
    gt_labels: NDArray[np.int32]
    spec: GridSpec


def load_rose2(names: Sequence[str] | None = None) -> list[RobotMap]:
    """The ROSE² development maps (all 20 by default), read as a robot map file is read."""
    import cv2

    from strive.io.occupancy import load_occupancy_map

    root = robot_maps_dir()
    out = []
    for name in names if names is not None else tuple(ROSE2_MAPS):
        folder, res = ROSE2_MAPS[name]
        d = root / folder
        grid = load_occupancy_map(d / "derived_map.png", resolution_m=res)
        gt = cv2.imread(str(d / "derived_labels.png"), cv2.IMREAD_UNCHANGED)
        if gt is None or gt.shape != grid.spec.shape:
            raise FileFormatError(f"{d / 'derived_labels.png'}: missing or not the map's shape")
        out.append(
            RobotMap(
                name=name,
                occupied=grid.occupied,
                free=grid.free,
                gt_labels=np.ascontiguousarray(gt[::-1]).astype(np.int32),
                spec=grid.spec,
            )
        )
    return out


def reference_labels(
    occupied: NDArray[np.bool_],
    free: NDArray[np.bool_],
    spec: GridSpec,
    *,
    erode_m: float = 0.5,
    min_seed_m2: float = 0.25,
) -> NDArray[np.int32]:
    """The plain morphological pass: erosion seeds + watershed of the distance transform.

    Free cells farther than ``erode_m`` from every non-free cell (a Euclidean distance
    transform thresholded: an erosion with a disc) split into components; those of at least
    ``min_seed_m2`` are the seeds, and a watershed of the negated distance floods the free
    space from them. No wall model, no merges, no furniture rule: the reference that
    ``strive bench rooms`` times and ``scripts/eval_rooms.py`` scores.
    """
    import cv2

    from strive.layers.rooms import _flood

    space = free & ~occupied
    pad = np.zeros((space.shape[0] + 2, space.shape[1] + 2), np.uint8)
    pad[1:-1, 1:-1] = space
    dist = cv2.distanceTransform(pad, cv2.DIST_L2, cv2.DIST_MASK_5)[1:-1, 1:-1]
    core = (dist > erode_m / spec.resolution_m).view(np.uint8)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(core, connectivity=8)
    ok = stats[:, cv2.CC_STAT_AREA] >= min_seed_m2 / spec.cell_area_m2
    ok[0] = False
    lut = np.zeros(n, np.int32)
    lut[ok] = np.arange(1, int(ok.sum()) + 1, dtype=np.int32)
    seeds = lut[np.asarray(lab, dtype=np.intp)]
    return _flood(seeds, np.floor(dist).astype(np.float32), space)


def evaluate_maps(maps: Sequence[Any], segment: Any, *, per_map: bool = False) -> dict[str, Any]:
    """Score ``segment(occupied, free, spec) -> labels`` on maps with ``gt_labels``.

    Returns the unweighted means over maps of recall, precision and F1 (``maps``), and with
    ``per_map`` the per-map rows.
    """
    rows = []
    for m in maps:
        labels = segment(m.occupied, m.free, m.spec)
        row: dict[str, Any] = score_segmentation(labels, m.gt_labels)
        row["name"] = getattr(m, "name", "")
        rows.append(row)
    out: dict[str, Any] = {
        "maps": len(rows),
        "recall": float(np.mean([r["recall"] for r in rows])) if rows else float("nan"),
        "precision": float(np.mean([r["precision"] for r in rows])) if rows else float("nan"),
        "f1": float(np.mean([r["f1"] for r in rows])) if rows else float("nan"),
    }
    if per_map:
        out["per_map"] = rows
    return out


# --------------------------------------------------------------------------- synthetic floors


@dataclass(frozen=True)
class SyntheticFloor:
    """A synthetic office floor as a robot map image would show it.

    Attributes
    ----------
    image : ndarray of uint8, shape (H, W)
        254 free, 0 occupied, 205 unknown; grey levels in between where anti-aliased.
    gt_labels : ndarray of int32, shape (H, W)
        Offices 1..N, the corridor N + 1, 0 elsewhere (walls, outside).
    resolution_m : float
    """

    image: NDArray[np.uint8]
    gt_labels: NDArray[np.int32]
    resolution_m: float


def synthetic_office(
    rng: np.random.Generator,
    *,
    resolution_m: float = 0.05,
    rooms_per_side: int = 6,
    wall_m: float = 0.1,
    door_m: float = 0.9,
    corridor_m: float = 1.6,
    antialias: bool = False,
) -> SyntheticFloor:
    """Offices of 3–4.5 m × 3.5–5 m on both sides of a corridor, one door each.

    With ``antialias`` the floor is drawn at 4× the resolution at a random sub-pixel offset and
    downsampled by area averaging, so wall edges (and walls thinner than two pixels entirely)
    come out grey, as in a floor plan exported with anti-aliasing.
    """
    import cv2

    ss = 4 if antialias else 1
    px = resolution_m / ss
    depth = float(rng.uniform(3.5, 5.0))
    widths = rng.uniform(3.0, 4.5, size=rooms_per_side)
    length = float(widths.sum()) + wall_m * (rooms_per_side + 1)
    margin = 1.0
    off = rng.uniform(0.0, resolution_m, size=2) if antialias else np.zeros(2)
    height_m = 2 * depth + corridor_m + 3 * wall_m
    shape = (
        int(np.ceil((height_m + 2 * margin) / resolution_m)) * ss,
        int(np.ceil((length + 2 * margin) / resolution_m)) * ss,
    )
    img = np.full(shape, 205, np.uint8)
    gt = np.zeros(shape, np.int32)

    def rect(x0: float, y0: float, x1: float, y1: float) -> tuple[slice, slice]:
        c0 = int(round((x0 + margin + off[0]) / px))
        c1 = int(round((x1 + margin + off[0]) / px))
        r0 = int(round((y0 + margin + off[1]) / px))
        r1 = int(round((y1 + margin + off[1]) / px))
        return slice(r0, r1), slice(c0, c1)

    img[rect(0, 0, length, height_m)] = 0
    y_c0 = depth + 2 * wall_m
    y_c1 = y_c0 + corridor_m
    corridor = 2 * rooms_per_side + 1
    img[rect(wall_m, y_c0, length - wall_m, y_c1)] = 254
    gt[rect(wall_m, y_c0, length - wall_m, y_c1)] = corridor
    label = 0
    for side, (ya, yb) in enumerate(((wall_m, wall_m + depth), (y_c1 + wall_m, height_m - wall_m))):
        x = wall_m
        for w in widths if side == 0 else widths[::-1]:
            label += 1
            img[rect(x, ya, x + w, yb)] = 254
            gt[rect(x, ya, x + w, yb)] = label
            d0 = x + float(rng.uniform(0.2, w - door_m - 0.2))
            if side == 0:
                img[rect(d0, yb, d0 + door_m, y_c0)] = 254
            else:
                img[rect(d0, y_c1, d0 + door_m, ya)] = 254
            x += w + wall_m
    if ss > 1:
        h, w_ = shape[0] // ss, shape[1] // ss
        img = np.asarray(cv2.resize(img, (w_, h), interpolation=cv2.INTER_AREA), np.uint8)
        gt = np.ascontiguousarray(gt[ss // 2 :: ss, ss // 2 :: ss][:h, :w_])
    return SyntheticFloor(image=img, gt_labels=gt, resolution_m=resolution_m)


def synthetic_wing_floor(
    rng: np.random.Generator,
    *,
    resolution_m: float = 0.05,
    furnished: bool = False,
    outside: int = 0,
) -> SyntheticFloor:
    """An L-shaped office floor: two corridor wings with rooms on both sides, about 40 rooms.

    The corridor (1.6–2.6 m wide, one room in the ground truth) runs along the top wing and down
    the left wing; offices 2.5–5 m wide (one in seven 7–10 m, a lab) and 4–6.5 m deep line both
    sides of each wing, each with one 0.8–1.2 m door to the corridor; walls are 0.15 m. With
    ``furnished`` every office gets 2–5 tables or cabinets of 0.5–1.6 m × 0.5–1.6 m at least
    0.1 m from its walls (they may touch each other) and up to 7 chairs of 0.3 m: the furniture
    of a furnished floor plan drawn in black. ``outside`` is the grey value around the building
    (0 black, as many floor plans draw it, or 205 unknown). Free pixels are 254.
    """
    res = resolution_m

    def px(m: float) -> int:
        return int(round(m / res))

    shape = (px(60.0), px(70.0))
    img = np.full(shape, outside, np.uint8)
    gt = np.zeros(shape, np.int32)
    wall = 0.15
    cw = float(rng.uniform(1.6, 2.6))
    depth = float(rng.uniform(4.0, 6.5))
    m0 = 2.0
    ya0 = m0 + depth + 2 * wall  # the top wing: y in [ya0, ya1], x from xb0 to xa1
    ya1 = ya0 + cw
    xb0 = m0 + depth + 2 * wall  # the left wing: x in [xb0, xb1], y from ya1 to yb1
    xb1 = xb0 + cw
    xa1, yb1 = 62.0, 56.0
    img[px(m0) : px(ya1 + 2 * wall + depth), px(m0) : px(xa1)] = 0
    img[px(m0) : px(yb1), px(m0) : px(xb1 + 2 * wall + depth)] = 0
    rooms: list[tuple[slice, slice]] = []
    doors: list[tuple[slice, slice]] = []

    def row(
        lo: float, hi: float, a0: float, a1: float, along_x: bool, door: tuple[float, float]
    ) -> None:
        x = lo
        while x < hi - 2.5:
            w = float(rng.uniform(7.0, 10.0) if rng.random() < 1 / 7 else rng.uniform(2.5, 5.0))
            w = min(w, hi - x)
            dw = float(rng.uniform(0.8, 1.2))
            d0 = x + float(rng.uniform(0.3, max(0.31, w - dw - 0.3)))
            if along_x:
                rooms.append((slice(px(a0), px(a1)), slice(px(x), px(x + w))))
                doors.append((slice(px(door[0]), px(door[1])), slice(px(d0), px(d0 + dw))))
            else:
                rooms.append((slice(px(x), px(x + w)), slice(px(a0), px(a1))))
                doors.append((slice(px(d0), px(d0 + dw)), slice(px(door[0]), px(door[1]))))
            x += w + wall

    row(xb0, xa1 - wall, m0, m0 + depth, True, (m0 + depth, ya0))
    row(xb1 + wall, xa1 - wall, ya1 + wall, ya1 + wall + depth, True, (ya1, ya1 + wall))
    row(ya1 + wall, yb1 - wall, m0, m0 + depth, False, (m0 + depth, xb0))
    bottom = ya1 + 2 * wall + depth
    row(bottom, yb1 - wall, xb1 + wall, xb1 + wall + depth, False, (xb1, xb1 + wall))
    for k, (rs, cs) in enumerate(rooms, start=1):
        img[rs, cs] = 254
        gt[rs, cs] = k
    corridor = len(rooms) + 1
    for rs, cs in (
        (slice(px(ya0), px(ya1)), slice(px(xb0), px(xa1 - wall))),
        (slice(px(ya1), px(yb1 - wall)), slice(px(xb0), px(xb1))),
    ):
        img[rs, cs] = 254
        gt[rs, cs] = corridor
    for rs, cs in doors:
        img[rs, cs] = 254
    if furnished:
        gap = max(px(0.1), 1)
        for k in range(1, corridor):
            rr, cc = np.nonzero(gt == k)
            r0, r1, c0, c1 = rr.min() + gap, rr.max() - gap, cc.min() + gap, cc.max() - gap
            for _ in range(int(rng.integers(2, 6))):
                h, w = px(float(rng.uniform(0.5, 1.6))), px(float(rng.uniform(0.5, 1.6)))
                if r1 - r0 <= h + 1 or c1 - c0 <= w + 1:
                    continue
                r, c = int(rng.integers(r0, r1 - h)), int(rng.integers(c0, c1 - w))
                img[r : r + h, c : c + w] = 0
            for _ in range(int(rng.integers(0, 8))):
                r, c = int(rng.integers(r0, r1)), int(rng.integers(c0, c1))
                img[r : r + px(0.3), c : c + px(0.3)] = 0
    gt = np.where(img >= 250, gt, 0).astype(np.int32)
    return SyntheticFloor(image=img, gt_labels=gt, resolution_m=res)


def perturb(
    floor: SyntheticFloor,
    rng: np.random.Generator,
    *,
    speckle: float = 0.0,
    furniture: int = 0,
    tables: int = 0,
    explored: float = 1.0,
    rotate: Literal[0, 1, 2, 3] = 0,
    jagged: float = 0.0,
) -> SyntheticFloor:
    """A perturbed copy of ``floor``.

    Furniture, tables, ragged outlines, speckle, the unexplored part and the rotation are
    applied in that order; the ground truth keeps only the pixels that are still free.

    Parameters
    ----------
    speckle : float
        Share of free pixels turned occupied (sensor speckle) and, as many again, unknown
        (dropouts).
    furniture : int
        Boxes of 0.4–0.8 m × 0.5–1.2 m placed against the walls of every room (away from its
        door), occupied.
    tables : int
        Free-standing boxes of 0.6–1.4 m × 0.6–1.6 m per room, at least 0.5 m from its walls
        and 0.3 m from each other (tables, desks, cabinets in the middle of an office),
        occupied. They narrow the free space inside a room to passages no wider than a door.
    explored : float
        Share of the floor's width that has been mapped; the rest is unknown (a partial map).
    rotate : {0, 1, 2, 3}
        Quarter turns (``np.rot90``).
    jagged : float
        Share of the free pixels along walls and furniture turned occupied, and of the
        occupied pixels along free space turned unknown: the ragged outline of a laser map.
    """
    import cv2

    from strive.core.checks import check_option

    check_option(rotate, "rotate", (0, 1, 2, 3))
    img = floor.image.copy()
    gt = floor.gt_labels.copy()
    res = floor.resolution_m
    free = img >= 250
    if furniture:
        door_zone = cv2.dilate(
            (free & (gt == 0)).view(np.uint8), np.ones((int(2.0 / res) | 1,) * 2, np.uint8)
        ).astype(bool)
        for lab in np.unique(gt[gt > 0]).tolist()[:-1]:  # the corridor stays clear
            rr, cc = np.nonzero(gt == lab)
            r0, r1, c0, c1 = rr.min(), rr.max() + 1, cc.min(), cc.max() + 1
            for _ in range(furniture):
                a = int(rng.uniform(0.4, 0.8) / res)
                b = int(rng.uniform(0.5, 1.2) / res)
                h, w = (a, b) if rng.random() < 0.5 else (b, a)
                if r1 - r0 <= h + 2 or c1 - c0 <= w + 2:
                    continue
                edge = int(rng.integers(4))
                r = r0 if edge == 0 else r1 - h if edge == 1 else int(rng.integers(r0, r1 - h))
                c = int(rng.integers(c0, c1 - w)) if edge < 2 else c0 if edge == 2 else c1 - w
                if door_zone[r : r + h, c : c + w].any():
                    continue
                img[r : r + h, c : c + w] = 0
    if tables:
        clear = int(round(0.5 / res))
        apart = int(round(0.3 / res))
        taken = np.zeros(img.shape, dtype=bool)
        for lab in np.unique(gt[gt > 0]).tolist()[:-1]:  # the corridor stays clear
            rr, cc = np.nonzero(gt == lab)
            r0, r1 = rr.min() + clear, rr.max() + 1 - clear
            c0, c1 = cc.min() + clear, cc.max() + 1 - clear
            for _ in range(tables):
                h = int(rng.uniform(0.6, 1.4) / res)
                w = int(rng.uniform(0.6, 1.6) / res)
                if r1 - r0 <= h or c1 - c0 <= w:
                    continue
                r = int(rng.integers(r0, r1 - h + 1))
                c = int(rng.integers(c0, c1 - w + 1))
                box = (
                    slice(max(r - apart, 0), r + h + apart),
                    slice(max(c - apart, 0), c + w + apart),
                )
                if taken[box].any():
                    continue
                taken[r : r + h, c : c + w] = True
                img[r : r + h, c : c + w] = 0
    free = img >= 250
    if jagged > 0:
        occ = img <= 89
        k3 = np.ones((3, 3), np.uint8)
        near_occ = cv2.dilate(occ.view(np.uint8), k3).astype(bool) & free
        near_free = cv2.dilate(free.view(np.uint8), k3).astype(bool) & occ
        u = rng.random(img.shape)
        img[near_occ & (u < jagged)] = 0
        img[near_free & (u < jagged)] = 205
    free = img >= 250
    if speckle > 0:
        u = rng.random(img.shape)
        img[free & (u < speckle)] = 0
        img[free & (u >= speckle) & (u < 2 * speckle)] = 205
    if explored < 1.0:
        cut = int(round(explored * img.shape[1]))
        img[:, cut:] = 205
    if rotate:
        img = np.ascontiguousarray(np.rot90(img, rotate))
        gt = np.ascontiguousarray(np.rot90(gt, rotate))
    gt = np.where(img >= 250, gt, 0).astype(np.int32)
    return SyntheticFloor(image=img, gt_labels=gt, resolution_m=res)


# --------------------------------------------------------------------------- agent-built maps


def agent_map_scores(
    n_houses: int = 6,
    *,
    file: str = "multiroom",
    seed: int = 0,
    policy: Literal["strive", "viewpoint", "frontier"] = "frontier",
    params: Sequence[tuple[str, Any]] = (),
) -> dict[str, Any]:
    """Score the room layer on the maps the agent builds in simulated episodes.

    One episode per house (the first ``n_houses`` of ``file``; start and target drawn by
    :func:`strive.sim.episodes.generate_episodes` with ``seed``) runs through
    :func:`strive.eval.episode.run_episode` (``policy``; the frontier policy needs no VLM, with
    the perfect detector). The agent's final 2.5-D map is then scored: the room layer's own
    last segmentation (``layer``) and, on the same map, :func:`segment_map_arrays` with each
    ``(name, RoomParams)`` of ``params``. Ground truth: the house's room of each cell centre
    (the simulator's :class:`~strive.sim.world.GroundTruthMap`), on the cells the agent mapped
    as free. Only the scoring sees the ground truth.

    Returns
    -------
    dict
        ``{"episodes", "rows": [...], "<name>": {"recall", "precision", "f1"}}``.
    """
    from strive.eval.episode import run_episode
    from strive.geometry.grid import cell_to_world, world_to_cell
    from strive.layers.rooms import segment_map_arrays
    from strive.sim.episodes import generate_episodes
    from strive.sim.procthor import load_procthor_houses
    from strive.sim.world import ground_truth_map

    houses = load_procthor_houses(
        shared_data_dir() / HOUSE_FILES[file], indices=list(range(n_houses))
    )
    rows: list[dict[str, Any]] = []
    for i, house in enumerate(houses):
        gt = ground_truth_map(house)
        eps = generate_episodes(house, rng=np.random.default_rng([seed, i]), gt_map=gt)
        if not eps:
            continue
        out = run_episode(
            house,
            eps[0],
            policy=policy,
            vlm=None,
            detector="perfect",
            seed=seed,
            gt_map=gt,
        )
        builder = out.navigator.builder
        m = builder.map
        spec = m.spec
        rr, cc = np.indices(spec.shape)
        xy = cell_to_world(np.stack([rr.ravel(), cc.ravel()], 1), spec)
        g = world_to_cell(xy, gt.spec)
        ok = (
            (g[:, 0] >= 0)
            & (g[:, 0] < gt.spec.shape[0])
            & (g[:, 1] >= 0)
            & (g[:, 1] < gt.spec.shape[1])
        )
        truth = np.zeros(spec.shape[0] * spec.shape[1], np.int32)
        truth[ok] = gt.room_ids[g[ok, 0], g[ok, 1]]
        truth = np.where(np.asarray(m.free), truth.reshape(spec.shape), 0).astype(np.int32)
        row: dict[str, Any] = {"house": i, "rooms_in_house": len(house.rooms)}
        seg = builder.rooms.segmentation
        if seg is not None:
            layer = np.zeros(spec.shape, np.int32)
            layer[...] = _shift_labels(seg.labels, seg.spec, spec)
            row["layer"] = score_segmentation(layer, truth)
        for name, p in params:
            s = segment_map_arrays(m.wall_evidence, m.observed, m.obstacle, m.free, spec, params=p)
            row[name] = score_segmentation(s.labels, truth)
        row["steps"] = out.record["steps"]
        rows.append(row)
    result: dict[str, Any] = {"episodes": len(rows), "rows": rows}
    for name in ["layer", *(n for n, _ in params)]:
        rs = [r[name] for r in rows if name in r]
        if rs:
            result[name] = {
                k: float(np.mean([r[k] for r in rs])) for k in ("recall", "precision", "f1")
            }
    return result


def _shift_labels(labels: NDArray[np.int32], src: GridSpec, dst: GridSpec) -> NDArray[np.int32]:
    """``labels`` of grid ``src`` placed into grid ``dst`` (same resolution, whole-cell shift)."""
    out: NDArray[np.int32] = resample_to_grid(np.asarray(labels, np.int32), src, dst)
    return out
