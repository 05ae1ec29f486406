"""The object layer: 3-D instances from detections, fused over frames into object nodes.

Each detection's mask is back-projected with the frame's depth and pose
(:func:`instance_points`), only the main cluster is kept (mask edges bleed onto the
background and the floor) and the points are voxel-downsampled. :class:`ObjectLayer` then merges every instance
into an existing node when the share of its points within ``merge_radius_m`` of that node
reaches ``merge_overlap`` (DESIGN.md §4), and otherwise creates a node. Detector labels are
canonicalised when they enter the layer (:mod:`strive.core.labels`: ``"potted plant"`` and
``"Plants"`` both become ``plant``), and a node's label is decided by vote over canonical labels
with weight ``confidence² × points``. Nodes that grow into one another after later views
are merged too. :func:`object_viewpoint_edges` links objects to the viewpoints that see them.

>>> import math
>>> from strive.core import CameraIntrinsics, Observation, Pose3D
>>> from strive.protocols import Detection
>>> cam = CameraIntrinsics.from_hfov(width=64, height=48, hfov_rad=math.radians(79.0))
>>> depth = np.full((48, 64), 4.0, dtype=np.float32)
>>> depth[16:32, 24:40] = 2.0                       # a box 2 m ahead, the wall at 4 m
>>> obs = Observation(rgb=np.zeros((48, 64, 3), np.uint8), depth=depth,
...                   camera2world=Pose3D.camera_from_base(0.0, 0.0, 0.0), intrinsics=cam)
>>> mask = np.zeros((48, 64), dtype=bool); mask[15:33, 23:41] = True   # bleeds one pixel
>>> layer = ObjectLayer()
>>> update = layer.integrate(obs, [Detection(mask=mask, label="box", confidence=0.9)])
>>> update.created, update.assignments
((0,), (0,))
>>> node = layer.node(0)
>>> node.label, round(node.position[0], 2)
('box', 2.0)
>>> layer.integrate(obs, [Detection(mask=mask, label="box", confidence=0.8)]).updated
(0,)
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import Field, model_validator

from strive.core._model import FrozenModel
from strive.core.checks import check_array, check_instance, check_option, check_positive
from strive.core.defaults import DEPTH_MAX_M, DEPTH_MIN_M
from strive.core.errors import InputError, InputTypeError
from strive.core.grid import GridSpec
from strive.core.labels import LabelTable, default_label_table
from strive.core.nodes import ObjectNode, ObjectViewpointEdge, ViewpointNode
from strive.core.observation import Observation
from strive.geometry.camera import normalised_coords, project_camera_points
from strive.geometry.grid import cells_in_bounds, world_to_cell
from strive.geometry.raycast import lines_of_sight

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

__all__ = [
    "EdgeFallback",
    "ObjectConfig",
    "ObjectLayer",
    "ObjectUpdate",
    "instance_points",
    "object_viewpoint_edges",
    "voxel_downsample",
]

logger = logging.getLogger(__name__)

EdgeFallback = Literal["closest_visible_or_closest", "closest_visible", "none"]
_FALLBACKS: tuple[EdgeFallback, ...] = get_args(EdgeFallback)


class ObjectConfig(FrozenModel):
    """Parameters of the object layer (defaults: DESIGN.md §4 and the authors' code).

    Attributes
    ----------
    voxel_m : float
        Voxel size of the downsampled instance and node clouds, metres.
    max_points_per_object : int
        Cap on the points a node keeps. When a merge exceeds it the node's cloud is
        re-voxelised at 2×, 4×, … ``voxel_m`` until it fits, so memory per node is bounded
        over arbitrarily long episodes (2000 points × 40 bytes — position and two support
        counts — ≈ 80 kB per node).
    merge_radius_m : float
        A point "overlaps" a node when a node point lies within this distance.
    merge_overlap : float
        An instance joins the node with the largest overlap share when that share is at
        least this value; otherwise it becomes a new node. The same rule merges two nodes
        (share of the smaller node's points near the larger one).
    cluster : {"depth_gap", "grid"}
        How the main cluster is found. ``"depth_gap"`` (default, fast): sort the points by
        camera depth, split wherever consecutive depths differ by more than
        ``cluster_gap_m`` and keep the segment with the most points — mask pixels that bleed
        onto the background or a nearer occluder are a depth jump away. ``"grid"``: 3-D
        connected components (see ``cluster_cell_m``), which also splits lateral clusters.
    cluster_gap_m : float
        Depth gap that separates clusters for ``cluster="depth_gap"``, metres.
    cluster_cell_m : float
        For ``cluster="grid"``: points fall into cells of this size, 26-connected occupied
        cells form clusters and only the cluster holding the most points is kept. Gaps
        narrower than one cell always join; gaps of two cells or more always split.
    depth_min_m, depth_max_m : float
        Valid depth range; other mask pixels are dropped.
    erode_px : int
        Erode each mask by this many pixels before back-projection (0 disables); a mask that
        would vanish is used uneroded.
    max_pixels_per_detection : int
        Masks with more pixels are sampled on a regular pixel grid (every ``s``-th row and
        column, ``s`` the smallest stride that fits); at 0.05 m voxels this loses nothing.
    min_valid_share : float
        A detection whose (sampled, eroded) mask has valid depth on fewer than this share of
        its pixels counts as having no valid depth (``skipped_no_depth``): an object beyond
        the depth range whose mask bleeds onto a nearer surface would otherwise become a
        phantom node on that surface.
    min_points : int
        Instances with fewer voxels after clustering are skipped (counted in
        :attr:`ObjectUpdate.skipped_few_points`).
    remerge : bool
        After each frame, merge nodes touched in the frame with nodes they now overlap.
    contain_share : float
        Node merge by containment: two nodes with the same winning label also merge when this
        share of the smaller one's points lies inside the larger one's box grown by
        ``merge_radius_m`` (a sliver seen from a new side, inside the object's box, overlaps
        too few points). A value above 1 disables it.
    min_height_m : float or None
        Points lower than this above the floor (z = 0) are dropped: masks bleed onto the floor
        around an object's base, and the floor is never part of an object (a flat rug is
        lost; pass ``None`` to keep everything).
    box_trim : float
        The node's box (``position`` = its centre, ``size``) spans the ``box_trim`` to
        ``1 - box_trim`` quantiles of its points per axis (0 = min/max), which makes the
        centre robust to a few stray points.
    support_ratio, support_min_seen, support_depth_tol_m
        Multi-view support of node points. Whenever a detection joins a node, every node
        point that projects into the frame with consistent depth (within
        ``support_depth_tol_m``) counts as *seen*, and as *hit* if the mask covers it. Points
        seen ``support_min_seen`` times or more but hit in fewer than ``support_ratio`` of
        them are dropped — mask bleed onto a neighbouring surface (the table under a vase)
        is not re-detected from other views. ``support_ratio=0`` disables it.
    label_guard : bool
        When the instance's label differs from the node's winning label, also require the
        reverse overlap (share of the node's points near the instance) to reach
        ``merge_overlap``. Without it, small objects lying on furniture (a mug on a table, a
        book on a shelf) are absorbed by the furniture, whose surface is within
        ``merge_radius_m`` of most of their points. The same guard applies to node merges.
    """

    voxel_m: float = Field(default=0.05, gt=0)
    max_points_per_object: int = Field(default=2000, ge=8)
    merge_radius_m: float = Field(default=0.1, gt=0)
    merge_overlap: float = Field(default=0.25, gt=0, le=1)
    cluster: Literal["depth_gap", "grid"] = "depth_gap"
    cluster_gap_m: float = Field(default=0.15, gt=0)
    cluster_cell_m: float = Field(default=0.1, gt=0)
    depth_min_m: float = Field(default=DEPTH_MIN_M, gt=0)
    depth_max_m: float = Field(default=DEPTH_MAX_M, gt=0)
    erode_px: int = Field(default=1, ge=0)
    max_pixels_per_detection: int = Field(default=2000, ge=16)
    min_points: int = Field(default=3, ge=1)
    min_valid_share: float = Field(default=0.3, ge=0.0, le=1.0)
    remerge: bool = True
    label_guard: bool = True
    min_height_m: float | None = 0.02
    contain_share: float = Field(default=0.9, gt=0.0)
    box_trim: float = Field(default=0.0, ge=0.0, lt=0.5)
    support_ratio: float = Field(default=0.6, ge=0.0, le=1.0)
    support_min_seen: int = Field(default=2, ge=1)
    support_depth_tol_m: float = Field(default=0.1, gt=0)

    @model_validator(mode="after")
    def _depth_range(self) -> ObjectConfig:
        if self.depth_max_m <= self.depth_min_m:
            raise ValueError(
                f"depth_max_m must exceed depth_min_m; got {self.depth_max_m} <= {self.depth_min_m}"
            )
        return self


@dataclass(frozen=True)
class ObjectUpdate:
    """What one :meth:`ObjectLayer.integrate` call changed.

    Attributes
    ----------
    created : tuple of int
        Ids of nodes created in this frame (a node created and then merged away in the same
        frame is listed in ``merged`` only as the absorbed id).
    updated : tuple of int
        Ids of existing nodes that received points in this frame.
    merged : tuple of (int, int)
        ``(kept, absorbed)`` pairs: node ``absorbed`` was fused into ``kept`` and no longer
        exists (:meth:`ObjectLayer.resolve` maps old ids to their survivor).
    skipped_no_depth : int
        Detections without valid depth (none, or less than ``min_valid_share`` of the mask).
    skipped_few_points : int
        Detections whose main cluster had fewer than ``min_points`` voxels.
    assignments : tuple of (int or None)
        Per detection, the id of the node it ended in after all merges of this frame, or
        ``None`` when it was skipped.
    """

    created: tuple[int, ...] = ()
    updated: tuple[int, ...] = ()
    merged: tuple[tuple[int, int], ...] = ()
    skipped_no_depth: int = 0
    skipped_few_points: int = 0
    assignments: tuple[int | None, ...] = ()


# ---------------------------------------------------------------------------------------------
# pure functions


def voxel_downsample(
    points: ArrayLike, *, voxel_m: float, weights: ArrayLike | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Replace the points of each occupied voxel by their centroid.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        Points in metres.
    voxel_m : float
        Voxel edge length in metres (voxels are aligned to the world origin).
    weights : array_like, shape (N,), optional
        Per-point weights; default 1.

    Returns
    -------
    centroids : ndarray of float64, shape (M, 3)
        Weighted centroid per occupied voxel, ordered by voxel key.
    counts : ndarray of float64, shape (M,)
        Summed weight per voxel.

    Examples
    --------
    >>> c, n = voxel_downsample([[0.01, 0.0, 0.0], [0.03, 0.0, 0.0], [0.5, 0.0, 0.0]],
    ...                         voxel_m=0.05)
    >>> c.round(2).tolist(), n.tolist()
    ([[0.02, 0.0, 0.0], [0.5, 0.0, 0.0]], [2.0, 1.0])
    """
    p = check_array(points, "points", ndim=2, dtype=np.float64)
    if p.shape[1] != 3:
        raise InputError(f"points must have shape (N, 3); got shape {p.shape}")
    v = check_positive(voxel_m, "voxel_m")
    w = (
        np.ones(p.shape[0])
        if weights is None
        else check_array(weights, "weights", shape=(p.shape[0],), dtype=np.float64)
    )
    return _voxel_downsample(p, v, w)


def _near_distances(
    pts: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    radius: float,
    tree: Callable[[], cKDTree],
    *,
    at_least: float = 0.0,
) -> NDArray[np.float64] | None:
    """Distance from each of ``pts`` to its nearest point of a set with bounding box
    ``lo..hi``, or inf beyond ``radius``.

    Only the points inside the box grown by ``radius`` are queried (the others are farther than
    ``radius`` from every point of the set), so the answer is the KD-tree query's, exactly;
    ``tree`` builds or returns the set's tree and is called only when a point needs it.

    When the share of ``pts`` inside the grown box is below ``at_least``, the share of points
    within ``radius`` is below it too, and ``None`` is returned without querying.
    """
    pad = radius * (1.0 + 1e-9) + 1e-12  # a point on the grown box is still queried
    near = _all3((pts >= lo - pad) & (pts <= hi + pad))
    n_near = int(np.count_nonzero(near))
    if n_near / pts.shape[0] < at_least:
        return None
    if n_near == pts.shape[0]:
        d, _ = tree().query(pts, k=1, distance_upper_bound=radius)
        return np.asarray(d, dtype=np.float64)
    dist = np.full(pts.shape[0], np.inf)
    if n_near:
        d, _ = tree().query(pts[near], k=1, distance_upper_bound=radius)
        dist[near] = d
    return dist


def _bounds(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``p.min(axis=0), p.max(axis=0)`` of points ``(N, 3)``, ``N >= 1``: the same values,
    reduced over a transposed copy (NumPy reduces an ``(N, 3)`` array over its first axis about
    ten times slower than each contiguous row of its transpose)."""
    c = np.ascontiguousarray(p.T)
    return c.min(axis=1), c.max(axis=1)


def _all3(b: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``b.all(axis=1)`` of an ``(N, 3)`` boolean array, column by column (several times
    faster than NumPy's reduction over a length-3 axis)."""
    out: NDArray[np.bool_] = b[:, 0] & b[:, 1] & b[:, 2]
    return out


def _voxel_keys(p: NDArray[np.float64], voxel: float) -> NDArray[np.int64]:
    q = np.floor(p / voxel).astype(np.int64)
    # 21 bits per axis: +-1e6 voxels (50 km at 5 cm) — far beyond any house.
    q += 1 << 20
    keys: NDArray[np.int64] = (q[:, 0] << 42) | (q[:, 1] << 21) | q[:, 2]
    return keys


def _voxel_downsample(
    p: NDArray[np.float64], voxel: float, w: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    if p.shape[0] == 0:
        return np.empty((0, 3)), np.empty(0)
    keys = _voxel_keys(p, voxel)
    _, inv = np.unique(keys, return_inverse=True)
    inv = inv.ravel()
    m = int(inv.max()) + 1
    counts = np.bincount(inv, weights=w, minlength=m)
    out = np.empty((m, 3))
    for k in range(3):
        out[:, k] = np.bincount(inv, weights=p[:, k] * w, minlength=m)
    safe = np.where(counts > 0, counts, 1.0)
    out /= safe[:, None]
    return out, counts.astype(np.float64, copy=False)


def _main_cluster_mask(points: NDArray[np.float64], cell_m: float) -> NDArray[np.bool_]:
    """Which points belong to the largest 26-connected component of occupied ``cell_m`` cells."""
    n = points.shape[0]
    if n <= 1:
        return np.ones(n, dtype=bool)
    cells = np.floor(points / cell_m).astype(np.int64)
    cells -= cells.min(axis=0)
    shape = cells.max(axis=0) + 1
    if int(np.prod(shape)) > 4_000_000:
        # An absurdly spread instance (a mask over the whole frame): cluster at a coarser cell
        # rather than allocating a huge grid.
        return _main_cluster_mask(points, 2.0 * cell_m)
    from scipy import ndimage

    grid = np.zeros(tuple(int(s) for s in shape), dtype=bool)
    grid[cells[:, 0], cells[:, 1], cells[:, 2]] = True
    lab, n_comp = ndimage.label(grid, structure=_CUBE)
    if n_comp <= 1:
        return np.ones(n, dtype=bool)
    per_point = lab[cells[:, 0], cells[:, 1], cells[:, 2]]
    weight = np.bincount(per_point, minlength=n_comp + 1)
    weight[0] = 0
    keep: NDArray[np.bool_] = per_point == int(np.argmax(weight))
    return keep


_CUBE = np.ones((3, 3, 3), dtype=bool)


def _depth_gap_mask(z: NDArray[np.float64], gap_m: float) -> NDArray[np.bool_]:
    """Which depths belong to the most populated run of sorted depths without a gap > ``gap_m``.

    The one-mask reference of the batched :func:`_depth_gap_keep` (cross-checked in tests).
    """
    if z.shape[0] <= 1:
        return np.ones(z.shape[0], dtype=bool)
    order = np.argsort(z, kind="stable")
    seg = np.concatenate([[0], np.cumsum(np.diff(z[order]) > gap_m)])
    if seg[-1] == 0:
        return np.ones(z.shape[0], dtype=bool)
    best = int(np.argmax(np.bincount(seg)))
    keep = np.zeros(z.shape[0], dtype=bool)
    keep[order[seg == best]] = True
    return keep


def _validate_detection(
    det: Any, name: str, frame_shape: tuple[int, int]
) -> tuple[NDArray[np.bool_], str, float]:
    """Check a detection-like object against the frame; return ``(mask, label, confidence)``."""
    for attr in ("mask", "label", "confidence"):
        if not hasattr(det, attr):
            raise InputTypeError(
                f"{name} must be a Detection (mask, label, confidence); missing {attr!r} on "
                f"{type(det).__name__}"
            )
    mask = det.mask
    if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
        raise InputTypeError(
            f"{name}.mask must be a boolean ndarray; got {type(mask).__name__}"
            + (f" of dtype {mask.dtype}" if isinstance(mask, np.ndarray) else "")
        )
    if mask.shape != frame_shape:
        raise InputError(
            f"{name}.mask must have shape {frame_shape} to match the observation; got {mask.shape}"
        )
    label = det.label
    if not isinstance(label, str) or not label:
        raise InputError(f"{name}.label must be a non-empty string; got {label!r}")
    conf = det.confidence
    if isinstance(conf, bool) or not isinstance(conf, int | float | np.integer | np.floating):
        raise InputTypeError(f"{name}.confidence must be a real number; got {conf!r}")
    c = float(conf)
    if not math.isfinite(c) or not 0.0 <= c <= 1.0:
        raise InputError(f"{name}.confidence must be a finite number in [0, 1]; got {conf!r}")
    return mask, label, c


def _mask_samples(
    obs: Observation, mask: NDArray[np.bool_], name: str, cfg: ObjectConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Sampled mask pixels with valid depth: normalised ray ``x``, ``y`` and depth ``z``."""
    if mask.flags.c_contiguous and mask.shape[1] % 8 == 0:
        # Scan 8 pixels per machine word: the row test is the costliest step of big frames.
        row_any = np.bitwise_or.reduce(mask.view(np.uint64), axis=1) != 0
    else:
        row_any = mask.any(axis=1)
    rows = np.flatnonzero(row_any)
    if rows.size == 0:
        raise InputError(f"{name}.mask must contain at least one pixel; got an empty mask")
    r0, r1 = int(rows[0]), int(rows[-1]) + 1
    cols = np.flatnonzero(mask[r0:r1].any(axis=0))
    c0, c1 = int(cols[0]), int(cols[-1]) + 1
    sub = mask[r0:r1, c0:c1]
    if cfg.erode_px > 0 and min(sub.shape) > 2 * cfg.erode_px:
        import cv2

        k = 2 * cfg.erode_px + 1
        eroded = cv2.erode(sub.view(np.uint8), np.ones((k, k), np.uint8)).view(np.bool_)
        if eroded.any():
            sub = eroded
    n_px = int(np.count_nonzero(sub))
    stride = max(1, math.ceil(math.sqrt(n_px / cfg.max_pixels_per_detection)))
    sub_s = sub[::stride, ::stride]
    dep = obs.depth[r0:r1:stride, c0:c1:stride]
    # NaN compares False and inf exceeds the maximum, so two comparisons validate depth.
    ok = sub_s & (dep >= cfg.depth_min_m) & (dep <= cfg.depth_max_m)
    vv, uu = np.nonzero(ok)
    if vv.size < cfg.min_valid_share * np.count_nonzero(sub_s):
        # Mostly beyond the depth range: the valid pixels are likely bleed onto something
        # nearer, so the geometry would be wrong; treat as "no valid depth".
        vv = uu = np.empty(0, dtype=np.int64)
    x, y = normalised_coords(vv * stride + r0, uu * stride + c0, obs.intrinsics)
    return np.asarray(x, np.float64), np.asarray(y, np.float64), dep[vv, uu].astype(np.float64)


#: Bits per axis of the batched voxel key (the top 9 bits hold the detection index).
_KEY_BITS = 18
_KEY_OFFSET = 1 << (_KEY_BITS - 1)
_MAX_BATCH = 1 << 9


def _instances_points(
    obs: Observation, masks: Sequence[NDArray[np.bool_]], names: Sequence[str], cfg: ObjectConfig
) -> list[tuple[NDArray[np.float64], bool]]:
    """Main-cluster voxel centroids of each mask; ``(points, had_valid_depth)`` per mask.

    Sampling runs per mask; back-projection, the depth-gap cluster and the voxel grid run
    once over the pixels of all masks (the voxel key carries the mask index).
    """
    n = len(masks)
    if n == 0:
        return []
    samples = [_mask_samples(obs, m, nm, cfg) for m, nm in zip(masks, names, strict=True)]
    counts = np.array([s[2].shape[0] for s in samples], dtype=np.int64)
    out: list[tuple[NDArray[np.float64], bool]] = [(np.empty((0, 3)), bool(c > 0)) for c in counts]
    total = int(counts.sum())
    if total == 0:
        return out
    z = np.concatenate([s[2] for s in samples])
    ray = np.empty((total, 3))
    ray[:, 0] = np.concatenate([s[0] for s in samples])
    ray[:, 1] = np.concatenate([s[1] for s in samples])
    ray[:, 2] = 1.0
    ray *= z[:, None]
    pts = ray @ obs.camera2world.rotation.T + np.asarray(obs.camera2world.position)
    det = np.repeat(np.arange(n, dtype=np.int64), counts)
    # main cluster per mask
    if cfg.cluster == "grid":
        keep = np.zeros(total, dtype=bool)
        bounds = np.concatenate([[0], np.cumsum(counts)])
        for i in range(n):
            a, b = int(bounds[i]), int(bounds[i + 1])
            if b > a:
                keep[a:b] = _main_cluster_mask(pts[a:b], cfg.cluster_cell_m)
    else:
        keep = _depth_gap_keep(z, det, cfg.cluster_gap_m)
    if cfg.min_height_m is not None:
        keep &= pts[:, 2] >= cfg.min_height_m
    pts, det = pts[keep], det[keep]
    if pts.shape[0] == 0:
        return out
    # voxel centroids per mask, one np.unique for all
    q = np.floor(pts / cfg.voxel_m).astype(np.int64) + _KEY_OFFSET
    if n >= _MAX_BATCH or q.min() < 0 or q.max() >= (1 << _KEY_BITS):
        # beyond the packed key's range: one mask at a time
        for i in range(n):
            sel = det == i
            if np.any(sel):
                cent, _ = _voxel_downsample(pts[sel], cfg.voxel_m, np.ones(int(sel.sum())))
                out[i] = (cent, True)
        return out
    keys = (
        (det << (3 * _KEY_BITS)) | (q[:, 0] << (2 * _KEY_BITS)) | (q[:, 1] << _KEY_BITS) | q[:, 2]
    )
    uniq, inv = np.unique(keys, return_inverse=True)
    inv = inv.ravel()
    m = uniq.shape[0]
    npts = np.bincount(inv, minlength=m).astype(np.float64)
    cent = np.empty((m, 3))
    for k in range(3):
        cent[:, k] = np.bincount(inv, weights=pts[:, k], minlength=m) / npts
    owner = uniq >> (3 * _KEY_BITS)
    cuts = np.searchsorted(owner, np.arange(n + 1))
    for i in range(n):
        a, b = int(cuts[i]), int(cuts[i + 1])
        if b > a:
            out[i] = (cent[a:b], True)
    return out


def _depth_gap_keep(
    z: NDArray[np.float64], det: NDArray[np.int64], gap_m: float
) -> NDArray[np.bool_]:
    """Per mask index ``det``, the most populated run of sorted depths without a gap > ``gap_m``."""
    order = np.lexsort((z, det))
    zs, ds = z[order], det[order]
    brk = (np.diff(zs) > gap_m) | (np.diff(ds) != 0)
    if not brk.any():
        return np.ones(z.shape[0], dtype=bool)
    seg = np.concatenate([[0], np.cumsum(brk)])
    size = np.bincount(seg)
    seg_det = ds[np.concatenate([[0], np.flatnonzero(brk) + 1])]
    # first segment of each mask after sorting by (mask, -size): the largest (ties: nearest)
    by = np.lexsort((-size, seg_det))
    first = np.concatenate([[True], seg_det[by][1:] != seg_det[by][:-1]])
    best = np.zeros(size.shape[0], dtype=bool)
    best[by[first]] = True
    keep = np.zeros(z.shape[0], dtype=bool)
    keep[order] = best[seg]
    return keep


def _instance_points(
    obs: Observation, mask: NDArray[np.bool_], name: str, cfg: ObjectConfig
) -> tuple[NDArray[np.float64], bool]:
    """Main-cluster voxel centroids of one mask; ``(points, had_valid_depth)``."""
    return _instances_points(obs, [mask], [name], cfg)[0]


def instance_points(
    observation: Observation, detection: Any, *, config: ObjectConfig | None = None
) -> NDArray[np.float64]:
    """World points of one detected instance.

    Mask pixels (eroded by ``erode_px``, regularly sampled above ``max_pixels_per_detection``)
    with valid depth are back-projected with the frame's intrinsics and ``camera2world``,
    reduced to the main cluster — by default the largest run of camera depths without a jump
    above ``cluster_gap_m``; with ``cluster="grid"`` the 26-connected component of occupied
    ``cluster_cell_m`` cells holding the most points — which drops mask pixels that bled onto
    the background, and voxel-downsampled to ``voxel_m`` (centroid per
    voxel).

    Parameters
    ----------
    observation : Observation
        The posed RGB-D frame the detection belongs to.
    detection : Detection
        Any object with ``mask`` (bool ``(H, W)``), ``label`` and ``confidence``.
    config : ObjectConfig, optional
        Layer parameters; defaults to ``ObjectConfig()``.

    Returns
    -------
    ndarray of float64, shape (N, 3)
        Voxel centroids in world metres; ``N = 0`` when no mask pixel has valid depth.

    Raises
    ------
    InputError
        The mask is empty or its shape differs from the frame (the message names
        ``detection.mask``); the confidence is NaN or outside [0, 1].
    """
    cfg = config if config is not None else ObjectConfig()
    check_instance(observation, "observation", Observation)
    mask, _, _ = _validate_detection(detection, "detection", observation.shape)
    pts, _ = _instance_points(observation, mask, "detection", cfg)
    return pts


# ---------------------------------------------------------------------------------------------
# the stateful layer


@dataclass
class _Track:
    """Mutable state of one node (private; the public view is :class:`ObjectNode`)."""

    id: int
    points: NDArray[np.float64]
    seen: NDArray[np.float64]
    hit: NDArray[np.float64]
    votes: dict[str, float] = field(default_factory=dict)
    conf_sum: dict[str, float] = field(default_factory=dict)
    conf_n: dict[str, int] = field(default_factory=dict)
    n_observations: int = 0
    first_seen_step: int = 0
    last_seen_step: int = 0
    rejected: bool = False
    tree: cKDTree | None = None
    node: ObjectNode | None = None
    version: int = 0
    """Changes whenever ``points`` change (cached overlaps compare it)."""

    def kdtree(self) -> cKDTree:
        if self.tree is None:
            from scipy.spatial import cKDTree

            self.tree = cKDTree(self.points)
        return self.tree

    def vote(self, label: str, confidence: float, n_points: int) -> None:
        self.votes[label] = self.votes.get(label, 0.0) + confidence * confidence * n_points
        self.conf_sum[label] = self.conf_sum.get(label, 0.0) + confidence
        self.conf_n[label] = self.conf_n.get(label, 0) + 1

    def label(self) -> str:
        # Highest vote; ties go to the alphabetically first label (deterministic).
        return min(self.votes, key=lambda k: (-self.votes[k], k))

    def to_node(self, trim: float = 0.0) -> ObjectNode:
        if self.node is None:
            if trim > 0.0 and self.points.shape[0] >= 20:
                lo, hi = np.quantile(self.points, [trim, 1.0 - trim], axis=0)
            else:
                lo, hi = _bounds(self.points)
            label = self.label()
            conf = self.conf_sum[label] / self.conf_n[label]
            self.node = ObjectNode(
                id=self.id,
                label=label,
                confidence=min(1.0, max(0.0, conf)),
                position=tuple(float(c) for c in (lo + hi) / 2.0),
                size=tuple(float(c) for c in hi - lo),
                label_votes=dict(self.votes),
                n_points=int(self.points.shape[0]),
                n_observations=self.n_observations,
                first_seen_step=self.first_seen_step,
                last_seen_step=self.last_seen_step,
                rejected=self.rejected,
            )
        return self.node


class ObjectLayer:
    """Object nodes fused incrementally from per-frame detections.

    Parameters
    ----------
    config : ObjectConfig, optional
        Layer parameters; defaults to ``ObjectConfig()``.

    Notes
    -----
    Ids are assigned in creation order and never reused. When two nodes merge, the older
    (smaller id) survives and absorbs the other's points, votes and counts;
    :meth:`resolve` maps an absorbed id to its survivor.

    Rejection is sticky: a node that verification rejected (:meth:`reject`) stays rejected
    when it receives new detections and when it is merged with another node — merging means
    both were one physical object, and that object was judged not to be the target. So a
    rejected node is not returned by :meth:`candidates` again unless :meth:`unreject` (a
    policy that verifies it once more on new evidence) clears the mark.
    """

    def __init__(
        self, config: ObjectConfig | None = None, *, labels: LabelTable | None = None
    ) -> None:
        if config is not None and not isinstance(config, ObjectConfig):
            raise InputTypeError(f"config must be an ObjectConfig; got {type(config).__name__}")
        if labels is not None and not isinstance(labels, LabelTable):
            raise InputTypeError(f"labels must be a LabelTable; got {type(labels).__name__}")
        self.config = config if config is not None else ObjectConfig()
        self.labels = labels if labels is not None else default_label_table()
        self._tracks: dict[int, _Track] = {}
        self._next_id = 0
        self._alias: dict[int, int] = {}
        cap = 64
        self._lo = np.full((cap, 3), np.inf)
        self._hi = np.full((cap, 3), -np.inf)
        self._stamp = 0
        self._pair_overlaps: dict[tuple[int, int], tuple[int, int, bool]] = {}
        self._last: ObjectUpdate = ObjectUpdate()

    # -- read access ----------------------------------------------------------------------
    @property
    def nodes(self) -> tuple[ObjectNode, ...]:
        """All current nodes, sorted by id."""
        return tuple(self._tracks[i].to_node(self.config.box_trim) for i in sorted(self._tracks))

    def __len__(self) -> int:
        return len(self._tracks)

    def node(self, node_id: int) -> ObjectNode:
        """The node ``node_id`` (an id absorbed by a merge raises; see :meth:`resolve`)."""
        return self._track(node_id).to_node(self.config.box_trim)

    def points(self, node_id: int) -> NDArray[np.float64]:
        """A copy of the node's stored points, shape ``(N, 3)``, world metres."""
        return self._track(node_id).points.copy()

    def resolve(self, node_id: int) -> int:
        """The id of the node that now holds ``node_id`` (itself unless it was merged away)."""
        i = int(node_id)
        while i in self._alias:
            i = self._alias[i]
        if i not in self._tracks:
            raise InputError(f"node_id {node_id} does not exist in this object layer")
        return i

    def candidates(self, label: str) -> list[int]:
        """Ids of non-rejected nodes whose winning label is the canonical label of ``label``
        (the target candidates; ``"TV"`` finds ``tv_monitor`` nodes)."""
        want = self.labels.canonical(label)
        return [
            i
            for i in sorted(self._tracks)
            if not self._tracks[i].rejected and self._tracks[i].label() == want
        ]

    @property
    def last_update(self) -> ObjectUpdate:
        """The :class:`ObjectUpdate` of the latest :meth:`integrate` call."""
        return self._last

    @property
    def detection_index(self) -> tuple[int | None, ...]:
        """Per detection of the latest frame, the node it went to (``None`` when skipped)."""
        return self._last.assignments

    # -- mutation -------------------------------------------------------------------------
    def reject(self, node_id: int) -> ObjectNode:
        """Mark the node (or its merge survivor) as rejected by verification; returns it."""
        t = self._track(self.resolve(node_id))
        if not t.rejected:
            t.rejected = True
            t.node = None
        return t.to_node(self.config.box_trim)

    def unreject(self, node_id: int) -> ObjectNode:
        """Clear the rejection of the node (or its merge survivor); returns it."""
        t = self._track(self.resolve(node_id))
        if t.rejected:
            t.rejected = False
            t.node = None
        return t.to_node(self.config.box_trim)

    def integrate(self, observation: Observation, detections: Sequence[Any]) -> ObjectUpdate:
        """Fuse the detections of one frame into the layer.

        Parameters
        ----------
        observation : Observation
            The posed RGB-D frame.
        detections : sequence of Detection
            The frame's detections; each mask must have the frame's shape.

        Returns
        -------
        ObjectUpdate
            Created, updated and merged node ids, skip counts and per-detection assignments.

        Raises
        ------
        InputError, InputTypeError
            A detection is malformed; the message names ``detections[i]`` and the field. The
            layer is unchanged when this is raised (all detections are checked first).
        """
        check_instance(observation, "observation", Observation)
        if isinstance(detections, str | bytes) or not isinstance(detections, Sequence):
            raise InputTypeError(
                f"detections must be a sequence of Detection; got {type(detections).__name__}"
            )
        shape = observation.shape
        checked = [
            _validate_detection(d, f"detections[{i}]", shape) for i, d in enumerate(detections)
        ]
        cfg = self.config
        step = int(observation.step)
        created: list[int] = []
        updated: list[int] = []
        merged: list[tuple[int, int]] = []
        raw: list[int | None] = []
        no_depth = few = 0
        touched: set[int] = set()
        instances = _instances_points(
            observation,
            [c[0] for c in checked],
            [f"detections[{i}]" for i in range(len(checked))],
            cfg,
        )
        for (mask, raw_label, conf), (pts, had_depth) in zip(checked, instances, strict=True):
            label = self.labels.canonical(raw_label)
            if not had_depth:
                no_depth += 1
                raw.append(None)
                continue
            if pts.shape[0] < cfg.min_points:
                few += 1
                raw.append(None)
                continue
            target, dist = self._best_match(pts, label)
            if target is None or dist is None:
                t = self._new_track(pts, step)
                t.vote(label, conf, pts.shape[0])
                created.append(t.id)
            else:
                t = self._tracks[target]
                if cfg.support_ratio > 0.0:
                    self._update_support(t, observation, mask)
                self._add_novel_points(t, pts, dist)
                t.vote(label, conf, pts.shape[0])
                t.n_observations += 1
                t.first_seen_step = min(t.first_seen_step, step)
                t.last_seen_step = max(t.last_seen_step, step)
                if t.id not in created and t.id not in updated:
                    updated.append(t.id)
            t.node = None
            touched.add(t.id)
            raw.append(t.id)
        if cfg.remerge:
            merged.extend(self._remerge(touched))
        alive_created = [i for i in created if i in self._tracks]
        changed = [self.resolve(i) for i in [*updated, *(k for k, _ in merged)]]
        update = ObjectUpdate(
            created=tuple(alive_created),
            updated=tuple(i for i in dict.fromkeys(changed) if i not in set(alive_created)),
            merged=tuple(merged),
            skipped_no_depth=no_depth,
            skipped_few_points=few,
            assignments=tuple(None if r is None else self.resolve(r) for r in raw),
        )
        if no_depth:
            logger.debug("step %d: %d detection(s) without valid depth skipped", step, no_depth)
        self._last = update
        return update

    # -- internals ------------------------------------------------------------------------
    def _track(self, node_id: int) -> _Track:
        try:
            return self._tracks[int(node_id)]
        except (KeyError, TypeError, ValueError):
            extra = ""
            if isinstance(node_id, int) and node_id in self._alias:
                extra = f" (merged into {self.resolve(node_id)})"
            raise InputError(
                f"node_id {node_id!r} does not exist in this object layer{extra}"
            ) from None

    def _new_track(self, pts: NDArray[np.float64], step: int) -> _Track:
        t = _Track(
            id=self._next_id,
            points=pts,
            seen=np.ones(pts.shape[0]),
            hit=np.ones(pts.shape[0]),
            first_seen_step=step,
            last_seen_step=step,
            n_observations=1,
        )
        self._next_id += 1
        self._tracks[t.id] = t
        self._cap_points(t)
        self._store_box(t)
        return t

    def _store_box(self, t: _Track) -> None:
        """Record ``t``'s box and a new :attr:`_Track.version`; called whenever its points change."""
        if t.id >= self._lo.shape[0]:
            cap = max(2 * self._lo.shape[0], t.id + 1)
            lo = np.full((cap, 3), np.inf)
            hi = np.full((cap, 3), -np.inf)
            lo[: self._lo.shape[0]] = self._lo
            hi[: self._hi.shape[0]] = self._hi
            self._lo, self._hi = lo, hi
        self._lo[t.id], self._hi[t.id] = _bounds(t.points)
        self._stamp += 1
        t.version = self._stamp

    def _near_boxes(self, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.int64]:
        r = self.config.merge_radius_m
        n = self._next_id
        m = (self._lo[:n] <= hi + r) & (self._hi[:n] >= lo - r)
        return np.flatnonzero(m[:, 0] & m[:, 1] & m[:, 2])

    def _overlap(
        self, pts: NDArray[np.float64], t: _Track, *, at_least: float
    ) -> tuple[float, NDArray[np.float64]] | None:
        """Share of ``pts`` within ``merge_radius_m`` of ``t``, and each point's distance (inf
        beyond); ``None`` when too few of ``pts`` are near ``t``'s box for the share to reach
        ``at_least``."""
        r = self.config.merge_radius_m
        dist = _near_distances(pts, self._lo[t.id], self._hi[t.id], r, t.kdtree, at_least=at_least)
        if dist is None:
            return None
        return float(np.count_nonzero(np.isfinite(dist)) / pts.shape[0]), dist

    def _reaches(
        self,
        pts: NDArray[np.float64],
        lo: NDArray[np.float64],
        hi: NDArray[np.float64],
        tree: Callable[[], cKDTree],
    ) -> bool:
        """Whether a ``merge_overlap`` share of ``pts`` lies within ``merge_radius_m`` of a set
        with box ``lo..hi`` whose KD-tree ``tree`` returns."""
        thr = self.config.merge_overlap
        d = _near_distances(pts, lo, hi, self.config.merge_radius_m, tree, at_least=thr)
        return d is not None and np.count_nonzero(np.isfinite(d)) / pts.shape[0] >= thr

    def _node_overlaps(self, a: _Track, b: _Track) -> bool:
        """Whether a ``merge_overlap`` share of ``a``'s points lies near ``b``'s.

        The answer depends on the two point sets only, so it is kept per ordered pair with
        both nodes' :attr:`_Track.version` and reused until either node's points change.
        """
        key = (a.id, b.id)
        hit = self._pair_overlaps.get(key)
        if hit is not None and hit[0] == a.version and hit[1] == b.version:
            return hit[2]
        out = self._reaches(a.points, self._lo[b.id], self._hi[b.id], b.kdtree)
        self._pair_overlaps[key] = (a.version, b.version, out)
        return out

    def _best_match(
        self, pts: NDArray[np.float64], label: str
    ) -> tuple[int | None, NDArray[np.float64] | None]:
        cfg = self.config
        lo, hi = _bounds(pts)
        cands = self._near_boxes(lo, hi)
        best, best_share, best_d = None, cfg.merge_overlap, None
        own: list[cKDTree] = []  # the instance's KD-tree, built once when the guard needs it

        def own_tree() -> cKDTree:
            if not own:
                from scipy.spatial import cKDTree

                own.append(cKDTree(pts))
            return own[0]

        for c in cands:
            t = self._tracks[int(c)]
            hit = self._overlap(pts, t, at_least=best_share)
            if hit is None or hit[0] < best_share:
                continue
            if (
                cfg.label_guard
                and t.label() != label
                and not self._reaches(t.points, lo, hi, own_tree)
            ):
                continue  # e.g. a mug on a table: only the mug overlaps the table
            best, (best_share, best_d) = int(c), hit
        return best, best_d

    def _add_novel_points(
        self, t: _Track, pts: NDArray[np.float64], dist: NDArray[np.float64]
    ) -> None:
        """Add the points not already represented (no node point within half a voxel)."""
        novel = pts[dist >= 0.5 * self.config.voxel_m]
        if novel.shape[0] == 0:
            return
        t.points = np.concatenate([t.points, novel])
        t.seen = np.concatenate([t.seen, np.ones(novel.shape[0])])
        t.hit = np.concatenate([t.hit, np.ones(novel.shape[0])])
        self._cap_points(t)
        t.tree = None
        self._store_box(t)

    def _update_support(self, t: _Track, obs: Observation, mask: NDArray[np.bool_]) -> None:
        """Count, per node point, the frames that see it and those whose mask covers it.

        A point is *seen* when it projects into the frame in front of the camera and the
        frame's depth there agrees within ``support_depth_tol_m`` (not occluded, not behind
        a surface); it is *hit* when the detection's mask covers that pixel. Points seen at
        least ``support_min_seen`` times but hit in fewer than ``support_ratio`` of them are
        dropped: mask bleed onto a neighbouring surface is not re-detected from other views.
        """
        cfg = self.config
        pose = obs.camera2world
        cam = (t.points - np.asarray(pose.position)) @ pose.rotation
        z = cam[:, 2]
        front = z > cfg.depth_min_m
        uv = np.rint(project_camera_points(cam, obs.intrinsics))
        u, v = uv[:, 0], uv[:, 1]
        h, w = obs.shape
        ok = front & (u >= 0) & (u < w) & (v >= 0) & (v < h)
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            return
        ui = u[idx].astype(np.int64)
        vi = v[idx].astype(np.int64)
        d = obs.depth[vi, ui]
        with np.errstate(invalid="ignore"):
            vis = np.abs(d - z[idx]) <= cfg.support_depth_tol_m
        seen_idx = idx[vis]
        t.seen[seen_idx] += 1.0
        t.hit[seen_idx[mask[vi[vis], ui[vis]]]] += 1.0
        bad = (t.seen >= cfg.support_min_seen) & (t.hit < cfg.support_ratio * t.seen)
        n_bad = int(np.count_nonzero(bad))
        if n_bad and t.points.shape[0] - n_bad >= cfg.min_points:
            keep = ~bad
            t.points, t.seen, t.hit = t.points[keep], t.seen[keep], t.hit[keep]
            t.tree = None
            self._store_box(t)

    def _revoxel(self, t: _Track, voxel: float) -> None:
        """Merge points sharing a voxel: centroid, summed support counts."""
        p = t.points
        _, inv = np.unique(_voxel_keys(p, voxel), return_inverse=True)
        inv = inv.ravel()
        m = int(inv.max()) + 1
        n = np.bincount(inv, minlength=m).astype(np.float64)
        out = np.empty((m, 3))
        for k in range(3):
            out[:, k] = np.bincount(inv, weights=p[:, k], minlength=m) / n
        t.seen = np.bincount(inv, weights=t.seen, minlength=m).astype(np.float64)
        t.hit = np.bincount(inv, weights=t.hit, minlength=m).astype(np.float64)
        t.points = out

    def _add_points(
        self,
        t: _Track,
        pts: NDArray[np.float64],
        seen: NDArray[np.float64],
        hit: NDArray[np.float64],
    ) -> None:
        t.points = np.concatenate([t.points, pts])
        t.seen = np.concatenate([t.seen, seen])
        t.hit = np.concatenate([t.hit, hit])
        self._revoxel(t, self.config.voxel_m)
        self._cap_points(t)
        t.tree = None
        self._store_box(t)

    def _cap_points(self, t: _Track) -> None:
        cap = self.config.max_points_per_object
        voxel = self.config.voxel_m
        while t.points.shape[0] > cap:
            voxel *= 2.0
            self._revoxel(t, voxel)

    def _absorb(self, keep: _Track, gone: _Track) -> None:
        self._add_points(keep, gone.points, gone.seen, gone.hit)
        for label, v in gone.votes.items():
            keep.votes[label] = keep.votes.get(label, 0.0) + v
            keep.conf_sum[label] = keep.conf_sum.get(label, 0.0) + gone.conf_sum[label]
            keep.conf_n[label] = keep.conf_n.get(label, 0) + gone.conf_n[label]
        keep.n_observations += gone.n_observations
        keep.first_seen_step = min(keep.first_seen_step, gone.first_seen_step)
        keep.last_seen_step = max(keep.last_seen_step, gone.last_seen_step)
        keep.rejected = keep.rejected or gone.rejected
        keep.node = None
        del self._tracks[gone.id]
        self._alias[gone.id] = keep.id
        self._lo[gone.id] = np.inf
        self._hi[gone.id] = -np.inf

    def _contained(self, small: _Track, large: _Track) -> bool:
        """Whether ``contain_share`` of ``small``'s points lie in ``large``'s grown box."""
        share = self.config.contain_share
        if share > 1.0:
            return False
        r = self.config.merge_radius_m
        inside = _all3(
            (small.points >= self._lo[large.id] - r) & (small.points <= self._hi[large.id] + r)
        )
        return bool(np.count_nonzero(inside) >= share * small.points.shape[0])

    def _remerge(self, touched: set[int]) -> list[tuple[int, int]]:
        """Merge touched nodes with any node they now overlap (smaller into larger share)."""
        out: list[tuple[int, int]] = []
        queue = sorted(touched)
        while queue:
            a_id = queue.pop(0)
            if a_id not in self._tracks:
                continue
            a = self._tracks[a_id]
            for c in self._near_boxes(self._lo[a_id], self._hi[a_id]):
                b_id = int(c)
                if b_id == a_id or b_id not in self._tracks:
                    continue
                b = self._tracks[b_id]
                small, large = (a, b) if a.points.shape[0] <= b.points.shape[0] else (b, a)
                same = small.label() == large.label()
                if (
                    self._node_overlaps(small, large)
                    and (not self.config.label_guard or same or self._node_overlaps(large, small))
                ) or (same and self._contained(small, large)):
                    keep, gone = (a, b) if a_id < b_id else (b, a)
                    self._absorb(keep, gone)
                    out.append((keep.id, gone.id))
                    queue.append(keep.id)
                    break
        return out


# ---------------------------------------------------------------------------------------------
# object-viewpoint edges


def object_viewpoint_edges(
    objects: Sequence[ObjectNode],
    viewpoints: Sequence[ViewpointNode],
    see_through: ArrayLike,
    spec: GridSpec,
    *,
    cover_radius_m: float = 2.5,
    fallback: EdgeFallback = "closest_visible_or_closest",
) -> tuple[ObjectViewpointEdge, ...]:
    """Edges between objects and the viewpoints that see them (paper §"Object Nodes").

    An object and a viewpoint are linked when the object's footprint (its 3-D box projected on
    the floor) comes within ``cover_radius_m`` of the viewpoint and the straight line on the
    grid from the viewpoint's cell to the footprint is see-through. The object's own cells are
    obstacles in most maps, so the line is checked only up to the footprint: it ends at the
    cell just outside the footprint's nearest point (half a cell beyond the box), and a
    viewpoint inside that box sees the object trivially.

    An object with no such viewpoint is linked to one fallback viewpoint: ``"closest_visible"``
    — the closest viewpoint with line of sight at any distance (the paper's rule; no edge if
    none is visible); ``"closest_visible_or_closest"`` (default) — that, else the closest
    viewpoint, so that every object appears under some viewpoint in the prompt; ``"none"`` —
    no fallback.

    Parameters
    ----------
    objects : sequence of ObjectNode
        The object nodes.
    viewpoints : sequence of ViewpointNode
        The viewpoint nodes.
    see_through : array_like of bool, shape spec.shape
        ``True`` where a sight line may pass (e.g. free or low cells of the map). Objects on
        furniture are seen across it only if those cells are see-through here.
    spec : GridSpec
        The grid of ``see_through``.
    cover_radius_m : float
        ζ_cover, metres.
    fallback : {"closest_visible_or_closest", "closest_visible", "none"}
        What links an object that no viewpoint covers.

    Returns
    -------
    tuple of ObjectViewpointEdge
        Sorted by ``(object_id, viewpoint_id)``.

    Examples
    --------
    >>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(40, 40))
    >>> grid = np.ones((40, 40), dtype=bool); grid[:, 20] = False      # a wall at x = 2.0
    >>> obj = ObjectNode(id=0, label="chair", confidence=0.9, position=(1.5, 1.0, 0.4),
    ...                  size=(0.4, 0.4, 0.8))
    >>> vps = [ViewpointNode(id=0, position=(0.5, 1.0, 0.0)),
    ...        ViewpointNode(id=1, position=(3.0, 1.0, 0.0))]
    >>> [(e.object_id, e.viewpoint_id) for e in object_viewpoint_edges([obj], vps, grid, spec)]
    [(0, 0)]
    """
    grid = check_array(see_through, "see_through", dtype=bool)
    if grid.shape != spec.shape:
        raise InputError(
            f"see_through must have shape {spec.shape} to match spec; got {grid.shape}"
        )
    radius = check_positive(cover_radius_m, "cover_radius_m")
    check_option(fallback, "fallback", _FALLBACKS)
    objs = list(objects)
    vps = list(viewpoints)
    for i, o in enumerate(objs):
        if not isinstance(o, ObjectNode):
            raise InputTypeError(f"objects[{i}] must be an ObjectNode; got {type(o).__name__}")
    for i, v in enumerate(vps):
        if not isinstance(v, ViewpointNode):
            raise InputTypeError(f"viewpoints[{i}] must be a ViewpointNode; got {type(v).__name__}")
    if not objs or not vps:
        return ()
    res = spec.resolution_m
    centre = np.array([o.position[:2] for o in objs], dtype=np.float64)  # (O, 2)
    half = np.array([o.size[:2] for o in objs], dtype=np.float64) / 2.0
    lo = centre - half
    hi = centre + half
    vxy = np.array([v.position[:2] for v in vps], dtype=np.float64)  # (V, 2)
    # Nearest point of each footprint box to each viewpoint, and the distance to it.
    near = np.clip(vxy[None, :, :], lo[:, None, :], hi[:, None, :])  # (O, V, 2)
    diff = vxy[None, :, :] - near
    dist = np.hypot(diff[..., 0], diff[..., 1])  # (O, V)
    inside = dist <= 0.5 * res
    # End the sight line half a cell outside the footprint, toward the viewpoint.
    unit = diff / np.where(dist > 0, dist, 1.0)[..., None]
    end_xy = near + unit * (0.5 * res)
    start_c = world_to_cell(np.broadcast_to(vxy[None], end_xy.shape).reshape(-1, 2), spec)
    end_c = world_to_cell(end_xy.reshape(-1, 2), spec)
    # Sight lines must start and end inside the grid.
    ok_bounds = (cells_in_bounds(start_c, spec) & cells_in_bounds(end_c, spec)).reshape(dist.shape)
    seen = np.array(inside, dtype=bool)  # (O, V): line of sight, computed only where needed
    seen_flat = seen.reshape(-1)  # a view

    def check(mask: NDArray[np.bool_]) -> None:
        idx = np.flatnonzero((mask & ok_bounds & ~inside).ravel())
        if idx.size:
            seen_flat[idx] = lines_of_sight(grid, start_c[idx], end_c[idx])

    check(dist <= radius)
    covered = seen & (dist <= radius)
    pairs: set[tuple[int, int]] = set()
    for oi, vi in zip(*np.nonzero(covered), strict=True):
        pairs.add((objs[oi].id, vps[vi].id))
    if fallback != "none":
        lonely: NDArray[np.bool_] = ~np.any(covered, axis=1)
        check(lonely[:, None] & (dist > radius))
        for oi in np.flatnonzero(lonely):
            vis = np.flatnonzero(seen[oi])
            if vis.size:
                vi = int(vis[np.argmin(dist[oi, vis])])
            elif fallback == "closest_visible_or_closest":
                vi = int(np.argmin(dist[oi]))
            else:
                continue
            pairs.add((objs[oi].id, vps[vi].id))
    return tuple(ObjectViewpointEdge(object_id=o, viewpoint_id=v) for o, v in sorted(pairs))
