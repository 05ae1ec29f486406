"""Immutable house descriptions in the world frame of DESIGN.md §3 (x, y floor plane, z up).

A :class:`House` holds rooms (floor polygons), walls (zero-thickness vertical planes with door and
window holes) and objects (oriented boxes). Loaders (:mod:`strive.sim.procthor`) and the
procedural generator (:mod:`strive.sim.procedural`) produce them; the renderer, the ground-truth
map, the detector and the episode generator read them.

An object's ``size`` is given in its own axes: ``size[0]`` along its front direction (the
heading ``yaw_rad``), ``size[1]`` across it (to its left) and ``size[2]`` vertically. For a
ProcTHOR asset with bounding box ``(bx, by, bz)`` (Unity local width, height, depth; front =
local +z) that is ``(bz, bx, by)``.

>>> room = HouseRoom(id=0, room_type="Bedroom", polygon=((0, 0), (4, 0), (4, 3), (0, 3)))
>>> bed = SimObject(instance_id=1, object_type="Bed", label="bed", room_id=0,
...                 center=(2.0, 1.5, 0.3), size=(2.0, 1.4, 0.6), yaw_rad=0.0)
>>> house = House(house_id="toy", rooms=(room,), walls=walls_around(room), objects=(bed,))
>>> len(house.walls), house.bounds_xy
(4, (0.0, 0.0, 4.0, 3.0))
>>> np.round(bed.footprint(), 2).tolist()
[[3.0, 0.8], [3.0, 2.2], [1.0, 2.2], [1.0, 0.8]]
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from strive.core.errors import InputError

__all__ = [
    "DEFAULT_WALL_HEIGHT_M",
    "House",
    "HouseRoom",
    "SimObject",
    "Wall",
    "WallHole",
    "walls_around",
]

#: Wall (ceiling) height used where none is given.
DEFAULT_WALL_HEIGHT_M = 2.7

HoleKind = Literal["door", "window"]


def _xy(value: tuple[float, float] | NDArray[np.float64], name: str) -> tuple[float, float]:
    a, b = (float(v) for v in value)
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError(f"{name} must be finite; got {(a, b)}")
    return (a, b)


@dataclass(frozen=True)
class HouseRoom:
    """One room: its id, ProcTHOR room type and floor polygon (world ``(x, y)`` metres)."""

    id: int
    """Room number (``"room|<id>"`` in ProcTHOR). Unique within a house."""
    room_type: str
    """``"Kitchen"``, ``"LivingRoom"``, ``"Bedroom"`` or ``"Bathroom"`` (any string is kept)."""
    polygon: tuple[tuple[float, float], ...]
    """Simple polygon of at least three ``(x, y)`` vertices, either orientation."""

    def __post_init__(self) -> None:
        pts = tuple(_xy(p, "polygon vertex") for p in self.polygon)
        if len(pts) < 3:
            raise InputError(f"room {self.id} polygon needs at least 3 vertices; got {len(pts)}")
        object.__setattr__(self, "polygon", pts)

    @property
    def area_m2(self) -> float:
        """Polygon area in square metres (shoelace formula)."""
        p = np.asarray(self.polygon)
        x, y = p[:, 0], p[:, 1]
        return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2.0)

    @property
    def centroid_xy(self) -> tuple[float, float]:
        """Area centroid of the polygon."""
        p = np.asarray(self.polygon)
        x, y = p[:, 0], p[:, 1]
        x1, y1 = np.roll(x, -1), np.roll(y, -1)
        cross = x * y1 - x1 * y
        a = cross.sum() / 2.0
        if abs(a) < 1e-12:
            return (float(x.mean()), float(y.mean()))
        return (
            float(((x + x1) * cross).sum() / (6 * a)),
            float(((y + y1) * cross).sum() / (6 * a)),
        )


@dataclass(frozen=True)
class WallHole:
    """An opening in a wall: ``[start_m, end_m]`` along the wall, ``[bottom_m, top_m]`` above floor.

    ``start_m`` and ``end_m`` are distances from the wall's ``start_xy`` towards ``end_xy``.
    """

    start_m: float
    end_m: float
    bottom_m: float
    top_m: float
    kind: HoleKind = "door"

    def __post_init__(self) -> None:
        vals = (self.start_m, self.end_m, self.bottom_m, self.top_m)
        if not all(math.isfinite(float(v)) for v in vals):
            raise InputError(f"wall hole bounds must be finite; got {vals}")
        if self.end_m <= self.start_m or self.top_m <= self.bottom_m:
            raise InputError(f"wall hole must have end > start and top > bottom; got {vals}")


@dataclass(frozen=True)
class Wall:
    """A zero-thickness vertical wall from ``start_xy`` to ``end_xy``, ``height_m`` tall."""

    start_xy: tuple[float, float]
    """First end point ``(x, y)`` in metres."""
    end_xy: tuple[float, float]
    """Second end point ``(x, y)`` in metres."""
    height_m: float = DEFAULT_WALL_HEIGHT_M
    """Height above the floor."""
    holes: tuple[WallHole, ...] = ()
    """Door and window openings along the wall."""
    room_id: int | None = None
    """The room the wall faces, when known."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_xy", _xy(self.start_xy, "start_xy"))
        object.__setattr__(self, "end_xy", _xy(self.end_xy, "end_xy"))
        if not (math.isfinite(self.height_m) and self.height_m > 0):
            raise InputError(f"wall height_m must be > 0; got {self.height_m}")
        object.__setattr__(self, "holes", tuple(self.holes))

    @property
    def length_m(self) -> float:
        """Length of the wall in metres."""
        return math.dist(self.start_xy, self.end_xy)

    def pieces(self) -> list[tuple[float, float, float, float]]:
        """The wall as solid rectangles ``(s0_m, s1_m, bottom_m, top_m)`` along it, holes removed.

        >>> w = Wall((0, 0), (4, 0), 2.5, holes=(WallHole(1.0, 2.0, 0.0, 2.0),))
        >>> w.pieces()
        [(0.0, 1.0, 0.0, 2.5), (1.0, 2.0, 2.0, 2.5), (2.0, 4.0, 0.0, 2.5)]
        """
        length = self.length_m
        h = self.height_m
        cuts = {0.0, length}
        holes = []
        for hole in self.holes:
            s0, s1 = max(0.0, hole.start_m), min(length, hole.end_m)
            if s1 > s0:
                holes.append((s0, s1, max(0.0, hole.bottom_m), min(h, hole.top_m)))
                cuts.update((s0, s1))
        edges = sorted(cuts)
        out: list[tuple[float, float, float, float]] = []
        for a, b in itertools.pairwise(edges):
            if b - a < 1e-9:
                continue
            mid = 0.5 * (a + b)
            # Vertical intervals removed at this stretch, merged.
            gaps = sorted((lo, hi) for s0, s1, lo, hi in holes if s0 <= mid <= s1 and hi > lo)
            z = 0.0
            for lo, hi in gaps:
                if lo > z + 1e-9:
                    out.append((a, b, z, lo))
                z = max(z, hi)
            if h > z + 1e-9:
                out.append((a, b, z, h))
        return out


@dataclass(frozen=True)
class SimObject:
    """An object as an oriented box."""

    instance_id: int
    """``>= 1``, unique within a house; the value of its pixels in instance renders."""
    object_type: str
    """ProcTHOR type name (``"Bed"``, ``"HousePlant"``, ``"ObjaPainting"`` ...)."""
    label: str
    """Detector label (:func:`strive.sim.labels.label_for_type`)."""
    room_id: int | None
    """The room that holds it (``None``: none does)."""
    center: tuple[float, float, float]
    """Centre ``(x, y, z)`` of the box in metres; ``z`` is the height of its middle above the
    floor."""
    size: tuple[float, float, float]
    """Full extents ``(sx, sy, sz)`` in metres along its front, its left and up."""
    yaw_rad: float = 0.0
    """Heading of its front, counter-clockwise from +x."""
    parent_id: int | None = None
    """``instance_id`` of the object it stands on or in (ProcTHOR ``children``), or ``None``."""

    def __post_init__(self) -> None:
        if isinstance(self.instance_id, bool) or int(self.instance_id) < 1:
            raise InputError(f"instance_id must be an integer >= 1; got {self.instance_id!r}")
        c = tuple(float(v) for v in self.center)
        s = tuple(float(v) for v in self.size)
        if len(c) != 3 or not all(math.isfinite(v) for v in c):
            raise InputError(f"object {self.instance_id} center must be 3 finite numbers; got {c}")
        if len(s) != 3 or not all(math.isfinite(v) and v > 0 for v in s):
            raise InputError(f"object {self.instance_id} size must be 3 numbers > 0; got {s}")
        if not math.isfinite(self.yaw_rad):
            raise InputError(f"object {self.instance_id} yaw_rad must be finite")
        object.__setattr__(self, "instance_id", int(self.instance_id))
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "size", s)
        object.__setattr__(self, "yaw_rad", float(self.yaw_rad))

    @property
    def z_range_m(self) -> tuple[float, float]:
        """``(bottom, top)`` heights above the floor."""
        return (self.center[2] - self.size[2] / 2.0, self.center[2] + self.size[2] / 2.0)

    def footprint(self) -> NDArray[np.float64]:
        """The four floor-plane corners, counter-clockwise, shape ``(4, 2)`` in metres."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        hx, hy = self.size[0] / 2.0, self.size[1] / 2.0
        local = np.array([[hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
        rot = np.array([[c, -s], [s, c]])
        out: NDArray[np.float64] = local @ rot.T + np.asarray(self.center[:2])
        return out


@dataclass(frozen=True)
class House:
    """A one-storey house: rooms, walls and objects."""

    house_id: str
    """A name (``"procthor-multiroom.jsonl.gz#3"``, ``"procedural-5-seed..."``)."""
    rooms: tuple[HouseRoom, ...]
    """The rooms (:class:`HouseRoom`), with unique ids."""
    walls: tuple[Wall, ...]
    """The walls (:class:`Wall`)."""
    objects: tuple[SimObject, ...]
    """The objects (:class:`SimObject`), with unique instance ids."""
    skipped_objects: int = 0
    """Objects of the source that were left out because their size is unknown."""
    source: str = ""
    """Where it came from (a file path, ``"procedural"`` ...)."""
    _by_id: dict[int, SimObject] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rooms", tuple(self.rooms))
        object.__setattr__(self, "walls", tuple(self.walls))
        object.__setattr__(self, "objects", tuple(self.objects))
        if not self.rooms:
            raise InputError(f"house {self.house_id!r} has no rooms")
        ids = [r.id for r in self.rooms]
        if len(set(ids)) != len(ids):
            raise InputError(f"house {self.house_id!r} has duplicate room ids {ids}")
        by_id: dict[int, SimObject] = {}
        for o in self.objects:
            if o.instance_id in by_id:
                raise InputError(
                    f"house {self.house_id!r} has duplicate instance_id {o.instance_id}"
                )
            by_id[o.instance_id] = o
        object.__setattr__(self, "_by_id", by_id)

    def object(self, instance_id: int) -> SimObject:
        """The object with ``instance_id`` (raises :class:`InputError` if absent)."""
        try:
            return self._by_id[int(instance_id)]
        except KeyError:
            raise InputError(
                f"house {self.house_id!r} has no object with instance_id {instance_id}"
            ) from None

    def room(self, room_id: int) -> HouseRoom:
        """The room with ``room_id``."""
        for r in self.rooms:
            if r.id == room_id:
                return r
        raise InputError(f"house {self.house_id!r} has no room {room_id}")

    @property
    def bounds_xy(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` over room polygons and walls."""
        pts = [p for r in self.rooms for p in r.polygon]
        pts += [p for w in self.walls for p in (w.start_xy, w.end_xy)]
        a = np.asarray(pts, dtype=np.float64)
        return (
            float(a[:, 0].min()),
            float(a[:, 1].min()),
            float(a[:, 0].max()),
            float(a[:, 1].max()),
        )

    @property
    def ceiling_height_m(self) -> float:
        """The tallest wall (the ceiling height used by the renderer)."""
        return max((w.height_m for w in self.walls), default=DEFAULT_WALL_HEIGHT_M)

    def objects_of_type(self, *object_types: str) -> tuple[SimObject, ...]:
        """Objects whose ``object_type`` is one of ``object_types``."""
        wanted = set(object_types)
        return tuple(o for o in self.objects if o.object_type in wanted)


def walls_around(room: HouseRoom, *, height_m: float = DEFAULT_WALL_HEIGHT_M) -> tuple[Wall, ...]:
    """One wall per edge of ``room``'s polygon, without holes."""
    p = room.polygon
    return tuple(Wall(p[i], p[(i + 1) % len(p)], height_m, room_id=room.id) for i in range(len(p)))
