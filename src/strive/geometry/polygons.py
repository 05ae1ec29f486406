"""Conversions between grid masks and shapely polygons in world metres.

>>> from strive.core.grid import GridSpec
>>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(10, 10))
>>> m = np.zeros((10, 10), dtype=bool); m[2:6, 3:8] = True
>>> polys = mask_to_polygons(m, spec)
>>> len(polys), round(polys[0].area, 3)
(1, 0.2)
>>> int(polygon_to_mask(polys[0], spec).sum())
20
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from strive.core.checks import check_array
from strive.core.grid import GridSpec

if TYPE_CHECKING:
    from shapely.geometry import Polygon

__all__ = ["mask_to_polygons", "polygon_to_mask"]


def mask_to_polygons(
    mask: ArrayLike, spec: GridSpec, *, min_area_m2: float = 0.0, simplify_m: float = 0.0
) -> list[Polygon]:
    """Outlines of the 8-connected components of ``mask`` as polygons in world metres.

    Cell boundaries are traced exactly (a polygon's area equals its cell count times the cell
    area, holes included), then optionally simplified by ``simplify_m``.

    Parameters
    ----------
    mask : array_like of bool, shape (H, W)
    spec : GridSpec
        The grid of ``mask``.
    min_area_m2 : float
        Drop polygons smaller than this.
    simplify_m : float
        Douglas-Peucker tolerance in metres (0 keeps the exact staircase outline).

    Returns
    -------
    list of shapely.geometry.Polygon
        Largest first.
    """
    import cv2
    import shapely

    m = check_array(mask, "mask", ndim=2, dtype=bool)
    # Upsample x2 (into a 1-cell zero border) so that cv2 traces pixel boundaries rather than
    # pixel centres.
    h, w = m.shape
    padded = np.zeros((2 * h + 2, 2 * w + 2), dtype=np.uint8)
    padded[1:-1, 1:-1] = np.repeat(np.repeat(m, 2, axis=0), 2, axis=1)
    contours, hierarchy = cv2.findContours(padded, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hierarchy is None:
        return []
    # Rings in polygon order, each outline followed by its holes; all of them are mapped to cell
    # corners in one pass and built by one shapely call (a floor's room holds hundreds of
    # speckle holes: one numpy pass and one Polygon per ring cost as much as the segmentation).
    hier = hierarchy[0]
    rings: list[int] = []
    owner: list[int] = []
    for i in np.flatnonzero(hier[:, 3] == -1).tolist():
        if len(contours[i]) < 3:
            continue
        k = owner[-1] + 1 if owner else 0
        rings.append(i)
        owner.append(k)
        child = int(hier[i][2])
        while child != -1:
            if len(contours[child]) >= 3:
                rings.append(child)
                owner.append(k)
            child = int(hier[child][0])
    if not rings:
        return []
    coords, ring_of_point = _exact_rings([contours[i] for i in rings], spec)
    shapes = shapely.polygons(shapely.linearrings(coords, indices=ring_of_point), indices=owner)

    polys: list[Polygon] = []
    for poly in shapes.tolist():
        if not poly.is_valid:
            poly = poly.buffer(0)
        if simplify_m > 0:
            poly = poly.simplify(simplify_m, preserve_topology=True)
        if poly.area >= min_area_m2 and not poly.is_empty:
            if poly.geom_type == "MultiPolygon":
                polys.extend(p for p in poly.geoms if p.area >= min_area_m2)
            else:
                polys.append(poly)
    polys.sort(key=lambda p: -p.area)
    return polys


def _exact_rings(
    contours: list[NDArray[Any]], spec: GridSpec
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Map contours of the x2-upsampled, 1-padded image to exact cell-corner coordinates.

    In the upsampled image each cell is a 2x2 block; boundary pixels have even coordinates on
    the low side and odd on the high side. Rounding ``(p + 1) // 2`` for odd values maps both
    to the shared cell corner. Returns the points of all rings, consecutive duplicates created
    by the mapping removed, and the index of the ring of each point.
    """
    lengths = np.array([len(c) for c in contours], dtype=np.intp)
    pts = np.concatenate(contours)[:, 0, :].astype(np.int64) - 1  # (col2, row2), unpadded x2
    x0, y0 = spec.origin_xy
    res = spec.resolution_m
    out = np.empty((len(pts), 2), dtype=np.float64)
    out[:, 0] = x0 + ((pts[:, 0] + 1) // 2) * res
    out[:, 1] = y0 + ((pts[:, 1] + 1) // 2) * res
    ring = np.repeat(np.arange(len(contours), dtype=np.intp), lengths)
    keep = np.ones(len(out), dtype=bool)
    keep[1:] = np.any(out[1:] != out[:-1], axis=1)
    keep[np.cumsum(lengths) - lengths] = True  # the first point of every ring stays
    return out[keep], ring[keep]


def polygon_to_mask(polygon: Polygon, spec: GridSpec) -> NDArray[np.bool_]:
    """Cells of ``spec`` whose centres lie inside ``polygon`` (holes excluded)."""
    from skimage.draw import polygon as fill

    out = np.zeros(spec.shape, dtype=bool)
    res = spec.resolution_m
    x0, y0 = spec.origin_xy

    def draw(coords: NDArray[np.float64], value: bool) -> None:
        cols = (coords[:, 0] - x0) / res - 0.5
        rows = (coords[:, 1] - y0) / res - 0.5
        rr, cc = fill(rows, cols, shape=spec.shape)
        out[rr, cc] = value

    draw(np.asarray(polygon.exterior.coords), True)
    for hole in polygon.interiors:
        draw(np.asarray(hole.coords), False)
    return out
