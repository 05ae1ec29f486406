"""Line of sight and ray casting on boolean grids (``True`` = free / see-through).

>>> free = np.ones((5, 5), dtype=bool); free[2, 2] = False
>>> line_of_sight(free, (0, 0), (4, 4)), line_of_sight(free, (0, 0), (0, 4))
(False, True)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from strive.core.checks import check_array, check_int, check_positive
from strive.core.errors import InputError

__all__ = ["cast_rays", "free_at", "line_cells", "line_of_sight", "lines_of_sight"]


def _grid(free: ArrayLike) -> NDArray[np.bool_]:
    return check_array(free, "free", ndim=2, dtype=bool)


def _cell(c: ArrayLike, name: str) -> NDArray[np.int64]:
    arr = check_array(c, name, shape=(2,), dtype=np.int64)
    return arr


def line_cells(start: ArrayLike, end: ArrayLike) -> NDArray[np.int64]:
    """Cells of the digital straight line (Bresenham) from ``start`` to ``end``, both included.

    Returns
    -------
    ndarray of int64, shape (N, 2)
        ``(row, col)`` cells in order.
    """
    from skimage.draw import line

    a = _cell(start, "start")
    b = _cell(end, "end")
    rr, cc = line(int(a[0]), int(a[1]), int(b[0]), int(b[1]))
    return np.stack([rr, cc], axis=1).astype(np.int64)


def line_of_sight(free: ArrayLike, start: ArrayLike, end: ArrayLike) -> bool:
    """Whether every cell of the straight line from ``start`` to ``end`` is free and in bounds."""
    g = _grid(free)
    return bool(lines_of_sight(g, np.asarray([start]), np.asarray([end]))[0])


def lines_of_sight(
    free: ArrayLike, starts: ArrayLike, ends: ArrayLike, *, step_cells: float = 0.5
) -> NDArray[np.bool_]:
    """Vectorised line of sight for many segments.

    Each segment is sampled every ``step_cells`` (and at both ends, through cell centres);
    it is clear when every sample is a free in-bounds cell. With the default half-cell step
    this is at least as strict as the Bresenham line.

    Parameters
    ----------
    free : array_like of bool, shape (H, W)
        ``True`` where a line may pass.
    starts, ends : array_like of int, shape (N, 2)
        Segment end cells ``(row, col)``.
    step_cells : float
        Sampling step in cells.

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    g = _grid(free)
    a = check_array(starts, "starts", ndim=2, dtype=np.float64)
    b = check_array(ends, "ends", ndim=2, dtype=np.float64)
    if a.shape != b.shape or (a.size and a.shape[1] != 2):
        raise InputError(
            f"starts and ends must both have shape (N, 2); got {a.shape} and {b.shape}"
        )
    step = check_positive(step_cells, "step_cells")
    n = a.shape[0]
    out = np.zeros(n, dtype=bool)
    if n == 0:
        return out
    length = np.hypot(*(b - a).T)
    # Each segment gets its own samples t = k / m_i (k = 0..m_i), so the answer for a segment
    # never depends on the other segments of the batch; shorter segments repeat their end point
    # to fill the chunk's array. Chunks of similar lengths bound the memory.
    m = np.ceil(length / step).astype(np.int64) + 1
    order = np.argsort(length)
    chunk = 4096
    for lo in range(0, n, chunk):
        idx = order[lo : lo + chunk]
        k_max = int(m[idx].max())
        t = np.minimum(np.arange(k_max + 1)[None, :] / m[idx][:, None], 1.0)
        pts = a[idx, None, :] + (b[idx] - a[idx])[:, None, :] * t[:, :, None]
        out[idx] = free_at(g, pts).all(axis=1)
    return out


def free_at(free: NDArray[np.bool_], points_rc: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Whether each fractional ``(row, col)`` sample rounds to a free in-bounds cell of ``free``.

    ``free`` has shape (H, W); ``points_rc`` has shape (..., 2) and the result its shape
    without the last axis. No input is modified.

    >>> free = np.ones((3, 3), dtype=bool)
    >>> free_at(free, np.array([[0.2, 0.0], [2.4, 1.6], [3.0, 0.0]]))
    array([ True,  True, False])
    """
    r = np.rint(points_rc[..., 0]).astype(np.int64)
    c = np.rint(points_rc[..., 1]).astype(np.int64)
    h, w = free.shape
    inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
    vals = np.zeros(r.shape, dtype=bool)
    vals[inside] = free[r[inside], c[inside]]
    return vals


def cast_rays(
    free: ArrayLike,
    origin: ArrayLike,
    *,
    n_rays: int = 72,
    max_range_cells: float,
    step_cells: float = 0.5,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Cast ``n_rays`` rays from ``origin`` until they leave free space or reach the range.

    Parameters
    ----------
    free : array_like of bool, shape (H, W)
        ``True`` where a ray may pass.
    origin : array_like, shape (2,)
        Start cell ``(row, col)``; fractional cells are allowed.
    n_rays : int
        Rays at angles ``2π k / n_rays`` counter-clockwise from +col (+x).
    max_range_cells : float
        Longest ray in cells.
    step_cells : float
        March step in cells.

    Returns
    -------
    angles_rad : ndarray, shape (n_rays,)
        Ray directions (0 = +x, π/2 = +y).
    ranges_cells : ndarray, shape (n_rays,)
        Distance travelled in free space along each ray, in cells (0 when the origin is blocked).
    """
    g = _grid(free)
    o = check_array(origin, "origin", shape=(2,), dtype=np.float64)
    m = check_int(n_rays, "n_rays", minimum=1)
    rng_max = check_positive(max_range_cells, "max_range_cells")
    step = check_positive(step_cells, "step_cells")
    angles = 2.0 * np.pi * np.arange(m) / m
    s = np.arange(0.0, rng_max + 1e-9, step)
    rr = o[0] + np.sin(angles)[:, None] * s[None, :]
    cc = o[1] + np.cos(angles)[:, None] * s[None, :]
    blocked = ~free_at(g, np.stack([rr, cc], axis=-1))
    first = np.where(blocked.any(axis=1), blocked.argmax(axis=1), s.size)
    ranges = np.where(first > 0, s[np.maximum(first - 1, 0)], 0.0)
    ranges = np.where(first == s.size, s[-1], ranges)
    return angles, ranges.astype(np.float64)
