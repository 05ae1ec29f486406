"""The one pair of converters between world ``(x, y)`` metres and grid cells ``(row, col)``.

Rows grow along +y and columns along +x (see :class:`strive.core.grid.GridSpec`).

>>> from strive.core.grid import GridSpec
>>> spec = GridSpec(origin_xy=(-1.0, -2.0), resolution_m=0.5, shape=(8, 4))
>>> world_to_cell([[0.1, 0.3]], spec).tolist()
[[4, 2]]
>>> cell_to_world([[4, 2]], spec).tolist()
[[0.25, 0.25]]
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from strive.core.checks import check_array
from strive.core.errors import InputError
from strive.core.grid import GridSpec

__all__ = ["cell_to_world", "cells_in_bounds", "world_to_cell"]


def _pairs(value: ArrayLike, name: str, dtype: Any) -> NDArray[Any]:
    arr = check_array(value, name, dtype=dtype)
    if arr.ndim == 0 or arr.shape[-1] != 2:
        raise InputError(f"{name} must have shape (..., 2); got shape {arr.shape}")
    return arr


def world_to_cell(xy: ArrayLike, spec: GridSpec) -> NDArray[np.int64]:
    """Cells ``(row, col)`` containing world points ``(x, y)``.

    Parameters
    ----------
    xy : array_like, shape (..., 2)
        World coordinates in metres.
    spec : GridSpec
        The grid.

    Returns
    -------
    ndarray of int64, shape (..., 2)
        ``(row, col)`` per point; may lie outside the grid (see :func:`cells_in_bounds`).
    """
    p = _pairs(xy, "xy", np.float64)
    res = spec.resolution_m
    out = np.empty(p.shape, dtype=np.int64)
    out[..., 0] = np.floor((p[..., 1] - spec.origin_xy[1]) / res)
    out[..., 1] = np.floor((p[..., 0] - spec.origin_xy[0]) / res)
    return out


def cell_to_world(cells: ArrayLike, spec: GridSpec) -> NDArray[np.float64]:
    """World ``(x, y)`` of the centres of cells ``(row, col)``.

    Parameters
    ----------
    cells : array_like of int, shape (..., 2)
        Cells ``(row, col)``.
    spec : GridSpec
        The grid.

    Returns
    -------
    ndarray of float64, shape (..., 2)
        Cell centres in metres.
    """
    c = _pairs(cells, "cells", np.float64)
    res = spec.resolution_m
    out = np.empty(c.shape, dtype=np.float64)
    out[..., 0] = spec.origin_xy[0] + (c[..., 1] + 0.5) * res
    out[..., 1] = spec.origin_xy[1] + (c[..., 0] + 0.5) * res
    return out


def cells_in_bounds(cells: ArrayLike, spec: GridSpec) -> NDArray[np.bool_]:
    """Boolean ``(...)`` array: which cells ``(row, col)`` lie inside ``spec.shape``."""
    c = _pairs(cells, "cells", np.int64)
    r, q = c[..., 0], c[..., 1]
    inside: NDArray[np.bool_] = (r >= 0) & (r < spec.shape[0]) & (q >= 0) & (q < spec.shape[1])
    return inside
