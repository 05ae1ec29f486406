"""Shortest paths on the agent's own traversable grid and a discrete path follower.

Paths come from :class:`skimage.graph.MCP_Geometric` (8-connected, Euclidean step lengths), so
no search loop runs in Python. Cells near obstacles cost a little more, which keeps paths off
the walls without forbidding narrow doors.

>>> from strive.core.grid import GridSpec
>>> trav = np.ones((20, 20), dtype=bool); trav[:15, 10] = False        # a wall with a gap
>>> spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(20, 20))
>>> field = distance_field(trav, spec, (0.25, 0.25), clearance_cost=0.0)
>>> round(field.distance_m((1.85, 0.25)), 2) > 1.6 + 1.0                # it must go round
True
>>> field.path((1.85, 0.25)).shape[1]
2
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from strive.core.checks import check_array, check_positive
from strive.core.errors import InputError, NoPathError
from strive.core.grid import GridSpec
from strive.geometry.angles import wrap_angle
from strive.geometry.grid import cell_to_world, cells_in_bounds, world_to_cell
from strive.protocols import Action

__all__ = [
    "DistanceField",
    "distance_field",
    "follow_path",
    "path_length_m",
    "snap_to_traversable",
]


def snap_to_traversable(
    traversable: NDArray[np.bool_],
    spec: GridSpec,
    xy: tuple[float, float],
    *,
    max_distance_m: float = 0.6,
) -> tuple[int, int] | None:
    """The traversable cell nearest to ``xy`` within ``max_distance_m``, or ``None``."""
    cell = world_to_cell([xy], spec)[0]
    r, c = int(cell[0]), int(cell[1])
    h, w = traversable.shape
    if 0 <= r < h and 0 <= c < w and traversable[r, c]:
        return (r, c)
    k = max(1, int(math.ceil(max_distance_m / spec.resolution_m)))
    r0, r1 = max(r - k, 0), min(r + k + 1, h)
    c0, c1 = max(c - k, 0), min(c + k + 1, w)
    if r0 >= r1 or c0 >= c1:
        return None
    win = traversable[r0:r1, c0:c1]
    rows, cols = np.nonzero(win)
    if rows.size == 0:
        return None
    d2 = (rows + r0 - r) ** 2 + (cols + c0 - c) ** 2
    i = int(np.argmin(d2))
    if math.sqrt(float(d2[i])) * spec.resolution_m > max_distance_m:
        return None
    return (int(rows[i] + r0), int(cols[i] + c0))


@dataclass(frozen=True, eq=False)
class DistanceField:
    """Path lengths from one source cell to every cell of a grid."""

    spec: GridSpec
    """The grid."""
    lengths_m: NDArray[np.float64]
    """Path length in metres from the source along the cheapest path, shape ``spec.shape``
    (``inf``: unreachable)."""
    source: tuple[int, int]
    """The source cell ``(row, col)``."""
    _traversable: NDArray[np.bool_]
    _mcp: Any
    _offset: tuple[int, int] = (0, 0)

    def distance_m(self, xy: tuple[float, float], *, snap_m: float = 0.6) -> float:
        """Path length to the traversable cell nearest ``xy`` (``inf`` when unreachable)."""
        cell = snap_to_traversable(self._traversable, self.spec, xy, max_distance_m=snap_m)
        if cell is None:
            return math.inf
        return float(self.lengths_m[cell])

    def distances_m(self, points_xy: ArrayLike) -> NDArray[np.float64]:
        """Path lengths to many points (no snapping; ``inf`` outside or unreachable)."""
        pts = check_array(points_xy, "points_xy", ndim=2, dtype=np.float64)
        cells = world_to_cell(pts, self.spec)
        inside = cells_in_bounds(cells, self.spec)
        out = np.full(pts.shape[0], np.inf)
        out[inside] = self.lengths_m[cells[inside, 0], cells[inside, 1]]
        return out

    def path(self, xy: tuple[float, float], *, snap_m: float = 0.6) -> NDArray[np.float64]:
        """World ``(x, y)`` cell centres from the source to the cell nearest ``xy``.

        Raises
        ------
        NoPathError
            When no traversable cell near ``xy`` is reachable.
        """
        cell = snap_to_traversable(self._traversable, self.spec, xy, max_distance_m=snap_m)
        if cell is None or not math.isfinite(self.lengths_m[cell]):
            raise NoPathError(f"no path from cell {self.source} to {xy}")
        r0, c0 = self._offset
        cells = np.asarray(self._mcp.traceback((cell[0] - r0, cell[1] - c0)), dtype=np.int64)
        return cell_to_world(cells + np.array([r0, c0]), self.spec)


def _check_grid(
    traversable: ArrayLike, spec: GridSpec, blocked: NDArray[np.bool_] | None
) -> NDArray[np.bool_]:
    trav = check_array(traversable, "traversable", ndim=2, dtype=bool)
    if trav.shape != spec.shape:
        raise InputError(
            f"traversable must have shape {spec.shape} to match spec; got {trav.shape}"
        )
    if blocked is not None:
        trav = trav & ~check_array(blocked, "blocked", shape=spec.shape, dtype=bool)
    out: NDArray[np.bool_] = trav
    return out


def _bounding_box(mask: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    """``(r0, r1, c0, c1)`` of the ``True`` cells (maps carry unknown margins: plan inside)."""
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def distance_field(
    traversable: ArrayLike,
    spec: GridSpec,
    source_xy: tuple[float, float],
    *,
    blocked: NDArray[np.bool_] | None = None,
    clearance_cost: float = 1.0,
    clearance_m: float = 0.3,
    snap_m: float = 0.6,
    geometric_lengths: bool = True,
) -> DistanceField:
    """Cheapest-path lengths from ``source_xy`` over the traversable cells.

    Parameters
    ----------
    traversable : array_like of bool, shape (H, W)
        Cells the agent centre may occupy (agent radius already inflated).
    spec : GridSpec
        The grid of ``traversable``.
    source_xy : (x, y)
        Start in world metres; snapped to the nearest traversable cell within ``snap_m``.
    blocked : ndarray of bool, optional
        Extra cells to avoid (e.g. where the agent collided).
    clearance_cost : float
        Extra relative cost of cells closer than ``clearance_m`` to a non-traversable cell.
    clearance_m : float
        Width of that band.
    snap_m : float
        Largest snap distance for the source.
    geometric_lengths : bool
        Report geometric path lengths (a second, unit-cost pass). With ``False`` the field
        holds the weighted costs in metres-equivalent (larger near obstacles) and costs half.

    Returns
    -------
    DistanceField
        ``lengths_m`` are geometric path lengths (metres) along the chosen paths.

    Raises
    ------
    NoPathError
        When no traversable cell lies within ``snap_m`` of the source.
    """
    import cv2
    from skimage.graph import MCP_Geometric

    trav = _check_grid(traversable, spec, blocked)
    check_positive(clearance_cost, "clearance_cost", allow_zero=True)
    source = snap_to_traversable(trav, spec, source_xy, max_distance_m=snap_m)
    if source is None:
        raise NoPathError(f"no traversable cell within {snap_m} m of the source {source_xy}")
    r0, r1, c0, c1 = _bounding_box(trav)
    sub = trav[r0:r1, c0:c1]
    costs = np.where(sub, 1.0, np.inf)
    if clearance_cost > 0:
        dist = cv2.distanceTransform(sub.astype(np.uint8), cv2.DIST_L2, 3) * spec.resolution_m
        costs = np.where(sub & (dist < clearance_m), 1.0 + clearance_cost, costs)
    mcp = MCP_Geometric(costs)
    local_source = (source[0] - r0, source[1] - c0)
    cum, _ = mcp.find_costs([local_source])
    if clearance_cost > 0 and geometric_lengths:
        # paths follow the weighted costs; reported lengths are geometric (unit-cost pass)
        unit = MCP_Geometric(np.where(sub, 1.0, np.inf))
        lengths, _ = unit.find_costs([local_source])
    else:
        lengths = cum
    lengths_m = np.full(spec.shape, np.inf)
    lengths_m[r0:r1, c0:c1] = np.asarray(lengths, dtype=np.float64) * spec.resolution_m
    return DistanceField(
        spec=spec,
        lengths_m=lengths_m,
        source=source,
        _traversable=trav,
        _mcp=mcp,
        _offset=(r0, c0),
    )


def path_length_m(path_xy: ArrayLike) -> float:
    """Length of a polyline in metres."""
    p = check_array(path_xy, "path_xy", ndim=2, dtype=np.float64)
    if p.shape[0] < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def follow_path(
    xy: tuple[float, float],
    yaw_rad: float,
    path_xy: NDArray[np.float64],
    *,
    lookahead_m: float = 0.5,
    turn_step_rad: float = math.radians(30.0),
) -> tuple[Action, int]:
    """The next discrete action to follow ``path_xy`` from pose ``(xy, yaw)``.

    The agent heads for the path point ``lookahead_m`` beyond the path point nearest to it;
    it turns when the heading error exceeds half a turn step, else moves forward.

    Returns
    -------
    action : str
        ``"move_forward"``, ``"turn_left"`` or ``"turn_right"``; ``"stop"`` when the path end is
        within one cell.
    progress : int
        Index of the path point nearest the agent (callers may drop the points before it).
    """
    if path_xy.shape[0] == 0:
        return "stop", 0
    here = np.asarray(xy)
    d = np.hypot(*(path_xy - here).T)
    i = int(np.argmin(d))
    end_d = float(d[-1])
    if end_d < 0.1:
        return "stop", i
    seg = np.hypot(*np.diff(path_xy[i:], axis=0).T) if path_xy.shape[0] - i > 1 else np.zeros(0)
    acc = np.cumsum(seg)
    j = i + int(np.searchsorted(acc, lookahead_m)) + 1 if acc.size else i
    j = min(j, path_xy.shape[0] - 1)
    target = path_xy[j]
    heading = math.atan2(float(target[1] - here[1]), float(target[0] - here[0]))
    err = wrap_angle(heading - yaw_rad)
    if abs(err) > 0.5 * turn_step_rad + 1e-6:
        return ("turn_left" if err > 0 else "turn_right"), i
    return "move_forward", i
