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
    from shapely.geometry import Polygon

    m = check_array(mask, "mask", ndim=2, dtype=bool)
    # Upsample x2 so that cv2 traces pixel boundaries rather than pixel centres.
    up = np.repeat(np.repeat(m, 2, axis=0), 2, axis=1).astype(np.uint8)
    padded = np.pad(up, 1)
    contours, hierarchy = cv2.findContours(padded, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hierarchy is None:
        return []
    res = spec.resolution_m
    x0, y0 = spec.origin_xy

    polys: list[Polygon] = []
    hier = hierarchy[0]
    for i, cnt in enumerate(contours):
        if hier[i][3] != -1 or len(cnt) < 3:
            continue
        holes = []
        child = hier[i][2]
        while child != -1:
            if len(contours[child]) >= 3:
                holes.append(_exact_ring(contours[child], x0, y0, res))
            child = hier[child][0]
        poly = Polygon(_exact_ring(cnt, x0, y0, res), holes)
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


def _exact_ring(cnt: NDArray[Any], x0: float, y0: float, res: float) -> NDArray[np.float64]:
    """Map a contour of the x2-upsampled, 1-padded image to exact cell-corner coordinates.

    In the upsampled image each cell is a 2x2 block; boundary pixels have even coordinates on
    the low side and odd on the high side. Rounding ``(p + 1) // 2`` for odd values maps both
    to the shared cell corner.
    """
    pts = cnt[:, 0, :].astype(np.int64) - 1  # (col2, row2) in the unpadded x2 image
    col = (pts[:, 0] + 1) // 2
    row = (pts[:, 1] + 1) // 2
    out = np.stack([x0 + col * res, y0 + row * res], axis=1).astype(np.float64)
    # Remove consecutive duplicates created by the mapping.
    keep = np.ones(len(out), dtype=bool)
    keep[1:] = np.any(np.diff(out, axis=0) != 0, axis=1)
    return out[keep]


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
