"""The room layer: wall extraction, background dilation, watershed, room nodes, frontier types.

The paper (appendix "Room Segmentation") builds a wall mask and a whole-scene mask, dilates the
background step by step, marks every *small* connected component of what is left as a room seed
(removing it from the mask), and finally floods the scene from the seeds with a watershed.

Reading of "new small component" used here (documented because the paper leaves it open):

* Dilating the background ``k`` times with a 3×3 cross leaves exactly the free cells whose
  city-block (L1) distance to the background exceeds ``k``. One L1 distance transform therefore
  gives every dilation level at once; level ``k`` is a threshold of it.
* At each level the remaining free space splits into components. A component becomes a seed when
  its area is inside the seed window ``[seed_min_area_m2, seed_max_area_m2]`` (the default
  0.05–2.25 m² is the authors' 20–900 px at 0.05 m, expressed in m² so it does not depend on the
  resolution). Components below the window are speckle pockets and are dropped (the watershed
  still floods them).
* A component larger than the window is also seeded in the two cases where it would otherwise
  never pass through the window: when it disappears at the next level (a long corridor that is
  still above the window when it is one cell thin) and when the iteration limit is reached (a hall
  wider than ``2 * max_iterations`` cells). This is what lets large rooms get seeds.
* Once seeded, a component's cells are removed from the eroded mask, so it cannot seed again.

The watershed then runs on the negated distance transform inside the free space with the seeds as
markers, so the boundaries between rooms fall on the narrowest part of the free space (doorways).
Segments under ``min_room_area_m2`` join a neighbour. On occupancy maps, free-standing
furniture (compact blobs clear of the walls, :class:`RoomParams` ``blob_max_area_m2``) is
passable, so a table cannot split the room it stands in. Then, on occupancy maps, neighbours are
merged when the widest passage between them is not clearly narrower than the narrower of the two
(the relative-width merge, :class:`RoomParams` ``merge_saddle_ratio``); on maps with a wall model
(the 2.5-D map), neighbours whose shared border is as wide as the smaller one (L-shaped rooms,
hall arms) are merged. On occupancy maps unknown cells are never labelled: only free cells become
rooms. docs/rooms.md has the evaluation on real robot maps (ROSE²), the shared ProcTHOR houses,
synthetic floors and agent-built maps.

>>> import numpy as np
>>> from strive.core.grid import GridSpec
>>> free = np.zeros((60, 100), dtype=bool)
>>> free[5:55, 5:48] = True; free[5:55, 50:95] = True   # two rooms, a 0.1 m wall between
>>> free[25:43, 48:50] = True                          # a 0.9 m door
>>> occupied = np.zeros_like(free); occupied[3:57, 3:97] = True; occupied &= ~free
>>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=(60, 100))
>>> seg = segment_occupancy(occupied, free, spec)
>>> len(seg.rooms), seg.adjacency
(2, ((1, 2),))
>>> [round(r.area_m2, 2) for r in seg.rooms]
[5.47, 5.63]
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import ConfigDict, Field, model_validator

from strive.core._model import FrozenModel, NonNegFloat, PosFloat, PosInt, UnitFloat
from strive.core.checks import check_array, check_in_range, check_positive
from strive.core.errors import InputError
from strive.core.grid import GridSpec
from strive.geometry.grid import cells_in_bounds, resample_to_grid, world_to_cell

if TYPE_CHECKING:
    from shapely.geometry import Polygon

    from strive.core.nodes import RoomNode, RoomViewpointEdge, ViewpointNode

__all__ = [
    "FrontierKind",
    "RoomLayer",
    "RoomParams",
    "RoomRegion",
    "RoomSegmentation",
    "classify_frontier",
    "match_room_ids",
    "segment_map_arrays",
    "segment_occupancy",
    "segment_rooms",
    "wall_mask_from_evidence",
]

#: The two kinds of frontier cluster (paper §"Explore in Room with Early Stop").
FrontierKind = Literal["true", "inner"]


@dataclass(frozen=True)
class RoomRegion:
    """One room of a segmentation.

    Attributes
    ----------
    label : int
        Its value in :attr:`RoomSegmentation.labels`.
    area_m2 : float
        Cell count × cell area, square metres.
    centroid_xy : (x, y)
        Mean of the cell centres, world metres.
    mask : ndarray of bool, shape mask_spec.shape
        The room's cells within its bounding box.
    mask_spec : GridSpec
        The grid of ``mask`` (a window of the segmentation's grid).
    polygon : shapely.geometry.Polygon
        Outline (exact cell boundaries, holes included) of its largest connected part, world
        metres; computed on first access.
    """

    label: int
    area_m2: float
    centroid_xy: tuple[float, float]
    mask: NDArray[np.bool_] = field(repr=False, compare=False)
    mask_spec: GridSpec = field(repr=False, compare=False)

    @cached_property
    def polygon(self) -> Polygon:
        """Outline of the largest connected part in world metres (empty if none)."""
        from shapely.geometry import Polygon

        from strive.geometry.polygons import mask_to_polygons

        polys = mask_to_polygons(self.mask, self.mask_spec)
        return polys[0] if polys else Polygon()


@dataclass(frozen=True)
class RoomSegmentation:
    """A label image over a grid plus the rooms it holds.

    Attributes
    ----------
    labels : ndarray of int32, shape spec.shape
        0 where there is no room, else the room's label (1..K from the pure functions; the stable
        ids, positive but not necessarily contiguous, from :class:`RoomLayer`).
    spec : GridSpec
        The grid of ``labels``.
    rooms : tuple of RoomRegion
        Sorted by label.
    adjacency : tuple of (int, int)
        Label pairs ``(a, b)``, ``a < b``, whose cells touch (8-neighbourhood): rooms one can walk
        between through free space (a doorway or an opening); a wall between them separates them.
    """

    labels: NDArray[np.int32]
    spec: GridSpec
    rooms: tuple[RoomRegion, ...]
    adjacency: tuple[tuple[int, int], ...]

    def room(self, label: int) -> RoomRegion:
        """The room with this label; :class:`InputError` if there is none."""
        for r in self.rooms:
            if r.label == label:
                return r
        raise InputError(f"label {label} is not a room of this segmentation")


def _attribute_docstrings(cls: type[Any]) -> dict[str, str]:
    """The docstrings of the annotated attributes of a class, read from its source lines.

    The same rule as pydantic's ``use_attribute_docstrings`` (a string right after an
    annotated assignment, cleaned with :func:`inspect.cleandoc`), on the lines of the class
    alone; an empty dict when the source is not available.
    """
    import ast
    import inspect
    import linecache
    import sys

    module = sys.modules.get(cls.__module__)
    lines = linecache.getlines(getattr(module, "__file__", None) or "")
    head = f"class {cls.__name__}("
    start = next((i for i, line in enumerate(lines) if line.startswith(head)), None)
    if start is None:
        return {}
    end = next(
        (i for i in range(start + 1, len(lines)) if lines[i][:1] not in ("", " ", "\n", "#")),
        len(lines),
    )
    body = ast.parse("".join(lines[start:end])).body[0]
    out: dict[str, str] = {}
    if not isinstance(body, ast.ClassDef):
        return out
    for node, after in zip(body.body, body.body[1:], strict=False):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            out[node.target.id] = inspect.cleandoc(after.value.value)
    return out


def _describe_fields(schema: dict[str, Any], cls: type[Any]) -> None:
    """``json_schema_extra`` of :class:`RoomParams`: each field's attribute docstring as its
    ``description``.

    (pydantic's ``use_attribute_docstrings`` finds the class source when the class is built,
    through the call stack and :func:`inspect.getmodule`, which resolves the path of every
    module loaded so far: about 50 ms of a ``strive rooms`` process, which never asks for a
    schema. Here the class's own lines are read when a schema is made.)
    """
    props = schema.get("properties", {})
    for name, doc in _attribute_docstrings(cls).items():
        if name in props:
            props[name]["description"] = doc


class RoomParams(FrozenModel):
    """Parameters of the room segmentation (defaults: DESIGN.md §4 and the authors' code).

    Each field is documented where it is declared; the descriptions are also the fields'
    ``description`` in :meth:`~pydantic.BaseModel.model_json_schema`.
    """

    model_config = ConfigDict(json_schema_extra=_describe_fields)

    max_iterations: PosInt = 100
    """Background dilations (3×3 cross), at most."""
    seed_min_area_m2: NonNegFloat = 0.05
    """Seed window, lower end: a remaining component of at least this area (and at most
    ``seed_max_area_m2``) becomes a room seed (the authors' 20–900 px at 0.05 m)."""
    seed_max_area_m2: PosFloat = 2.25
    """Seed window, upper end (see ``seed_min_area_m2``)."""
    wall_sigma_m: NonNegFloat = 0.05
    """Gaussian smoothing of the wall-evidence histogram, metres (0 disables)."""
    wall_threshold: float = Field(default=0.25, gt=0.0, le=1.0)
    """Relative threshold: wall cells have smoothed evidence >= ``wall_threshold`` × maximum."""
    wall_min_evidence: UnitFloat = 0.6
    """Absolute floor on the *raw* evidence within ``wall_sigma_m``: a cell is wall only if
    some cell that close has at least this share of wall-slice bins hit (keeps sofas and
    tables, whose vertical extent is a fraction of the 0.2–1.6 m slice, out of the wall mask,
    and keeps a map with no walls from thresholding noise)."""
    speckle_max_area_m2: NonNegFloat = 0.01
    """Occupied blobs up to this area are sensor speckle, not walls (occupancy input)."""
    fill_unknown_max_area_m2: NonNegFloat = 0.5
    """2.5-D map: unobserved pockets enclosed by the scene up to this area are filled into it.
    Occupancy input: unknown pockets up to this area whose neighbours are all free (sensor
    dropouts, unscanned patches under furniture) are *passable* for the seeds and the
    watershed, so they do not split a room, but they are never labelled."""
    fill_unknown_max_side_m: NonNegFloat = 1.0
    """Occupancy input: such a pocket must also fit in a square of this side; a longer one may
    be a wall drawn in grey and stays a barrier."""
    min_room_area_m2: NonNegFloat = 1.0
    """Rooms smaller than this after the watershed are merged into the neighbour they share
    the longest border with (or dropped when they have none)."""
    merge_ratio: NonNegFloat = 0.9
    """Maps with a wall model (:func:`segment_rooms`, :func:`segment_map_arrays`, the room
    layer during navigation): neighbouring segments are merged when their shared border is
    longer than this × the diameter of the largest disc inscribed in the smaller one (an
    L-shaped room, a hall's arms); 0 disables. There furniture lies inside the scene and
    cannot split rooms, and on the agent-built maps this merge scores higher than the
    relative-width one (docs/rooms.md); on occupancy maps, whose walls and furniture look
    alike, it is not used."""
    merge_saddle_ratio: UnitFloat = 0.6
    """Occupancy maps (:func:`segment_occupancy`): neighbouring segments are merged when the
    widest passage between them is at least this share of the width of the narrower one
    (:func:`_merge_dynamics`; 0 disables, the paper's plain method). Measured on the ROSE²
    robot maps and the ProcTHOR rasterisations (docs/rooms.md): 0.55–0.65 is the plateau,
    0.6 the default."""
    seed_resolution_m: PosFloat = 0.1
    """Seeds and watershed are computed on a grid this coarse when the map is finer (a coarse
    cell is free when all its cells are; the dilation count is scaled to the same depth in
    metres), then completed at full resolution; boundaries move by at most one coarse cell.
    Set it to the map resolution for the exact per-cell iteration."""
    furniture_min_width_m: NonNegFloat = 0.0
    """Occupancy input only (0 disables). Occupied blobs at least this thick in every
    direction are taken as furniture (walls are thin), and neighbouring segments are merged
    unless their shared border is a gap in a wall line: walking on from both ends along the
    border stays on occupied cells for ``door_wall_run_m`` and touches a thin wall. It must
    exceed the thickness of the map's walls (walls thicker than this count as furniture).
    Off by default (0): it suits maps whose furniture is solid blobs (rasterised ProcTHOR),
    but on real robot maps, where clutter is thick and walls are broken, it merges most of a
    floor (docs/rooms.md)."""
    blob_max_area_m2: NonNegFloat = 3.0
    """Occupancy input only (0 disables): an occupied blob is *free-standing furniture* (a
    table, a desk, a cabinet in the middle of a room) when it is a component of at most this
    area that fills at least half of its bounding box (a compact blob, not a line or an L of
    wall), whose box is at most ``blob_max_side_m`` long and at least ``blob_min_side_m`` wide,
    and that keeps ``blob_gap_m`` of clearance from every occupied cell that is not itself such
    a blob (so a table with chairs close around it counts as a group). Such blobs are passable
    for the seeds and the watershed, like speckle, so they cannot split the room they stand in,
    and they are never labelled. Furniture against a wall is part of the wall and still counts
    as wall. A piece of wall at least ``blob_min_side_m`` thick, at most ``blob_max_side_m``
    long and standing clear of all other walls would be taken for furniture."""
    blob_max_side_m: PosFloat = 2.5
    """Longest side of a free-standing blob's bounding box (see ``blob_max_area_m2``)."""
    blob_min_side_m: NonNegFloat = 0.3
    """Shortest side of a free-standing blob's bounding box: thinner blobs may be pieces of
    a broken wall (see ``blob_max_area_m2``)."""
    blob_gap_m: NonNegFloat = 0.15
    """Clearance a free-standing blob keeps from every occupied cell that is not itself such a
    blob (see ``blob_max_area_m2``); a blob closer than this to a wall may be part of it."""
    wall_bridge_m: PosFloat = 3.0
    """Longest wall stretch hidden behind furniture that the furniture filter restores."""
    door_wall_run_m: PosFloat = 0.2
    """How far a wall must continue in line beyond both ends of a doorway."""
    viewpoint_radius_m: NonNegFloat = 0.5
    """A viewpoint outside every room is assigned to the room of the nearest labelled cell
    within this distance, else to no room."""

    @model_validator(mode="after")
    def _window(self) -> RoomParams:
        if self.seed_min_area_m2 > self.seed_max_area_m2:
            raise ValueError(
                f"seed_min_area_m2 ({self.seed_min_area_m2}) must be <= seed_max_area_m2 "
                f"({self.seed_max_area_m2})"
            )
        return self


# --------------------------------------------------------------------------- helpers


def _params(params: RoomParams | None) -> RoomParams:
    if params is None:
        return RoomParams()
    if not isinstance(params, RoomParams):
        from strive.core.errors import InputTypeError

        raise InputTypeError(f"params must be a RoomParams; got {type(params).__name__}")
    return params


def _grid(value: ArrayLike, name: str, spec: GridSpec, dtype: Any) -> NDArray[Any]:
    return check_array(value, name, shape=spec.shape, dtype=dtype)


def _area_px(area_m2: float, spec: GridSpec) -> float:
    return area_m2 / spec.cell_area_m2


def _label_type(mask: NDArray[np.bool_], connectivity: int) -> int:
    """``cv2.CV_16U`` when the components of ``mask`` provably fit in 16 bits, else ``CV_32S``.

    They fit when there are fewer than 65535 (at most one per cell, per 2 × 2 block with
    8-connectivity, per cell that has no earlier neighbour in raster order). OpenCV labels 16
    bits on one thread and 32 bits in parallel; the 16-bit pass costs about a third of the CPU.
    """
    import cv2

    h, w = mask.shape
    fits = (-(-h // 2) * -(-w // 2) if connectivity == 8 else -(-h * w // 2)) < 65535
    if not fits and np.count_nonzero(mask) >= 65535:
        first = mask.copy()
        first[:, 1:] &= ~mask[:, :-1]
        first[1:, :] &= ~mask[:-1, :]
        if connectivity == 8:
            first[1:, 1:] &= ~mask[:-1, :-1]
            first[1:, :-1] &= ~mask[:-1, 1:]
        fits = np.count_nonzero(first) < 65535
    if not fits:
        fits = np.count_nonzero(mask) < 65535
    return int(cv2.CV_16U if fits else cv2.CV_32S)


def _components(
    mask: NDArray[np.bool_], *, connectivity: int
) -> tuple[int, NDArray[Any], NDArray[np.int32]]:
    """``(n, labels, stats)`` of ``cv2.connectedComponentsWithStats`` on a bool mask, with
    16-bit labels when they fit (:func:`_label_type`)."""
    import cv2

    n, lab, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(
        mask.view(np.uint8), connectivity, _label_type(mask, connectivity), cv2.CCL_DEFAULT
    )
    return int(n), np.asarray(lab), np.asarray(stats, dtype=np.int32)


def _labels(mask: NDArray[np.bool_], *, connectivity: int) -> tuple[int, NDArray[Any]]:
    """``(n, labels)`` as :func:`_components` gives them (the same labels), without the stats.

    OpenCV's statistics visit every cell, background included, and cost about twice the
    labelling itself: where few components need an area or a box, they are computed from the
    labels of the cells that need them.
    """
    import cv2

    n, lab = cv2.connectedComponentsWithAlgorithm(
        mask.view(np.uint8), connectivity, _label_type(mask, connectivity), cv2.CCL_DEFAULT
    )
    return int(n), np.asarray(lab)


@dataclass(frozen=True)
class _Parts:
    """The small components of a mask (:func:`_small_parts`).

    Attributes
    ----------
    labels : ndarray of uint16 or int32, shape of the mask
        Component labels of every cell (0 off the mask), as :func:`_components` gives them.
    chosen : ndarray of bool, shape (n,)
        Per label: the component is small (False for label 0).
    cells, cell_labels : ndarray of intp, shape (N,)
        Flat indices of the chosen components' cells and their labels.
    box : ndarray of int64, shape (4, n)
        Rows ``r0, r1, c0, c1``: the bounding box ``[r0, r1) × [c0, c1)`` of each chosen
        component (empty for the others).
    """

    labels: NDArray[Any]
    chosen: NDArray[np.bool_]
    cells: NDArray[np.intp]
    cell_labels: NDArray[np.intp]
    box: NDArray[np.int64]

    def inner(self) -> NDArray[np.bool_]:
        """Per label: chosen, and the box keeps off the grid border."""
        h, w = self.labels.shape
        r0, r1, c0, c1 = self.box
        out: NDArray[np.bool_] = self.chosen & (r0 > 0) & (c0 > 0) & (r1 < h) & (c1 < w)
        return out

    def take(self, keep: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """The cells of the chosen components whose ``keep`` (per label) is set."""
        out = np.zeros(self.labels.shape, dtype=bool)
        out.ravel()[self.cells[keep[self.cell_labels]]] = True
        return out


def _small_parts(mask: NDArray[np.bool_], max_px: float, *, connectivity: int) -> _Parts:
    """The components of ``mask`` of at most ``max_px`` cells, with their bounding boxes.

    Same components as :func:`_components`; the areas are counted on the mask's cells and the
    boxes on the small components' cells only, not by OpenCV's statistics, which visit every
    cell of the grid (when the components are few and small, most of the labelling's cost).
    """
    h, w = mask.shape
    n, lab = _labels(mask, connectivity=connectivity)
    cells = np.flatnonzero(mask)
    cell_labels = lab.ravel()[cells].astype(np.intp)
    chosen = np.bincount(cell_labels, minlength=n) <= max_px
    chosen[0] = False
    keep = chosen[cell_labels]
    cells, cell_labels = cells[keep], cell_labels[keep]
    rows, cols = np.divmod(cells, w)
    box = _span_boxes(n, cell_labels, rows, cols, cols + 1, (h, w))
    return _Parts(lab, chosen, cells, cell_labels, box)


def _fill_small_holes(known: NDArray[np.bool_], max_px: float) -> NDArray[np.bool_]:
    """Cells of ``~known`` in components (4-connected) that avoid the border and have <= max_px cells."""
    hole = ~known
    if max_px < 1 or not hole.any():
        return np.zeros_like(known)
    parts = _small_parts(hole, max_px, connectivity=4)
    return parts.take(parts.inner())


def _unique(values: NDArray[Any]) -> NDArray[Any]:
    """The sorted distinct values of a 1-D array. (``np.unique`` without its other options
    imports ``numpy.ma``, a twentieth of a second of a ``strive rooms`` process.)"""
    v = np.sort(values)
    keep = np.ones(v.size, dtype=bool)
    np.not_equal(v[1:], v[:-1], out=keep[1:])
    out: NDArray[Any] = v[keep]
    return out


def _bbox(mask: NDArray[np.bool_], pad: int) -> tuple[slice, slice] | None:
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    r0 = max(int(rows[0]) - pad, 0)
    r1 = min(int(rows[-1]) + pad + 1, mask.shape[0])
    c0 = max(int(cols[0]) - pad, 0)
    c1 = min(int(cols[-1]) + pad + 1, mask.shape[1])
    return slice(r0, r1), slice(c0, c1)


def _sub_spec(spec: GridSpec, window: tuple[slice, slice]) -> GridSpec:
    rs, cs = window
    res = spec.resolution_m
    return GridSpec(
        origin_xy=(spec.origin_xy[0] + cs.start * res, spec.origin_xy[1] + rs.start * res),
        resolution_m=res,
        shape=(rs.stop - rs.start, cs.stop - cs.start),
    )


# --------------------------------------------------------------------------- the algorithm


def _seeds(
    space: NDArray[np.bool_],
    dist: NDArray[np.float32],
    spec: GridSpec,
    p: RoomParams,
    *,
    chains: bool = True,
) -> NDArray[np.int32]:
    """Seed labels (int32, 0 = none) of ``space``, ``dist`` its L1 distance to the background
    (:func:`_l1_distance`).

    Works component by component: each component of the eroded free space that is still above
    the seed window is a task with its own bounding box, so the work shrinks with the erosion.
    While a task stays one component its levels' areas are a histogram of the distance
    (:func:`_chain_levels`), and a task with few regional maxima (:func:`_task_peaks`) finds
    the level of its first split by bisection (:func:`_first_split`; none when it holds one
    maximum) instead of labelling every level. ``chains=False`` labels every level: the same
    seeds.
    """
    import cv2

    h, w = space.shape
    seeds = np.zeros((h, w), dtype=np.int32)
    lo = _area_px(p.seed_min_area_m2, spec)
    hi = _area_px(p.seed_max_area_m2, spec)
    n_seeds = 0

    def put(r0: int, c0: int, mask: NDArray[np.bool_]) -> None:
        nonlocal n_seeds
        n_seeds += 1
        win = seeds[r0 : r0 + mask.shape[0], c0 : c0 + mask.shape[1]]
        win[mask] = n_seeds

    # A task: (row0, col0, the distance on one component at level k within its bbox and 0
    # elsewhere, k, its area), so that the component at a deeper level is one comparison
    # (uint8 when every level fits). A component far above the window (> 4 x) steps two
    # levels at a time: whatever splits off it in between is still seeded one level later,
    # unless it is small enough to appear and vanish within one level (then the watershed
    # floods it from its neighbours).
    depth = np.minimum(dist, 255).astype(np.uint8) if p.max_iterations < 255 else dist
    peaks = _regional_maxima(depth) if chains else (np.zeros(0, np.intp), np.zeros(0, np.intp))
    tasks: list[tuple[int, int, NDArray[Any], int, int]] = [
        (0, 0, depth, 0, int(np.count_nonzero(depth)))
    ]
    while tasks:
        r0, c0, dm, k0, area0 = tasks.pop()
        if chains and area0 > hi:
            tops = _task_peaks(peaks, r0, c0, dm, k0)
            if len(tops) <= _MAX_SPLIT_SEARCH_PEAKS:
                levels, areas = _chain_levels(dm, k0, area0, hi, p.max_iterations)
                t = _first_split(dm, levels, areas, tops)
                if t is None:  # one component at every level it reaches: a chain
                    if areas[-1] == 0:  # it vanishes: seeded as it was one level before
                        last = levels[-2] if len(levels) > 1 else k0
                        if (areas[-2] if len(areas) > 1 else area0) >= lo:
                            put(r0, c0, dm > last)
                    elif areas[-1] >= lo:
                        put(r0, c0, dm > levels[-1])
                    continue
                if t > 0:  # skip to the level before the split, cut to its box
                    k0, area0 = levels[t - 1], areas[t - 1]
                    x, y, bw, bh = cv2.boundingRect((dm > k0).view(np.uint8))
                    r0, c0, dm = r0 + y, c0 + x, dm[y : y + bh, x : x + bw]
        k = min(k0 + (2 if area0 > 4 * hi else 1), p.max_iterations)
        level = dm > k
        n, lab = _labels(level, connectivity=8)
        if n == 1:  # the component vanishes at this level: seed it as it was
            if area0 >= lo:
                put(r0, c0, dm > k0)
            continue
        if n == 2:  # one component, the whole level (most tasks): no statistics needed
            cells = level.view(np.uint8)
            stats = [[*cv2.boundingRect(cells), cv2.countNonZero(cells)]]
        elif level.size >= _RUN_STATS_MIN_CELLS:  # boxes and areas from the labels' runs
            tb = _label_table(lab, n - 1, pairs=False)
            stats = np.stack([tb.c0, tb.r0, tb.c1 - tb.c0, tb.r1 - tb.r0, tb.count], 1)[1:].tolist()
        else:
            n, lab, table = _components(level, connectivity=8)
            stats = table.tolist()[1:]
        for i, (x, y, bw, bh, area) in enumerate(stats, start=1):
            task = area > hi and k < p.max_iterations
            if not task and area < lo:
                continue
            box = slice(y, y + bh), slice(x, x + bw)
            # A single component is the whole level; else cut it out of the label image.
            comp = level[box] if n == 2 else lab[box] == i
            if task:
                tasks.append((r0 + y, c0 + x, dm[box] if n == 2 else dm[box] * comp, k, area))
            else:
                put(r0 + y, c0 + x, comp)
    return seeds


def _regional_maxima(depth: NDArray[Any]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """One cell ``(rows, cols)`` of each regional maximum of ``depth`` over ``depth > 0``: a
    plateau of one value without a higher 8-neighbour.

    A cell not lower than its neighbours lies on a regional maximum unless its plateau
    reaches a cell that is lower than a neighbour; a component of such cells is a maximum
    when none of its cells has a neighbour of the same value outside them.
    """
    import cv2

    k3 = np.ones((3, 3), np.uint8)
    top = (depth == cv2.dilate(depth, k3)) & (depth > 0)
    n, lab = _labels(top, connectivity=8)
    leak = top & (cv2.dilate(np.where(top, 0, depth).astype(depth.dtype), k3) == depth)
    keep = np.ones(n, dtype=bool)
    keep[lab[leak]] = False
    keep[0] = False
    cells = np.flatnonzero(top)
    first = np.full(n, cells.size, dtype=np.intp)
    np.minimum.at(first, lab.ravel()[cells], np.arange(cells.size))
    rows, cols = np.divmod(cells[first[keep]], depth.shape[1])
    return rows, cols


#: On a level of at least this many cells that splits, :func:`_seeds` takes the components'
#: boxes and areas from the labels' runs (:func:`_label_table`) instead of labelling again
#: with OpenCV's statistics, which visit every cell (on smaller boxes those are cheaper).
_RUN_STATS_MIN_CELLS = 50_000

#: Tasks of :func:`_seeds` with at most this many regional maxima look for the level of their
#: first split (:func:`_first_split`) instead of labelling every level; more maxima (the
#: whole floor at the first levels) split within a few levels anyway.
_MAX_SPLIT_SEARCH_PEAKS = 4


def _task_peaks(
    peaks: tuple[NDArray[np.intp], NDArray[np.intp]], r0: int, c0: int, dm: NDArray[Any], k0: int
) -> list[int]:
    """The values, largest first, of the regional maxima inside a task of :func:`_seeds`
    (the cells ``dm > k0``, its box at ``(r0, c0)``; ``peaks``: :func:`_regional_maxima` of
    the whole depth).

    The task's cells are a component of the whole depth above ``k0``, so the maxima inside
    it are the whole depth's, each one entirely inside or outside, and every component of a
    deeper level holds at least one of them.
    """
    h, w = dm.shape
    rows, cols = peaks[0] - r0, peaks[1] - c0
    inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    values = dm[rows[inside], cols[inside]]
    out: list[int] = sorted(values[values > k0].tolist(), reverse=True)
    return out


def _chain_levels(
    dm: NDArray[Any], k0: int, area0: int, hi: float, max_iterations: int
) -> tuple[list[int], list[int]]:
    """The levels a task of :func:`_seeds` steps through while it stays one component, and
    their areas (a histogram of ``dm``), up to the level where it vanishes, enters the seed
    window or reaches ``max_iterations``."""
    hist = np.bincount(dm.ravel().astype(np.intp))
    above = (hist[::-1].cumsum()[::-1] - hist).tolist()  # above[k] = cells with dm > k
    levels, areas = [], []
    while True:
        k = min(k0 + (2 if area0 > 4 * hi else 1), max_iterations)
        area = above[k] if k < len(above) else 0
        levels.append(k)
        areas.append(area)
        if area == 0 or area <= hi or k >= max_iterations:
            return levels, areas
        k0, area0 = k, area


def _first_split(
    dm: NDArray[Any], levels: list[int], areas: list[int], tops: list[int]
) -> int | None:
    """The first index of ``levels`` (:func:`_chain_levels`) at which ``dm > level`` has
    several components, or None.

    Every component of a level holds one of the task's regional maxima above it (values
    ``tops``, largest first). Between two consecutive maximum values the set of maxima above
    the level is fixed, and "one component" holds on a prefix of the levels (two maxima
    joined at a level are joined at every lower one), so each such stretch is searched by
    bisection; above the second-largest maximum there is one component.
    """

    def one(i: int) -> bool:
        n, _ = _labels(dm > levels[i], connectivity=8)
        return n <= 2

    i, count = 0, len(levels)
    for j in range(len(tops), 1, -1):  # stretches with j maxima above the level
        floor = tops[j] if j < len(tops) else -1  # levels >= it have at most j maxima
        stretch = []
        while i < count and levels[i] < tops[j - 1]:
            if levels[i] >= floor and areas[i] > 0:
                stretch.append(i)
            i += 1
        if not stretch or one(stretch[-1]):
            continue
        lo, hi = 0, len(stretch) - 1  # stretch[hi] splits; find the first that does
        while lo < hi:
            mid = (lo + hi) // 2
            if one(stretch[mid]):
                lo = mid + 1
            else:
                hi = mid
        return stretch[lo]
    return None


def _merge_small(labels: NDArray[np.int32], min_px: float) -> NDArray[np.int32]:
    """Merge labels smaller than ``min_px`` cells into the neighbour they touch most."""
    if min_px < 1:
        return labels
    n = int(labels.max())
    if n == 0:
        return labels
    counts = np.bincount(labels.ravel(), minlength=n + 1)
    small = np.flatnonzero((counts[1:] > 0) & (counts[1:] < min_px)) + 1
    if small.size == 0:
        return labels
    pairs = _touching_pairs(labels)
    target = np.arange(n + 1)
    order = small[np.argsort(counts[small])]
    for s in order:
        best, best_n = 0, 0
        for (a, b), c in pairs.items():
            if s in (a, b):
                other = b if a == s else a
                if c > best_n and counts[other] >= min_px:
                    best, best_n = other, c
        target[s] = best
    out: NDArray[np.int32] = target[labels].astype(np.int32)
    return out


class _UnionFind:
    """Disjoint sets over the labels ``0 … n`` with path halving."""

    def __init__(self, n: int) -> None:
        self.parent = list(range(n + 1))

    def find(self, i: int) -> int:
        parent = self.parent
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def union(self, a: int, b: int) -> int:
        """Join the sets of the roots ``a`` and ``b`` under the smaller one; returns it."""
        keep, gone = (a, b) if a < b else (b, a)
        self.parent[gone] = keep
        return keep

    def relabel(self, labels: NDArray[np.int32]) -> NDArray[np.int32]:
        """A new label image with every label replaced by the root of its set."""
        lut = np.array([self.find(i) for i in range(len(self.parent))], dtype=np.int32)
        out: NDArray[np.int32] = lut[labels]
        return out


def _peaks(
    labels: NDArray[np.int32], space: NDArray[np.bool_], n: int, scale: float
) -> tuple[NDArray[Any], NDArray[np.float64]]:
    """Distance of ``space`` to the nearest non-space cell (× ``scale``) and its peak per label.

    The grid is padded by one non-space cell, so the map's border counts as an obstacle;
    ``peak[i]`` is the largest distance inside label ``i`` (0 for absent labels and label 0).
    """
    import cv2

    pad = np.zeros((space.shape[0] + 2, space.shape[1] + 2), dtype=np.uint8)
    pad[1:-1, 1:-1] = space
    dist = cv2.distanceTransform(pad, cv2.DIST_L2, cv2.DIST_MASK_5)[1:-1, 1:-1]
    if scale != 1.0:
        dist = dist * scale
    peak = np.zeros(n + 1)
    for i, box in enumerate(_label_boxes(labels, n)):
        if box is not None:
            peak[i + 1] = float(dist[box][labels[box] == i + 1].max())
    return dist, peak


def _merge_open(
    labels: NDArray[np.int32], space: NDArray[np.bool_], ratio: float
) -> NDArray[np.int32]:
    """Merge neighbours whose shared border is not a constriction (not door-like).

    A border between two segments is door-like when it is narrow compared with the segments on
    both sides: its length (4-neighbour contacts) is at most ``ratio`` × the diameter of the
    largest disc inscribed in the smaller segment. L-shaped rooms, rooms split by furniture and
    the arms of open halls share borders as wide as the arm itself and are merged.
    """

    n = int(labels.max())
    if n < 2:
        return labels
    _, radius = _peaks(labels, space, n, 1.0)
    contacts = _touching_pairs(labels, diagonal=False)
    sets = _UnionFind(n)
    while True:
        best, best_score = None, ratio
        for (a, b), c in contacts.items():
            score = c / max(2.0 * min(radius[a], radius[b]), 1.0)
            if score > best_score:
                best, best_score = (a, b), score
        if best is None:
            break
        a, b = best  # roots, a < b: a stays the root
        radius[sets.union(a, b)] = max(radius[a], radius[b])
        contacts = _set_contacts(contacts, sets.find)
    return sets.relabel(labels)


def _set_contacts(
    contacts: dict[tuple[int, int], int], find: Callable[[int], int]
) -> dict[tuple[int, int], int]:
    """``contacts`` between labels as contacts between their sets (counts summed; pairs
    within one set dropped), keyed ``(smaller root, larger root)`` in first-seen order."""
    out: dict[tuple[int, int], int] = {}
    for (x, y), c in contacts.items():
        rx, ry = find(x), find(y)
        if rx != ry:
            key = (rx, ry) if rx < ry else (ry, rx)
            out[key] = out.get(key, 0) + c
    return out


def _merge_dynamics(
    labels: NDArray[np.int32],
    space: NDArray[np.bool_],
    spec: GridSpec,
    ratio: float,
) -> NDArray[np.int32]:
    """Merge neighbours separated by a passage that is not much narrower than both sides.

    With ``d`` the Euclidean distance (metres) of the free space to the nearest non-free cell,
    each segment has a *peak* (its largest ``d``: half the width of its widest part) and each
    pair of touching segments a *saddle* (the largest ``min(d_u, d_v)`` over the cell pairs of
    their border: half the width of the widest passage between them). Pairs are visited from
    the highest saddle down, as in a flooding, and merged while ``saddle >= ratio *
    min(peak)``: the passage is a doorway only when the smaller side is clearly wider than it
    (by the factor ``1 / ratio``; 0.6 keeps a 0.9 m door between spaces at least 1.5 m wide).
    This is the watershed's *dynamics* criterion made relative, so it does not depend on the
    resolution or the size of the rooms; the merged segment takes the larger peak, so a chain
    of splits inside one room merges step by step.
    """

    n = int(labels.max())
    if n < 2:
        return labels
    dist, peak = _peaks(labels, space, n, float(spec.resolution_m))
    flat_dist = dist.ravel()
    keys_l, vals_l = [], []
    for codes, first, second in _borders(labels):
        if codes.size:
            keys_l.append(codes)
            vals_l.append(np.minimum(flat_dist[first], flat_dist[second]))
    if not keys_l:
        return labels
    keys = np.concatenate(keys_l)
    vals = np.concatenate(vals_l)
    uniq, inv = np.unique(keys, return_inverse=True)
    saddle = np.zeros(uniq.size)
    np.maximum.at(saddle, inv, vals)
    sets = _UnionFind(n)
    find = sets.find

    for j in np.argsort(-saddle, kind="stable").tolist():
        a, b = find(int(uniq[j]) // (n + 1)), find(int(uniq[j]) % (n + 1))
        if a == b:
            continue
        low = min(peak[a], peak[b])
        sd = float(saddle[j])
        if sd >= ratio * low:
            peak[sets.union(a, b)] = max(peak[a], peak[b])
    return sets.relabel(labels)


def _borders(
    labels: NDArray[np.int32], *, diagonal: bool = False
) -> list[tuple[NDArray[np.int64], NDArray[np.intp], NDArray[np.intp]]]:
    """The pairs of neighbouring cells with different positive labels, one entry per direction.

    Directions: right and down, with ``diagonal`` also down-right and down-left. Each entry is
    ``(codes, first, second)``: ``min * (n + 1) + max`` of the two labels (``n`` the largest
    label) and the flat indices of the two cells, in raster order of the first cell.
    """
    w = labels.shape[1]
    n1 = int(labels.max()) + 1
    flat = np.ascontiguousarray(labels).ravel()
    out = []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)) if diagonal else ((0, 1), (1, 0)):
        # One comparison over the flat grid; the few label changes found are then checked for
        # row wrap-around and label 0.
        step = dr * w + dc
        first = np.flatnonzero(flat[step:] != flat[: max(flat.size - step, 0)])
        if dc:
            first = first[first % w != (w - 1 if dc > 0 else 0)]
        second = first + step
        la, lb = flat[first].astype(np.int64), flat[second].astype(np.int64)
        both = (la > 0) & (lb > 0)
        la, lb, first, second = la[both], lb[both], first[both], second[both]
        out.append((np.minimum(la, lb) * n1 + np.maximum(la, lb), first, second))
    return out


def _touching_pairs(
    labels: NDArray[np.int32], *, diagonal: bool = True
) -> dict[tuple[int, int], int]:
    """Label pairs adjacent in ``labels`` (both > 0; 8-neighbourhood, or 4 without
    ``diagonal``) with the number of touching cell pairs, counted direction by direction."""
    out: dict[tuple[int, int], int] = {}
    n1 = int(labels.max()) + 1
    for codes, _, _ in _borders(labels, diagonal=diagonal):
        if codes.size == 0:
            continue
        uniq, cnt = np.unique(codes, return_counts=True)
        for code, c in zip(uniq.tolist(), cnt.tolist(), strict=True):
            key = divmod(code, n1)
            out[key] = out.get(key, 0) + c
    return out


def _runs(
    labels: NDArray[np.int32],
) -> tuple[NDArray[np.int32], NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
    """Maximal horizontal runs of one positive label, in raster order.

    Returns ``(label, row, col0, col1)`` arrays, ``col1`` exclusive. One comparison pass over
    the image; everything else :func:`_label_table` needs is computed on the runs.
    """
    w = labels.shape[1]
    flat = np.ascontiguousarray(labels).ravel()
    new = np.empty(flat.size, dtype=bool)
    new[:1] = True
    np.not_equal(flat[1:], flat[:-1], out=new[1:])
    new[::w] = True
    start = np.flatnonzero(new)
    stop = np.empty_like(start)
    stop[:-1] = start[1:]
    stop[-1:] = flat.size
    lab = flat[start]
    keep = lab > 0
    start, stop, lab = start[keep], stop[keep], lab[keep]
    row = start // w
    return lab, row, start - row * w, stop - row * w


@dataclass(frozen=True)
class _LabelTable:
    """Per label ``0..n`` (index = label): cell count, bounding box ``[r0, r1) × [c0, c1)``,
    sums of the cells' row and column indices; ``pairs``: codes ``a * (n + 1) + b``, ``a < b``,
    of the label pairs whose cells touch (8-neighbourhood)."""

    count: NDArray[np.int64]
    r0: NDArray[np.int64]
    r1: NDArray[np.int64]
    c0: NDArray[np.int64]
    c1: NDArray[np.int64]
    sum_r: NDArray[np.int64]
    sum_c: NDArray[np.int64]
    pairs: NDArray[np.int64]


def _span_boxes(
    n: int,
    lab: NDArray[Any],
    row: NDArray[np.intp],
    c0: NDArray[np.intp],
    c1: NDArray[np.intp],
    shape: tuple[int, int],
) -> NDArray[np.int64]:
    """Bounding boxes of labels ``0..n - 1`` from row spans (label, row, columns ``[c0, c1)``).

    Returns rows ``r0, r1, c0, c1`` (shape (4, n)): the box ``[r0, r1) × [c0, c1)``, empty
    (``[h, 0) × [w, 0)``) for a label without spans.
    """
    h, w = shape
    box = np.array([[h], [0], [w], [0]], dtype=np.int64).repeat(n, axis=1)
    np.minimum.at(box[0], lab, row)
    np.maximum.at(box[1], lab, row + 1)
    np.minimum.at(box[2], lab, c0)
    np.maximum.at(box[3], lab, c1)
    return box


def _label_table(labels: NDArray[np.int32], n: int, *, pairs: bool = True) -> _LabelTable:
    """:class:`_LabelTable` of a label image with labels ``0..n``, from its runs (``pairs``
    left empty unless asked for)."""
    h, w = labels.shape
    lab, row, c0, c1 = _runs(labels)
    length = c1 - c0

    def total(weights: NDArray[Any]) -> NDArray[np.int64]:
        # float64 sums of integers below 2**53: exact.
        out: NDArray[np.int64] = np.bincount(lab, weights=weights, minlength=n + 1).astype(np.int64)
        return out

    r0, r1, b0, b1 = _span_boxes(n + 1, lab, row, c0, c1, (h, w))
    codes = np.zeros(0, dtype=np.int64)
    if pairs:
        codes = _run_pairs(lab, row, c0, c1, n, w)
    return _LabelTable(
        count=total(length),
        r0=r0,
        r1=r1,
        c0=b0,
        c1=b1,
        sum_r=total(length * row),
        sum_c=total((c0 + c1 - 1) * length // 2),
        pairs=codes,
    )


def _run_pairs(
    lab: NDArray[np.int32],
    row: NDArray[np.intp],
    c0: NDArray[np.intp],
    c1: NDArray[np.intp],
    n: int,
    w: int,
) -> NDArray[np.int64]:
    """Codes ``a * (n + 1) + b``, ``a < b``, of the labels of touching runs (8-neighbourhood)."""
    # In one row: consecutive runs that meet (maximal runs, so of different labels).
    meet = (row[1:] == row[:-1]) & (c1[:-1] == c0[1:])
    pa, pb = [lab[:-1][meet]], [lab[1:][meet]]
    # In the next row: runs [a0, a1) and [b0, b1) are 8-adjacent iff b0 <= a1 and b1 >= a0.
    # Keys row * (w + 2) + col are sorted (raster order) and keep rows apart.
    stride = w + 2
    k_start = row * stride + c0
    k_stop = row * stride + c1
    first = np.searchsorted(k_stop, (row + 1) * stride + c0 - 1, side="right")
    last = np.searchsorted(k_start, (row + 1) * stride + c1 + 1, side="left")
    cnt = np.maximum(last - first, 0)
    if cnt.any():
        i = np.repeat(np.arange(lab.size), cnt)
        j = first[i] + np.arange(i.size) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        pa.append(lab[i])
        pb.append(lab[j])
    a = np.concatenate(pa).astype(np.int64)
    b = np.concatenate(pb).astype(np.int64)
    diff = a != b
    a, b = a[diff], b[diff]
    return _unique(np.minimum(a, b) * (n + 1) + np.maximum(a, b))


def _label_boxes(labels: NDArray[np.int32], n: int) -> list[tuple[slice, slice] | None]:
    """Bounding box of each label ``1..n`` (index ``label - 1``; None when absent)."""
    t = _label_table(labels, n, pairs=False)
    present = (t.count[1:] > 0).tolist()
    r0, r1, c0, c1 = (v[1:].tolist() for v in (t.r0, t.r1, t.c0, t.c1))
    return [(slice(r0[i], r1[i]), slice(c0[i], c1[i])) if present[i] else None for i in range(n)]


def _finish(labels: NDArray[np.int32], spec: GridSpec, *, min_px: float = 0.0) -> RoomSegmentation:
    """The segmentation of a label image.

    Labels under ``min_px`` cells are dropped and the rest renumbered ``1..K`` by the lower-left
    corner of their bounding box (row, then column); areas, centroids, masks and adjacency come
    from one :func:`_label_table`. ``labels`` is not modified.
    """
    n = int(labels.max()) if labels.size else 0
    if n == 0:
        return RoomSegmentation(labels=labels, spec=spec, rooms=(), adjacency=())
    t = _label_table(labels, n)
    old = np.flatnonzero(t.count >= max(min_px, 1.0))
    old = old[old > 0]
    old = old[np.lexsort((old, t.c0[old], t.r0[old]))]
    lut = np.zeros(n + 1, dtype=np.int32)
    lut[old] = np.arange(1, old.size + 1, dtype=np.int32)
    if old.size != n or np.any(lut[1:] != np.arange(1, n + 1)):
        labels = _relabel(labels, lut)
    res = spec.resolution_m
    x0, y0 = spec.origin_xy
    rooms = []
    columns = (t.count, t.r0, t.r1, t.c0, t.c1, t.sum_r, t.sum_c)
    for new, (size, r0, r1, c0, c1, sr, sc) in enumerate(
        zip(*(v[old].tolist() for v in columns), strict=True), start=1
    ):
        box = (slice(r0, r1), slice(c0, c1))
        rooms.append(
            RoomRegion(
                label=new,
                area_m2=size * spec.cell_area_m2,
                centroid_xy=(
                    float(x0 + (c0 + float(sc - c0 * size) / size + 0.5) * res),
                    float(y0 + (r0 + float(sr - r0 * size) / size + 0.5) * res),
                ),
                mask=labels[box] == new,
                mask_spec=_sub_spec(spec, box),
            )
        )
    pa, pb = lut[t.pairs // (n + 1)], lut[t.pairs % (n + 1)]
    both = (pa > 0) & (pb > 0)
    adjacency = sorted(
        zip(np.minimum(pa, pb)[both].tolist(), np.maximum(pa, pb)[both].tolist(), strict=True)
    )
    return RoomSegmentation(
        labels=labels, spec=spec, rooms=tuple(rooms), adjacency=tuple(adjacency)
    )


def _relabel(labels: NDArray[np.int32], lut: NDArray[np.int32]) -> NDArray[np.int32]:
    """``lut[labels]`` as a new int32 image (``labels`` in ``0 .. len(lut) - 1``).

    With fewer than 256 labels the lookup runs on bytes (``cv2.LUT``), which avoids numpy
    converting the whole image to 8-byte indices first: a third of the time on a floor.
    """
    import cv2

    if lut.size <= 256:
        table = np.zeros(256, dtype=np.uint8)
        table[: lut.size] = lut
        small = np.asarray(cv2.LUT(labels.astype(np.uint8), table))
        as_int: NDArray[np.int32] = small.astype(np.int32)
        return as_int
    out: NDArray[np.int32] = np.take(lut, labels)
    return out


def _l1_distance(space: NDArray[np.bool_]) -> NDArray[np.float32]:
    """City-block distance of each cell of ``space`` to the nearest non-space cell (or edge)."""
    import cv2

    h, w = space.shape
    pad = np.zeros((h + 2, w + 2), dtype=np.uint8)
    pad[1:-1, 1:-1] = space
    out: NDArray[np.float32] = np.ascontiguousarray(
        cv2.distanceTransform(pad, cv2.DIST_L1, 3)[1:-1, 1:-1]
    )
    return out


def _seed_and_flood(
    space: NDArray[np.bool_],
    spec: GridSpec,
    p: RoomParams,
    post: Callable[[NDArray[np.int32], NDArray[np.bool_], GridSpec], NDArray[np.int32]]
    | None = None,
) -> NDArray[np.int32]:
    """Watershed labels of ``space``.

    When ``seed_resolution_m`` is at least twice the map resolution, seeds and watershed are
    computed on that coarser grid (a coarse cell is free when all its cells are; the dilation
    count is scaled so that the erosion depth in metres is the same), ``post`` (the merges)
    runs on the coarse labels, the labels are upsampled, and the cells the coarse grid could
    not hold (beside walls, in gaps narrower than a coarse cell) are flooded at full
    resolution. Boundaries move by at most one coarse cell.
    """
    import cv2

    f = int(round(p.seed_resolution_m / spec.resolution_m))
    if f < 2:
        dist = _l1_distance(space)
        seeds = _seeds(space, dist, spec, p)
        lab = _flood(seeds, dist, space)
        return post(lab, space, spec) if post is not None else lab
    h, w = space.shape
    H, W = -(-h // f), -(-w // f)
    padded = np.zeros((H * f, W * f), dtype=bool)
    padded[:h, :w] = space
    coarse = padded[::f, ::f].copy()
    for i in range(f):
        for j in range(f):
            if i or j:
                coarse &= padded[i::f, j::f]
    cspec = GridSpec(origin_xy=spec.origin_xy, resolution_m=spec.resolution_m * f, shape=(H, W))
    cp = p.model_copy(update={"max_iterations": max(-(-p.max_iterations // f), 1)})
    cdist = _l1_distance(coarse)
    clab = _flood(_seeds(coarse, cdist, cspec, cp), cdist, coarse)
    if post is not None:
        clab = post(clab, coarse, cspec)
    # Upsample (nearest, an exact integer factor) into the flood's padded buffer, on the free
    # cells only.
    lab = np.zeros((h + 2, w + 2), dtype=np.int32)
    up = cv2.resize(clab, (W * f, H * f), interpolation=cv2.INTER_NEAREST_EXACT)[:h, :w]
    np.multiply(up, space, out=lab[1:-1, 1:-1])
    todo = np.flatnonzero(space & (up == 0))
    return _flood_padded(lab, _l1_distance_at(space, todo, 2 * f), todo)


def _l1_distance_at(
    space: NDArray[np.bool_], cells: NDArray[np.intp], steps: int
) -> NDArray[np.float32]:
    """:func:`_l1_distance` of ``space`` at the flat indices ``cells`` only.

    The distance exceeds ``j`` exactly on the ``j``-fold erosion of ``space`` by a 3 × 3 cross
    (the grid's edge counts as background): when no cell is left after at most ``steps``
    erosions, the distances are counted from them, without the whole transform. (The cells
    the coarse grid of :func:`_seed_and_flood` could not hold are within ``2 (f - 1)`` cells
    of the background.)
    """
    import cv2

    if cells.size == 0:
        return np.zeros(0, dtype=np.float32)
    h, w = space.shape
    level = np.zeros((h + 2, w + 2), dtype=np.uint8)
    level[1:-1, 1:-1] = space
    at = cells + 2 * (cells // w) + w + 3  # the cells in the padded grid
    out = np.ones(cells.size, dtype=np.float32)
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    for _ in range(steps):
        level = cv2.erode(level, cross, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        inside = level.ravel()[at].view(bool)
        if not inside.any():
            return out
        out += inside
    full: NDArray[np.float32] = _l1_distance(space).ravel()[cells]
    return full


def _flood(
    seeds: NDArray[np.int32], dist: NDArray[np.float32], space: NDArray[np.bool_]
) -> NDArray[np.int32]:
    """Watershed of ``-dist`` from ``seeds`` inside ``space`` (4-connected priority flood).

    Cells are visited from the deepest distance level to the shallowest; a cell takes the label
    of a labelled 4-neighbour (the larger on ties), and cells of one level are swept until no
    more change, so a level is flooded completely before the next. Cells that no seed reaches
    through ``space`` stay 0.
    """
    h, w = space.shape
    lab = np.zeros((h + 2, w + 2), dtype=np.int32)
    lab[1:-1, 1:-1] = seeds
    todo = np.flatnonzero(space & (seeds == 0))
    return _flood_padded(lab, dist.ravel()[todo], todo)


def _flood_padded(
    lab: NDArray[np.int32], dist: NDArray[np.float32], todo: NDArray[np.intp]
) -> NDArray[np.int32]:
    """:func:`_flood` on a label buffer padded by one 0 cell (filled in place; its inside is
    returned), ``todo`` = flat indices (unpadded grid) of the cells to flood and ``dist``
    their distances (same length)."""
    W = lab.shape[1]
    w = W - 2
    out: NDArray[np.int32] = lab[1:-1, 1:-1]
    if todo.size == 0:
        return out
    flat = lab.ravel()
    key = dist.astype(np.int32)
    # A cell is kept as its index in ``lab`` minus W + 1, so that its four neighbours are the
    # same index into four views of ``lab``: no index arithmetic in the sweeps.
    idx = todo + 2 * (todo // w)
    top = int(key.max())
    # (A one-byte key halves the radix sort when the levels fit.)
    depth = (top - key).astype(np.uint8 if top < 256 else np.uint16)
    # Within a level the sweeps are synchronous, so the order of its cells does not matter.
    idx = idx[np.argsort(depth, kind="stable")]
    ends = np.cumsum(np.bincount(depth, minlength=top + 1)).tolist()
    up, left, right, down = flat[1:], flat[W:], flat[W + 2 :], flat[2 * W + 1 :]
    home = flat[W + 1 :]
    start = 0
    pending = idx[:0]
    for end in ends:
        cand = np.concatenate([pending, idx[start:end]]) if pending.size else idx[start:end]
        start = end
        while cand.size:
            m = np.take(up, cand)
            np.maximum(m, np.take(left, cand), out=m)
            np.maximum(m, np.take(right, cand), out=m)
            np.maximum(m, np.take(down, cand), out=m)
            got = m > 0
            n_got = int(np.count_nonzero(got))
            if n_got == 0:
                break
            if n_got == cand.size:
                home[cand] = m
                cand = cand[:0]
                break
            home[cand[got]] = m[got]
            cand = cand[~got]
        pending = cand
    return out


def _door_like(
    cells: NDArray[np.int64],
    blocked: NDArray[np.bool_],
    thin: NDArray[np.bool_],
    run: int,
) -> bool:
    """Whether a contact piece (cells, (N, 2) row/col) is a gap in a wall line.

    Walking on from one end of the piece along its main axis must stay on thin wall for ``run``
    cells (the wall continues in line with the gap; one cell of lateral tolerance), and the other
    end must be blocked right away (the other jamb: wall, a corner or furniture). A border from
    furniture to a wall it meets at an angle has no in-line wall at either end.
    """
    c = cells.astype(np.float64)
    mean = c.mean(axis=0)
    cov = np.cov((c - mean).T) if len(c) > 1 else np.eye(2)
    _, vecs = np.linalg.eigh(cov)
    u = vecs[:, -1]
    nrm = np.array([-u[1], u[0]])
    t = (c - mean) @ u
    h, w = blocked.shape

    lat = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])[:, None, None] * nrm[None, None, :]

    def hits(mask: NDArray[np.bool_], end: float, sign: float, n: int) -> NDArray[np.bool_]:
        steps = end + sign * np.arange(1, n + 1, dtype=np.float64)
        base = mean[None, :] + steps[:, None] * u[None, :]
        q = np.floor(base[None, :, :] + lat + 0.5).astype(np.int64)  # (5, n, 2)
        ok = (q[..., 0] >= 0) & (q[..., 0] < h) & (q[..., 1] >= 0) & (q[..., 1] < w)
        val = np.zeros(ok.shape, dtype=bool)
        val[ok] = mask[q[..., 0][ok], q[..., 1][ok]]
        out: NDArray[np.bool_] = np.any(val, axis=0)
        return out

    ends = ((float(t.min()), -1.0), (float(t.max()), 1.0))
    wall = [bool(hits(thin, e, sg, run).all()) for e, sg in ends]
    jamb = [bool(hits(blocked, e, sg, 2).any()) for e, sg in ends]
    return (wall[0] and jamb[1]) or (wall[1] and jamb[0])


def _merge_furniture(
    labels: NDArray[np.int32],
    space: NDArray[np.bool_],
    thin: NDArray[np.bool_],
    run: int,
) -> NDArray[np.int32]:
    """Merge neighbours whose shared border is mostly not a gap in a wall line.

    On occupancy maps furniture is occupied like walls, so the erosion can split a furnished
    room at the gaps between furniture and between furniture and walls. Such a border ends on
    furniture or meets a wall at an angle; a doorway's border continues a wall line at both
    ends (:func:`_door_like`). The border of each touching pair is cut into pieces
    (8-connected); each piece of at least 4 cells is tested with :func:`_door_like` (the wall
    must continue in line for ``run`` cells), and pairs whose border is mostly not door-like
    are merged.
    """
    import cv2

    n = int(labels.max())
    if n < 2:
        return labels
    k3 = np.ones((3, 3), np.uint8)
    blocked = ~space
    keys_l: list[NDArray[np.int64]] = []
    cells_l: list[NDArray[np.intp]] = []
    for codes, first, second in _borders(labels):
        keys_l += [codes, codes]
        cells_l += [first, second]
    keys = np.concatenate(keys_l)
    pts_all = np.stack(np.divmod(np.concatenate(cells_l), labels.shape[1]), 1)
    order = np.argsort(keys, kind="stable")
    keys, pts_all = keys[order], pts_all[order]
    uniq, first = np.unique(keys, return_index=True)
    bounds = [*first.tolist(), len(keys)]
    sets = _UnionFind(n)
    find = sets.find
    for j, code in enumerate(uniq.tolist()):
        pts = np.unique(pts_all[bounds[j] : bounds[j + 1]], axis=0)
        r0, c0 = pts.min(axis=0)
        r1, c1 = pts.max(axis=0)
        mask = np.zeros((r1 - r0 + 3, c1 - c0 + 3), np.uint8)
        mask[pts[:, 0] - r0 + 1, pts[:, 1] - c0 + 1] = 1
        npc, comp = cv2.connectedComponents(cv2.dilate(mask, k3), connectivity=8)
        door, other = 0, 0
        ids = comp[pts[:, 0] - r0 + 1, pts[:, 1] - c0 + 1]
        for i in range(1, npc):
            piece = pts[ids == i]
            if len(piece) < 4:
                continue
            if _door_like(piece, blocked, thin, run):
                door += len(piece)
            else:
                other += len(piece)
        if other > door:  # mostly not door-like: one room
            x, y = find(code // (n + 1)), find(code % (n + 1))
            if x != y:
                sets.union(x, y)
    return sets.relabel(labels)


def _segment_labels(
    wall: NDArray[np.bool_],
    scene: NDArray[np.bool_],
    spec: GridSpec,
    p: RoomParams,
    thin: NDArray[np.bool_] | None = None,
    *,
    occupancy: bool = False,
) -> NDArray[np.int32]:
    """Watershed labels (not renumbered; :func:`_finish` does that) of ``scene & ~wall``."""
    labels = np.zeros(spec.shape, dtype=np.int32)
    space = scene & ~wall
    box = _bbox(space, 1)
    if box is None:
        return labels
    sub_space = np.ascontiguousarray(space[box])
    sub_spec = _sub_spec(spec, box)

    def merges(lab: NDArray[np.int32], sp: NDArray[np.bool_], gs: GridSpec) -> NDArray[np.int32]:
        if not lab.any():
            return lab
        lab = _merge_small(lab, _area_px(p.min_room_area_m2, gs))
        if occupancy and p.merge_saddle_ratio > 0:
            lab = _merge_dynamics(lab, sp, gs, p.merge_saddle_ratio)
        return lab

    flooded = _seed_and_flood(sub_space, sub_spec, p, merges)
    if not flooded.any():
        return labels
    if thin is not None:
        run = max(int(round(p.door_wall_run_m / spec.resolution_m)), 2)
        flooded = _merge_furniture(flooded, sub_space, np.ascontiguousarray(thin[box]), run)
    if not occupancy and p.merge_ratio > 0:
        flooded = _merge_open(flooded, sub_space, p.merge_ratio)
    labels[box] = flooded
    return labels


def segment_rooms(
    wall_mask: ArrayLike,
    scene_mask: ArrayLike,
    spec: GridSpec,
    *,
    params: RoomParams | None = None,
) -> RoomSegmentation:
    """Segment a scene into rooms by background dilation and watershed (the paper's method).

    Segments under ``min_room_area_m2`` join a neighbour, then neighbours whose shared border is
    as wide as the smaller one merge (``merge_ratio``); the relative-width and furniture merges
    are for occupancy maps (:func:`segment_occupancy`).

    Parameters
    ----------
    wall_mask : array_like of bool, shape spec.shape
        Wall cells.
    scene_mask : array_like of bool, shape spec.shape
        The whole scene (walls included or not); everything else is background.
    spec : GridSpec
        The grid of both masks.
    params : RoomParams, optional
        Defaults from DESIGN.md §4.

    Returns
    -------
    RoomSegmentation
        Labels 1..K over ``scene_mask & ~wall_mask`` (0 on walls and background).

    Examples
    --------
    >>> import numpy as np
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=(40, 40))
    >>> wall = np.zeros((40, 40), dtype=bool); wall[:, 20] = True
    >>> seg = segment_rooms(wall, np.ones((40, 40), dtype=bool), spec)
    >>> [r.label for r in seg.rooms], seg.adjacency
    ([1, 2], ())
    """
    p = _params(params)
    wall = _grid(wall_mask, "wall_mask", spec, bool)
    scene = _grid(scene_mask, "scene_mask", spec, bool)
    return _finish(_segment_labels(wall, scene, spec, p), spec)


def segment_occupancy(
    occupied: ArrayLike,
    free: ArrayLike,
    spec: GridSpec,
    *,
    params: RoomParams | None = None,
) -> RoomSegmentation:
    """Segment a robot occupancy map (unknown = neither occupied nor free) into rooms.

    Occupied blobs up to ``speckle_max_area_m2`` (speckle), free-standing furniture
    (``blob_max_area_m2``) and unknown pockets whose neighbours are all free, up to
    ``fill_unknown_max_area_m2`` and ``fill_unknown_max_side_m`` (sensor dropouts), are passable
    for the seeds and the watershed; every other occupied cell is a wall and every other unknown
    cell is background. Only free cells are labelled, and rooms under
    ``min_room_area_m2`` of free cells are dropped.

    Parameters
    ----------
    occupied, free : array_like of bool, shape spec.shape
        Occupied and free cells (disjoint; a cell that is both counts as occupied).
    spec : GridSpec
        The grid.
    params : RoomParams, optional
        Defaults from DESIGN.md §4.

    Returns
    -------
    RoomSegmentation
        Labels 1..K over the free space.
    """
    p = _params(params)
    occ = _grid(occupied, "occupied", spec, bool)
    fr = _grid(free, "free", spec, bool) & ~occ
    # One labelling of the occupied components serves speckle and free-standing furniture.
    speckle_px = _area_px(p.speckle_max_area_m2, spec)
    blob_px = _area_px(p.blob_max_area_m2, spec)
    parts = _small_parts(occ, max(speckle_px, blob_px), connectivity=8)
    area = np.bincount(parts.cell_labels, minlength=parts.chosen.size)
    speck = parts.chosen & (area <= speckle_px)
    wall = occ.copy()
    wall.ravel()[parts.cells[speck[parts.cell_labels]]] = False
    if p.blob_max_area_m2 > 0:
        wall &= ~_free_standing(wall, spec, p, parts=parts, candidates=parts.chosen & ~speck)
    thin = _thin_walls(wall, spec, p) if p.furniture_min_width_m > 0 else None
    # Speckle, free-standing furniture and small unknown dropouts surrounded by free space are
    # passable (they must not split a room), but only free cells are ever labelled: unknown
    # never becomes a room.
    speckle = occ & ~wall
    dropout = _free_pockets(
        fr | speckle,
        ~(fr | occ),
        _area_px(p.fill_unknown_max_area_m2, spec),
        p.fill_unknown_max_side_m / spec.resolution_m,
    )
    passable = speckle | dropout
    labels = _segment_labels(wall, fr | passable, spec, p, thin, occupancy=True)
    labels[passable] = 0
    return _finish(labels, spec, min_px=_area_px(p.min_room_area_m2, spec))


def _free_standing(
    wall: NDArray[np.bool_],
    spec: GridSpec,
    p: RoomParams,
    *,
    parts: _Parts | None = None,
    candidates: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """The cells of the free-standing furniture blobs of ``wall`` (:class:`RoomParams`
    ``blob_max_area_m2``): compact components (8-connected) that fit the size window and
    keep ``blob_gap_m`` clear of every occupied cell that is not such a blob itself.

    ``parts`` (small components of a mask whose components in ``wall`` are the same) and
    ``candidates`` (per label, those in ``wall``) save a labelling; by default ``wall`` is
    labelled here."""
    import cv2

    blob_px = _area_px(p.blob_max_area_m2, spec)
    if parts is None:
        parts = _small_parts(wall, blob_px, connectivity=8)
    if candidates is None:
        candidates = parts.chosen
    if parts.cells.size == 0:
        return np.zeros_like(wall)
    res = float(spec.resolution_m)
    r0, r1, c0, c1 = parts.box
    long_side = np.maximum(r1 - r0, c1 - c0) * res
    short_side = np.minimum(r1 - r0, c1 - c0) * res
    area = np.bincount(parts.cell_labels, minlength=parts.chosen.size)
    box_area = np.maximum((r1 - r0) * (c1 - c0), 1)
    ok = (
        candidates
        & (area <= blob_px)
        & parts.inner()
        & (long_side <= p.blob_max_side_m + 1e-9)
        & (short_side >= p.blob_min_side_m - 1e-9)
        & (2 * area >= box_area)
    )
    blobs = parts.take(ok)
    if p.blob_gap_m > 0 and blobs.any():
        k = 2 * max(int(round(p.blob_gap_m / res)), 1) + 1
        disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
        near = cv2.dilate((wall & ~blobs).view(np.uint8), disc).view(bool) & blobs
        if near.any():
            ok[_unique(parts.labels[near]).astype(np.intp)] = False
            blobs = parts.take(ok)
    return blobs


def _free_pockets(
    free: NDArray[np.bool_], unknown: NDArray[np.bool_], max_px: float, max_side: float
) -> NDArray[np.bool_]:
    """Unknown components (4-connected) whose neighbours are all free: dropouts, not walls.

    A component qualifies when it has at most ``max_px`` cells and its bounding box is at most
    ``max_side`` cells long on both sides (a longer one may be a wall drawn in grey).
    """
    import cv2

    if max_px < 1 or not unknown.any():
        return np.zeros_like(unknown)
    parts = _small_parts(unknown, max_px, connectivity=4)
    r0, r1, c0, c1 = parts.box
    ok = parts.inner() & (np.maximum(r1 - r0, c1 - c0) <= max_side)
    if not ok.any():
        return np.zeros_like(unknown)
    # Work in the candidates' bounding box, grown by 2 cells so that their rings are inside.
    win = (
        slice(max(int(r0[ok].min()) - 2, 0), int(r1[ok].max()) + 2),
        slice(max(int(c0[ok].min()) - 2, 0), int(c1[ok].max()) + 2),
    )
    lab = parts.labels
    lab_w = lab[win]
    cand = np.take(ok, lab_w)
    # A pocket touching anything but free space (a wall, other unknown) is not a dropout.
    other = ~cand & ~free[win]
    near = cv2.dilate(other.view(np.uint8), np.ones((3, 3), np.uint8)).view(bool) & cand
    if near.any():
        ok[lab_w[near]] = False
    out = np.zeros_like(unknown)
    out[win] = np.take(ok, lab_w)
    return out


def _thin_walls(occ: NDArray[np.bool_], spec: GridSpec, p: RoomParams) -> NDArray[np.bool_]:
    """Occupied cells that look like walls: thin structures, bridged behind furniture.

    Blobs at least ``furniture_min_width_m`` thick in every direction (a morphological opening
    with a disc of that diameter) are furniture and become part of the room. Wall lines hidden
    behind furniture are restored by closing the remaining thin walls along rows and columns
    over ``wall_bridge_m`` and keeping the bridged cells that were occupied (door gaps are free,
    so they stay open).
    """
    import cv2

    d = max(int(round(p.furniture_min_width_m / spec.resolution_m)), 1)
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (d, d))
    o8 = occ.view(np.uint8)
    blobs = cv2.morphologyEx(o8, cv2.MORPH_OPEN, disc)
    rim = max(int(round(0.1 / spec.resolution_m)), 1)
    near = cv2.dilate(blobs, np.ones((2 * rim + 1, 2 * rim + 1), np.uint8)).astype(bool)
    thin = occ & ~near
    n = max(int(round(p.wall_bridge_m / spec.resolution_m)), 1) | 1
    t8 = thin.view(np.uint8)
    rows = cv2.morphologyEx(t8, cv2.MORPH_CLOSE, np.ones((1, n), np.uint8)).astype(bool)
    cols = cv2.morphologyEx(t8, cv2.MORPH_CLOSE, np.ones((n, 1), np.uint8)).astype(bool)
    out: NDArray[np.bool_] = thin | ((rows | cols) & occ)
    return out


def wall_mask_from_evidence(
    wall_evidence: ArrayLike, spec: GridSpec, *, params: RoomParams | None = None
) -> NDArray[np.bool_]:
    """Wall cells of a 2.5-D map from its wall-slice evidence.

    The evidence (share of wall-slice height bins hit, in [0, 1]) is smoothed with a Gaussian
    of ``wall_sigma_m`` and thresholded at ``wall_threshold`` × its maximum (the paper's
    histogram rule); a cell also needs raw evidence >= ``wall_min_evidence`` somewhere within
    ``wall_sigma_m`` (an absolute floor, possible because the evidence is already normalised).

    Parameters
    ----------
    wall_evidence : array_like of float, shape spec.shape
        In [0, 1]; NaN counts as 0.
    spec : GridSpec
        The grid.
    params : RoomParams, optional
        Thresholds.

    Returns
    -------
    ndarray of bool, shape spec.shape

    Examples
    --------
    >>> import numpy as np
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=(5, 9))
    >>> ev = np.zeros((5, 9)); ev[:, 4] = 1.0; ev[:, 1] = 0.4   # a wall and a sofa back
    >>> wall_mask_from_evidence(ev, spec)[2].astype(int).tolist()
    [0, 0, 0, 1, 1, 1, 0, 0, 0]
    """
    import cv2

    p = _params(params)
    ev = _grid(wall_evidence, "wall_evidence", spec, np.float32)
    ev = np.nan_to_num(ev, nan=0.0).clip(0.0, 1.0)
    sigma_px = p.wall_sigma_m / spec.resolution_m
    if sigma_px > 0:
        smooth = cv2.GaussianBlur(ev, (0, 0), sigmaX=sigma_px, borderType=cv2.BORDER_CONSTANT)
        r = max(int(round(sigma_px)), 1)
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        near_max = cv2.dilate(ev, k)
    else:
        smooth, near_max = ev, ev
    top = float(smooth.max()) if smooth.size else 0.0
    if top <= 0:
        return np.zeros(spec.shape, dtype=bool)
    out: NDArray[np.bool_] = (smooth >= p.wall_threshold * top) & (near_max >= p.wall_min_evidence)
    return out


def segment_map_arrays(
    wall_evidence: ArrayLike,
    observed: ArrayLike,
    obstacle: ArrayLike,
    free: ArrayLike,
    spec: GridSpec,
    *,
    params: RoomParams | None = None,
) -> RoomSegmentation:
    """Segment the 2.5-D map (``strive.mapping.OccupancyMap`` arrays) into rooms.

    Walls come from :func:`wall_mask_from_evidence`; the scene is every observed cell, so
    furniture (obstacles that are not walls) lies inside rooms and cannot split them, and small
    unobserved pockets enclosed by observed cells (occlusion shadows) are filled into the scene.

    Parameters
    ----------
    wall_evidence : array_like of float, shape spec.shape
    observed, obstacle, free : array_like of bool, shape spec.shape
    spec : GridSpec
    params : RoomParams, optional

    Returns
    -------
    RoomSegmentation
    """
    p = _params(params)
    obs = _grid(observed, "observed", spec, bool)
    _grid(obstacle, "obstacle", spec, bool)
    fr = _grid(free, "free", spec, bool)
    wall = wall_mask_from_evidence(wall_evidence, spec, params=p)
    scene = obs | fr
    scene = scene | _fill_small_holes(scene | wall, _area_px(p.fill_unknown_max_area_m2, spec))
    return segment_rooms(wall, scene, spec, params=p)


# --------------------------------------------------------------------------- frontiers

_FRONTIER_MARGIN_M = 0.1
_FRONTIER_HOLE_M2 = 1.5


def classify_frontier(
    points_xy: ArrayLike,
    labels: ArrayLike,
    spec: GridSpec,
    *,
    blocked: ArrayLike | None = None,
    inner_share: float = 0.6,
    margin_m: float = _FRONTIER_MARGIN_M,
    max_hole_area_m2: float = _FRONTIER_HOLE_M2,
) -> FrontierKind:
    """Whether a frontier cluster is *true* (room boundary) or *inner* (occlusion inside a room).

    Rule: the *room masks* are the labelled cells plus the unknown pockets they enclose, where a
    pocket is a component of cells that are neither labelled nor ``blocked`` (walls, furniture),
    does not touch the grid border and has at most ``max_hole_area_m2`` (a shadow behind a sofa,
    bounded by room, sofa and wall). A frontier cell lies *inside* when every cell within
    ``margin_m`` of it is in the room masks or blocked: a frontier looking into open unknown
    space (a doorway, the unseen part of a room, beyond the map edge) is on a room boundary. The
    cluster is inner when more than ``inner_share`` of its cells are inside.

    Parameters
    ----------
    points_xy : array_like, shape (N, 2)
        World ``(x, y)`` of the cluster's cells, metres.
    labels : array_like of int, shape spec.shape
        Room labels (0 = no room).
    spec : GridSpec
        The grid of ``labels``.
    blocked : array_like of bool, shape spec.shape, optional
        Walls and obstacles, which enclose pockets together with the rooms.
    inner_share : float
        Share of inside cells above which the cluster is inner (paper: 0.6).
    margin_m : float
        Neighbourhood radius that must be room or blocked, metres.
    max_hole_area_m2 : float
        Largest enclosed unknown pocket counted as part of a room.

    Returns
    -------
    {'true', 'inner'}

    Examples
    --------
    >>> import numpy as np
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(20, 20))
    >>> lab = np.zeros((20, 20), dtype=np.int32); lab[2:18, 2:18] = 1
    >>> lab[9:11, 9:11] = 0                      # an unseen pocket in the middle of the room
    >>> classify_frontier([[0.85, 0.95], [0.85, 1.05]], lab, spec)
    'inner'
    >>> classify_frontier([[0.25, 0.95], [0.25, 1.05]], lab, spec)   # at the room's edge
    'true'
    """
    pts, share = _frontier_args(points_xy, inner_share)
    margin = check_positive(margin_m, "margin_m", allow_zero=True)
    check_positive(max_hole_area_m2, "max_hole_area_m2", allow_zero=True)
    lab = check_array(labels, "labels", shape=spec.shape)
    blk = (
        np.zeros(spec.shape, dtype=bool)
        if blocked is None
        else check_array(blocked, "blocked", shape=spec.shape, dtype=bool)
    )
    if pts.shape[0] == 0:
        return "true"
    return _frontier_kind(
        pts, _inside_mask(lab > 0, blk, spec, margin, max_hole_area_m2), spec, share
    )


def _frontier_args(points_xy: ArrayLike, inner_share: float) -> tuple[NDArray[np.float64], float]:
    pts = check_array(points_xy, "points_xy", ndim=2, dtype=np.float64, finite=True)
    if pts.shape[1] != 2:
        raise InputError(f"points_xy must have shape (N, 2); got shape {pts.shape}")
    return pts, check_in_range(inner_share, "inner_share", 0.0, 1.0)


def _frontier_kind(
    pts: NDArray[np.float64], inside: NDArray[np.bool_], spec: GridSpec, share: float
) -> FrontierKind:
    """``'inner'`` when more than ``share`` of the cells of ``pts`` are ``inside``."""
    cells = world_to_cell(pts, spec)
    ok = cells_in_bounds(cells, spec)
    hits = np.zeros(len(cells), dtype=bool)
    hits[ok] = inside[cells[ok, 0], cells[ok, 1]]
    return "inner" if hits.mean() > share else "true"


def _inside_mask(
    room: NDArray[np.bool_],
    blocked: NDArray[np.bool_],
    spec: GridSpec,
    margin_m: float,
    max_hole_area_m2: float,
) -> NDArray[np.bool_]:
    import cv2

    solid = room | blocked
    rooms = room | _fill_small_holes(solid, _area_px(max_hole_area_m2, spec))
    ok: NDArray[Any] = (rooms | blocked).view(np.uint8)
    r = int(np.ceil(margin_m / spec.resolution_m - 1e-9))
    if r > 0:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        ok = cv2.erode(ok, k, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    out: NDArray[np.bool_] = ok.astype(bool) & rooms
    return out


# --------------------------------------------------------------------------- stable ids


def _shift_into(
    old: NDArray[np.int32], old_spec: GridSpec, new_spec: GridSpec
) -> NDArray[np.int32]:
    """``old`` labels resampled into ``new_spec`` (same resolution; origins differ by whole cells)."""
    res = new_spec.resolution_m
    if not np.isclose(old_spec.resolution_m, res):
        raise InputError(
            f"spec.resolution_m changed from {old_spec.resolution_m} to {res}; the room layer "
            "needs one resolution"
        )
    out: NDArray[np.int32] = resample_to_grid(old, old_spec, new_spec)
    return out


def match_room_ids(
    new_labels: ArrayLike, old_labels: ArrayLike, *, min_overlap: float = 0.2
) -> dict[int, int]:
    """Match new labels to old ones by overlap (one to one, greedily by overlapping cells).

    A new label maps to the old label it shares the most cells with, provided the shared cells
    are at least ``min_overlap`` of the smaller of the two; pairs are taken in order of shared
    cells so that when a room splits the larger part keeps the id and when two merge the id of
    the larger overlap survives.

    Parameters
    ----------
    new_labels, old_labels : array_like of int, same shape
        Label images on the same grid (0 = none).
    min_overlap : float
        Least share of the smaller region that must overlap.

    Returns
    -------
    dict
        ``{new_label: old_label}`` for matched labels only.

    Examples
    --------
    >>> import numpy as np
    >>> old = np.array([[1, 1, 2, 2]]); new = np.array([[5, 5, 5, 7]])
    >>> match_room_ids(new, old)
    {5: 1, 7: 2}
    """
    a = check_array(new_labels, "new_labels", ndim=2, dtype=np.int64)
    b = check_array(old_labels, "old_labels", shape=a.shape, dtype=np.int64)
    share = check_in_range(min_overlap, "min_overlap", 0.0, 1.0)
    m = (a > 0) & (b > 0)
    if not m.any():
        return {}
    na = np.bincount(a.ravel())
    nb = np.bincount(b.ravel())
    width = int(b.max()) + 1
    codes, counts = np.unique(a[m] * width + b[m], return_counts=True)
    order = np.argsort(-counts, kind="stable")
    used_new: set[int] = set()
    used_old: set[int] = set()
    out: dict[int, int] = {}
    for i in order.tolist():
        x, y = divmod(int(codes[i]), width)
        if x in used_new or y in used_old:
            continue
        if counts[i] < share * min(na[x], nb[y]):
            continue
        out[x] = y
        used_new.add(x)
        used_old.add(y)
    return out


class RoomLayer:
    """The incremental room layer: re-segments the growing map and keeps room ids stable.

    Ids are what the VLM sees ("Room 3"): small positive integers, kept by overlap matching
    (:func:`match_room_ids`) from one update to the next and never reused for another room.

    Parameters
    ----------
    params : RoomParams, optional
        Segmentation parameters.

    Examples
    --------
    >>> import numpy as np
    >>> from strive.core.grid import GridSpec
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=(40, 80))
    >>> ev = np.zeros((40, 80), dtype=np.float32); ev[:, 40] = 1.0; ev[18:24, 40] = 0.0
    >>> seen = np.ones((40, 80), dtype=bool)
    >>> layer = RoomLayer()
    >>> seg = layer.update(wall_evidence=ev, observed=seen, obstacle=ev > 0, free=ev == 0, spec=spec)
    >>> len(seg.rooms), layer.room_at((0.5, 1.0)), layer.room_at((3.5, 1.0))
    (2, 1, 2)
    """

    def __init__(self, params: RoomParams | None = None) -> None:
        self._params = _params(params)
        self._seg: RoomSegmentation | None = None
        self._blocked: NDArray[np.bool_] | None = None
        self._inside: NDArray[np.bool_] | None = None
        self._next_id = 1

    @property
    def params(self) -> RoomParams:
        """The segmentation parameters."""
        return self._params

    @property
    def segmentation(self) -> RoomSegmentation | None:
        """The latest segmentation (labels are stable ids), or None before the first update."""
        return self._seg

    def update(
        self,
        *,
        wall_evidence: ArrayLike,
        observed: ArrayLike,
        obstacle: ArrayLike,
        free: ArrayLike,
        spec: GridSpec,
    ) -> RoomSegmentation:
        """Re-segment the map and return the segmentation with stable ids as labels.

        The grid may have grown since the last call (its origin shifts by whole cells); the work
        is limited to the bounding box of the observed cells.
        """
        seg = segment_map_arrays(wall_evidence, observed, obstacle, free, spec, params=self._params)
        obst = _grid(obstacle, "obstacle", spec, bool)
        self._blocked = obst | wall_mask_from_evidence(wall_evidence, spec, params=self._params)
        return self._adopt(seg)

    def update_segmentation(
        self, seg: RoomSegmentation, *, blocked: ArrayLike | None = None
    ) -> RoomSegmentation:
        """Adopt a segmentation made elsewhere (e.g. :func:`segment_occupancy`) with stable ids."""
        self._blocked = (
            None if blocked is None else _grid(blocked, "blocked", seg.spec, bool).copy()
        )
        return self._adopt(seg)

    def _adopt(self, seg: RoomSegmentation) -> RoomSegmentation:
        new = seg.labels
        mapping: dict[int, int] = {}
        if self._seg is not None:
            old = _shift_into(self._seg.labels, self._seg.spec, seg.spec)
            mapping = match_room_ids(new, old)
        lut = np.zeros(int(new.max()) + 1, dtype=np.int32)
        for r in seg.rooms:
            if r.label in mapping:
                lut[r.label] = mapping[r.label]
            else:
                lut[r.label] = self._next_id
                self._next_id += 1
        labels = lut[new]
        rooms = tuple(
            sorted(
                (replace(r, label=int(lut[r.label])) for r in seg.rooms),
                key=lambda r: r.label,
            )
        )
        adjacency = tuple(
            sorted(
                {
                    (min(int(lut[a]), int(lut[b])), max(int(lut[a]), int(lut[b])))
                    for a, b in seg.adjacency
                }
            )
        )
        self._seg = RoomSegmentation(labels=labels, spec=seg.spec, rooms=rooms, adjacency=adjacency)
        self._inside = None  # classify_frontier's room masks, built on first use
        return self._seg

    def _require(self) -> RoomSegmentation:
        if self._seg is None:
            raise InputError("the room layer has no segmentation yet; call update() first")
        return self._seg

    def room_at(self, xy: ArrayLike) -> int | None:
        """The room id at world ``(x, y)``, or None outside every room (and outside the grid)."""
        seg = self._seg
        if seg is None:
            return None
        p = check_array(xy, "xy", shape=(2,), dtype=np.float64, finite=True)
        cell = world_to_cell(p, seg.spec)
        if not bool(cells_in_bounds(cell, seg.spec)):
            return None
        lab = int(seg.labels[cell[0], cell[1]])
        return lab or None

    def _assign(self, xy: NDArray[np.float64]) -> int | None:
        seg = self._require()
        spec = seg.spec
        cell = world_to_cell(xy, spec)
        r = int(np.ceil(self._params.viewpoint_radius_m / spec.resolution_m))
        r0, c0 = int(cell[0]) - r, int(cell[1]) - r
        win = seg.labels[max(r0, 0) : max(r0 + 2 * r + 1, 0), max(c0, 0) : max(c0 + 2 * r + 1, 0)]
        if win.size == 0 or not win.any():
            return None
        if cells_in_bounds(cell, spec) and seg.labels[cell[0], cell[1]] > 0:
            return int(seg.labels[cell[0], cell[1]])
        rr, cc = np.nonzero(win)
        d2 = (rr + max(r0, 0) - cell[0]) ** 2 + (cc + max(c0, 0) - cell[1]) ** 2
        i = int(np.argmin(d2))
        if d2[i] * spec.resolution_m**2 > self._params.viewpoint_radius_m**2 + 1e-12:
            return None
        return int(win[rr[i], cc[i]])

    def nodes(
        self,
        viewpoints: Sequence[ViewpointNode],
        viewpoint_has_true_frontier: Mapping[int, bool],
    ) -> tuple[tuple[RoomNode, ...], tuple[RoomViewpointEdge, ...]]:
        """Room nodes and room–viewpoint edges for the current segmentation.

        A viewpoint belongs to the room under it, else to the room of the nearest labelled cell
        within ``viewpoint_radius_m``, else to none. A room is explored (state 1) iff none of its
        viewpoints has a true frontier (a viewpoint missing from ``viewpoint_has_true_frontier``
        falls back to its own ``has_true_frontier``); a room with no viewpoint is unexplored.
        """
        # The scene-graph node models load with the first room nodes: segmenting a map (the
        # ``strive rooms`` path) does not build them.
        from strive.core.nodes import RoomNode, RoomViewpointEdge

        seg = self._require()
        members: dict[int, list[int]] = {r.label: [] for r in seg.rooms}
        edges: list[RoomViewpointEdge] = []
        for vp in viewpoints:
            room = self._assign(np.asarray(vp.position[:2], dtype=np.float64))
            if room is None or room not in members:
                continue
            members[room].append(vp.id)
            edges.append(RoomViewpointEdge(room_id=room, viewpoint_id=vp.id))
        flags = {
            vp.id: bool(viewpoint_has_true_frontier.get(vp.id, vp.has_true_frontier))
            for vp in viewpoints
        }
        nodes = []
        for r in seg.rooms:
            vps = members[r.label]
            explored = bool(vps) and not any(flags[v] for v in vps)
            ring = (
                tuple((float(x), float(y)) for x, y in list(r.polygon.exterior.coords)[:-1])
                if not r.polygon.is_empty
                else ()
            )
            nodes.append(
                RoomNode(
                    id=r.label,
                    polygon=ring,
                    area_m2=r.area_m2,
                    centroid=r.centroid_xy,
                    explored=explored,
                )
            )
        return tuple(nodes), tuple(edges)

    def classify_frontier(self, points_xy: ArrayLike, *, inner_share: float = 0.6) -> FrontierKind:
        """Classify a frontier cluster on the current segmentation (see :func:`classify_frontier`,
        default margin and pocket size; the room masks are built once per segmentation)."""
        seg = self._require()
        pts, share = _frontier_args(points_xy, inner_share)
        if pts.shape[0] == 0:
            return "true"
        if self._inside is None:
            blk = np.zeros(seg.spec.shape, bool) if self._blocked is None else self._blocked
            self._inside = _inside_mask(
                seg.labels > 0, blk, seg.spec, _FRONTIER_MARGIN_M, _FRONTIER_HOLE_M2
            )
        return _frontier_kind(pts, self._inside, seg.spec, share)
