"""Frontier cells and frontier clusters (segments) on a 2-D grid.

A frontier cell is a traversable cell with an unobserved 8-neighbour.

>>> from strive.core.grid import GridSpec
>>> trav = np.zeros((5, 6), dtype=bool); trav[1:4, 1:4] = True
>>> obs = np.zeros((5, 6), dtype=bool); obs[:, :4] = True
>>> frontier_mask(trav, obs)[:, 3].tolist()
[False, True, True, True, False]
>>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(5, 6))
>>> [c.size for c in frontier_clusters(frontier_mask(trav, obs), spec, min_cells=1)]
[3]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from strive.core.checks import check_array, check_int, check_positive
from strive.core.errors import InputError
from strive.core.grid import GridSpec
from strive.geometry.grid import cell_to_world

__all__ = ["FrontierCluster", "frontier_clusters", "frontier_mask"]


@dataclass(frozen=True, eq=False)
class FrontierCluster:
    """A cluster (segment) of frontier cells.

    Attributes
    ----------
    id : int
        Index in the list it came from (not stable across calls).
    cells : ndarray of int64, shape (N, 2)
        ``(row, col)`` cells in the grid it was computed on.
    points_xy : ndarray of float64, shape (N, 2)
        World ``(x, y)`` of the cell centres, metres.
    centroid_xy : (float, float)
        Mean of ``points_xy``.
    """

    id: int
    cells: NDArray[np.int64]
    points_xy: NDArray[np.float64]
    centroid_xy: tuple[float, float]

    @property
    def size(self) -> int:
        """Number of cells."""
        return int(self.cells.shape[0])


def frontier_mask(traversable: ArrayLike, observed: ArrayLike) -> NDArray[np.bool_]:
    """Traversable cells that have an unobserved 8-neighbour (cells outside the grid count).

    Parameters
    ----------
    traversable, observed : array_like of bool, shape (H, W)

    Returns
    -------
    ndarray of bool, shape (H, W)
        A new array.
    """
    import cv2

    trav = check_array(traversable, "traversable", ndim=2, dtype=bool)
    obs = check_array(observed, "observed", ndim=2, dtype=bool)
    if trav.shape != obs.shape:
        raise InputError(
            f"traversable and observed must have the same shape; got {trav.shape} and {obs.shape}"
        )
    unknown = np.pad((~obs).astype(np.uint8), 1, constant_values=1)
    near_unknown = cv2.dilate(unknown, np.ones((3, 3), np.uint8))[1:-1, 1:-1].astype(bool)
    out: NDArray[np.bool_] = trav & near_unknown
    return out


def frontier_clusters(
    frontier: ArrayLike,
    spec: GridSpec,
    *,
    exclude_xy: tuple[float, float] | None = None,
    exclude_radius_m: float = 0.945,
    link_distance_m: float = 0.3,
    min_cells: int = 3,
) -> list[FrontierCluster]:
    """Group frontier cells into clusters.

    Cells within ``exclude_radius_m`` of ``exclude_xy`` (the agent) are dropped first. Two
    frontier cells belong to the same cluster when a chain of frontier cells links them with
    steps of at most ``link_distance_m``. Clusters with fewer than ``min_cells`` cells are
    dropped.

    Parameters
    ----------
    frontier : array_like of bool, shape (H, W)
        Frontier cells (see :func:`frontier_mask`).
    spec : GridSpec
        The grid of ``frontier``.
    exclude_xy : (x, y), optional
        World position around which frontier cells are ignored.
    exclude_radius_m : float
        Radius of that exclusion.
    link_distance_m : float
        Largest gap bridged inside one cluster.
    min_cells : int
        Smallest cluster kept.

    Returns
    -------
    list of FrontierCluster
        Largest first; ties broken by position.
    """
    import cv2

    f = check_array(frontier, "frontier", ndim=2, dtype=bool)
    if f.shape != spec.shape:
        raise InputError(f"frontier must have shape {spec.shape} to match spec; got {f.shape}")
    link = check_positive(link_distance_m, "link_distance_m", allow_zero=True)
    keep_min = check_int(min_cells, "min_cells", minimum=1)
    rows, cols = np.nonzero(f)
    if rows.size == 0:
        return []
    if exclude_xy is not None:
        radius = check_positive(exclude_radius_m, "exclude_radius_m", allow_zero=True)
        pts = cell_to_world(np.stack([rows, cols], axis=1), spec)
        far = np.hypot(pts[:, 0] - exclude_xy[0], pts[:, 1] - exclude_xy[1]) > radius
        rows, cols = rows[far], cols[far]
        if rows.size == 0:
            return []
    work = np.zeros(spec.shape, dtype=np.uint8)
    work[rows, cols] = 1
    # Dilating by half the link distance joins cells whose gap is at most the link distance.
    half = int(math.floor(0.5 * link / spec.resolution_m))
    if half > 0:
        k = 2 * half + 1
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
        joined = cv2.dilate(work, kernel)
    else:
        joined = work
    _, labels = cv2.connectedComponents(joined, connectivity=8)
    lab = labels[rows, cols]
    order = np.argsort(lab, kind="stable")
    lab_sorted = lab[order]
    bounds = np.flatnonzero(np.diff(lab_sorted)) + 1
    groups = np.split(order, bounds)
    clusters: list[tuple[NDArray[np.int64], NDArray[np.float64]]] = []
    for g in groups:
        if g.size < keep_min:
            continue
        cells = np.stack([rows[g], cols[g]], axis=1).astype(np.int64)
        clusters.append((cells, cell_to_world(cells, spec)))
    clusters.sort(key=lambda c: (-c[0].shape[0], int(c[0][0, 0]), int(c[0][0, 1])))
    return [
        FrontierCluster(
            id=i,
            cells=cells,
            points_xy=pts,
            centroid_xy=(float(pts[:, 0].mean()), float(pts[:, 1].mean())),
        )
        for i, (cells, pts) in enumerate(clusters)
    ]
