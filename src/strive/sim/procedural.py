"""Seeded procedural houses: 2–10 rectangular rooms, doors, windows, furniture and small objects;
and large homes and offices of 8–25 rooms along corridors in several wings.

The floor plan is a rectangle split recursively (largest room first, along its longer side).
The largest room becomes the living room and the smallest the bathroom (for three rooms or more);
the others are kitchens and bedrooms. Doors (0.9 m wide, 2.1 m tall) join the rooms along a
random spanning tree of the adjacency graph plus a few extra adjacent pairs; the living room has
the front door; outer walls get windows. Furniture is placed by room type (ProcTHOR type names,
sizes close to the median AI2-THOR asset of each type) against walls or free-standing, away from
door openings; small objects sit on tables, counters, beds and shelf boards; paintings and some
TVs hang on walls. A final pass removes free-standing furniture that would cut a room off.

:func:`generate_building` lays out larger buildings: a spine corridor with rooms along its
south side and one to three wings, each a corridor branching north with rooms on both sides;
every room has a door to its corridor, some neighbours share an extra door, and the corridors
join through wide openings. Homes get living rooms, a kitchen, bedrooms, bathrooms and a
study; offices get offices (desks with chairs and monitors), meeting rooms, a kitchen,
bathrooms and a lounge. Corridors (room type ``"Corridor"``) get plants, paintings and
benches. The rooms are the same rectangles the small houses use, furnished by the same
recipes.

>>> house = generate_house(n_rooms=4, rng=np.random.default_rng(0))
>>> len(house.rooms), sorted({r.room_type for r in house.rooms})
(4, ['Bathroom', 'Bedroom', 'Kitchen', 'LivingRoom'])
>>> len(house.objects) > 10
True
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any, Literal, get_args

import numpy as np

from strive.core.checks import check_instance, check_int
from strive.core.errors import InputError
from strive.sim.house import House, HouseRoom, SimObject, Wall, WallHole
from strive.sim.labels import label_for_type
from strive.sim.render import shelf_board_tops, support_height

__all__ = ["BUILDING_KINDS", "OBJECT_SIZES", "BuildingKind", "generate_building", "generate_house"]


@cache
def _data() -> dict[str, Any]:
    """The generator's data file, ``sim/data/procedural_recipes.json``, parsed."""
    text = resources.files("strive.sim").joinpath("data", "procedural_recipes.json").read_text()
    data: dict[str, Any] = json.loads(text)
    return data


#: Typical sizes ``(front depth, width, height)`` in metres by ProcTHOR object type: the
#: ``sizes`` of ``sim/data/procedural_recipes.json``, beside the recipes that place them.
OBJECT_SIZES: dict[str, tuple[float, float, float]] = {
    str(t): (float(d), float(w), float(h)) for t, (d, w, h) in _data()["sizes"].items()
}

_DOOR_W, _DOOR_H = 0.9, 2.1

#: An axis-aligned box ``(x0, y0, x1, y1[, level])`` in metres.
Box = tuple[float, ...]


@dataclass
class _Rect:
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def area(self) -> float:
        return (self.x1 - self.x0) * (self.y1 - self.y0)


@dataclass
class _Placed:
    obj: SimObject
    box: Box  # AABB x0, y0, x1, y1
    removable: bool


class _Builder:
    def __init__(self, rng: np.random.Generator, wall_h: float) -> None:
        self.rng = rng
        self.wall_h = wall_h
        self.placed: list[_Placed] = []
        self.hung: list[tuple[int, Box]] = []
        self.children: list[SimObject] = []
        self.next_id = 1

    def new_id(self) -> int:
        i = self.next_id
        self.next_id += 1
        return i

    def make(
        self,
        object_type: str,
        room: int,
        center: tuple[float, float, float],
        yaw: float,
        parent: int | None = None,
    ) -> SimObject:
        return SimObject(
            instance_id=self.new_id(),
            object_type=object_type,
            label=label_for_type(object_type),
            room_id=room,
            center=center,
            size=OBJECT_SIZES[object_type],
            yaw_rad=yaw,
            parent_id=parent,
        )


def _aabb(cx: float, cy: float, yaw: float, sx: float, sy: float) -> Box:
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    hx = 0.5 * (sx * c + sy * s)
    hy = 0.5 * (sx * s + sy * c)
    return (cx - hx, cy - hy, cx + hx, cy + hy)


def _overlap(a: Box, b: Box, margin: float = 0.0) -> bool:
    return not (
        a[2] + margin <= b[0]
        or b[2] + margin <= a[0]
        or a[3] + margin <= b[1]
        or b[3] + margin <= a[1]
    )


def _split(total_w: float, total_h: float, n: int, rng: np.random.Generator) -> list[_Rect]:
    rects = [_Rect(0.0, 0.0, total_w, total_h)]
    while len(rects) < n:
        rects.sort(key=lambda r: -r.area)
        r = rects.pop(0)
        f = float(rng.uniform(0.38, 0.62))
        if (r.x1 - r.x0) >= (r.y1 - r.y0):
            xm = round(r.x0 + f * (r.x1 - r.x0), 2)
            rects += [_Rect(r.x0, r.y0, xm, r.y1), _Rect(xm, r.y0, r.x1, r.y1)]
        else:
            ym = round(r.y0 + f * (r.y1 - r.y0), 2)
            rects += [_Rect(r.x0, r.y0, r.x1, ym), _Rect(r.x0, ym, r.x1, r.y1)]
    rects.sort(key=lambda r: (r.y0, r.x0))
    return rects


def _shared(a: _Rect, b: _Rect) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The segment shared by two rectangles' boundaries, or None."""
    for xa, xb in ((a.x1, b.x0), (a.x0, b.x1)):
        if abs(xa - xb) < 1e-6:
            lo, hi = max(a.y0, b.y0), min(a.y1, b.y1)
            if hi - lo > 1e-6:
                return ((xa, lo), (xa, hi))
    for ya, yb in ((a.y1, b.y0), (a.y0, b.y1)):
        if abs(ya - yb) < 1e-6:
            lo, hi = max(a.x0, b.x0), min(a.x1, b.x1)
            if hi - lo > 1e-6:
                return ((lo, ya), (hi, ya))
    return None


def generate_house(*, n_rooms: int = 5, rng: np.random.Generator) -> House:
    """A random house of ``n_rooms`` rooms (2–10), reproducible from ``rng``.

    Parameters
    ----------
    n_rooms : int
        Number of rooms, 2 to 10.
    rng : numpy.random.Generator
        The only source of randomness.

    Returns
    -------
    House
        ``source == "procedural"``; ``house_id`` is ``"procedural-<n>-<tag>"`` with a tag drawn
        from ``rng``.
    """
    import networkx as nx

    n = check_int(n_rooms, "n_rooms", minimum=2)
    if n > 10:
        raise InputError(f"n_rooms must be in [2, 10]; got {n}")
    check_instance(rng, "rng", np.random.Generator, what="a numpy.random.Generator")
    tag = int(rng.integers(0, 1_000_000_000))
    area = n * float(rng.uniform(13.0, 19.0))
    aspect = float(rng.uniform(1.0, 1.6))
    total_w = round(math.sqrt(area * aspect), 2)
    total_h = round(area / total_w, 2)
    rects = _split(total_w, total_h, n, rng)

    # room types by size
    order = sorted(range(n), key=lambda i: -rects[i].area)
    types = [""] * n
    types[order[0]] = "LivingRoom"
    rest = order[1:]
    if n >= 3:
        types[rest[-1]] = "Bathroom"
        rest = rest[:-1]
    if n >= 4 or (n == 3 and rng.random() < 0.5):
        k = int(rng.integers(len(rest)))
        types[rest.pop(k)] = "Kitchen"
    for i in rest:
        types[i] = "Bedroom" if (n < 6 or rng.random() < 0.7) else "Bathroom"
    rooms = _rect_rooms(rects, types)

    # doors
    graph = nx.Graph()
    graph.add_nodes_from(range(n))
    for i in range(n):
        for j in range(i + 1, n):
            seg = _shared(rects[i], rects[j])
            if seg is not None and math.dist(*seg) >= _DOOR_W + 0.6:
                hub = 0.0 if "LivingRoom" in (types[i], types[j]) else 0.5
                graph.add_edge(i, j, weight=float(rng.random()) + hub, seg=seg)
    tree = nx.minimum_spanning_tree(graph, weight="weight")
    door_pairs = set(tree.edges())
    for i, j in graph.edges():
        both_bath = types[i] == types[j] == "Bathroom"
        new_pair = (i, j) not in door_pairs and (j, i) not in door_pairs and not both_bath
        if new_pair and rng.random() < 0.25:
            door_pairs.add((i, j))
    doors: list[tuple[tuple[float, float], tuple[float, float]]] = []  # door interval end points
    for i, j in sorted(door_pairs):
        (ax, ay), (bx, by) = graph.edges[i, j]["seg"]
        length = math.dist((ax, ay), (bx, by))
        c = float(rng.uniform(0.3 + _DOOR_W / 2, length - 0.3 - _DOOR_W / 2))
        doors.append(_door_ends((ax, ay), (bx, by), c, _DOOR_W))

    wall_h = round(float(rng.uniform(2.5, 3.0)), 2)
    walls: list[Wall] = []
    windows: list[tuple[int, tuple[float, float], tuple[float, float], str]] = []
    living = order[0]
    front_done = False
    for room in rooms:
        r = rects[room.id]
        corners = room.polygon
        for e in range(4):
            p, q = corners[e], corners[(e + 1) % 4]
            length = math.dist(p, q)
            holes = _door_holes(p, q, doors)
            exterior = (
                abs(p[0] - q[0]) < 1e-9 and (abs(p[0]) < 1e-9 or abs(p[0] - total_w) < 1e-9)
            ) or (abs(p[1] - q[1]) < 1e-9 and (abs(p[1]) < 1e-9 or abs(p[1] - total_h) < 1e-9))
            if exterior and length >= 2.0:
                if room.id == living and not front_done:
                    c = length / 2
                    holes.append(WallHole(c - 0.5, c + 0.5, 0.0, _DOOR_H, "door"))
                    front_done = True
                    windows.append((room.id, p, q, "door"))
                elif rng.random() < 0.6 and not holes:
                    c = float(rng.uniform(0.8, length - 0.8))
                    holes.append(WallHole(c - 0.5, c + 0.5, 0.9, 2.0, "window"))
                    windows.append((room.id, p, q, "window"))
            walls.append(Wall(p, q, wall_h, holes=tuple(holes), room_id=room.id))
        del r

    return _furnished_house(
        f"procedural-{n}-{tag:09d}", rng, wall_h, rooms, rects, doors, walls, tag, n
    )


def _rect_rooms(rects: Sequence[_Rect], types: Sequence[str]) -> tuple[HouseRoom, ...]:
    """One rectangular :class:`HouseRoom` per rectangle, with ids 0, 1, … and the given types."""
    return tuple(
        HouseRoom(
            id=i,
            room_type=types[i],
            polygon=((r.x0, r.y0), (r.x1, r.y0), (r.x1, r.y1), (r.x0, r.y1)),
        )
        for i, r in enumerate(rects)
    )


def _furnished_house(
    house_id: str,
    rng: np.random.Generator,
    wall_h: float,
    rooms: tuple[HouseRoom, ...],
    rects: Sequence[_Rect],
    doors: list[tuple[tuple[float, float], tuple[float, float]]],
    walls: list[Wall],
    tag: int,
    n: int,
) -> House:
    """Furnish every room, clear what blocks a doorway and assemble the :class:`House`."""
    b = _Builder(rng, wall_h)
    for room in rooms:
        _furnish(b, room, rects[room.id], doors, walls)
    objects = _prune_blocking(b, rooms, walls, tag, n)
    return House(
        house_id=house_id,
        rooms=rooms,
        walls=tuple(walls),
        objects=objects,
        skipped_objects=0,
        source="procedural",
    )


def _door_ends(
    a: tuple[float, float], b: tuple[float, float], c: float, width: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """End points of a door of ``width`` centred ``c`` metres from ``a`` along the segment a-b."""
    length = math.dist(a, b)
    ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
    return (
        (a[0] + ux * (c - width / 2), a[1] + uy * (c - width / 2)),
        (a[0] + ux * (c + width / 2), a[1] + uy * (c + width / 2)),
    )


def _door_holes(
    p: tuple[float, float],
    q: tuple[float, float],
    doors: list[tuple[tuple[float, float], tuple[float, float]]],
) -> list[WallHole]:
    """Door holes of the wall p-q: the doors whose end points lie on it, in the order given."""
    length = math.dist(p, q)
    ux, uy = (q[0] - p[0]) / length, (q[1] - p[1]) / length
    holes: list[WallHole] = []
    for d0, d1 in doors:
        s0 = (d0[0] - p[0]) * ux + (d0[1] - p[1]) * uy
        s1 = (d1[0] - p[0]) * ux + (d1[1] - p[1]) * uy
        off = abs((d0[0] - p[0]) * uy - (d0[1] - p[1]) * ux)
        lo, hi = min(s0, s1), max(s0, s1)
        if off < 1e-6 and lo >= -1e-6 and hi <= length + 1e-6:
            holes.append(WallHole(lo, hi, 0.0, _DOOR_H, "door"))
    return holes


def _door_zones(
    rect: _Rect, doors: list[tuple[tuple[float, float], tuple[float, float]]], walls: list[Wall]
) -> list[Box]:
    zones: list[Box] = []
    ends = list(doors)
    for w in walls:
        for h in w.holes:
            if h.kind == "door" and h.bottom_m < 0.1:
                length = w.length_m
                ux = (w.end_xy[0] - w.start_xy[0]) / length
                uy = (w.end_xy[1] - w.start_xy[1]) / length
                ends.append(
                    (
                        (w.start_xy[0] + ux * h.start_m, w.start_xy[1] + uy * h.start_m),
                        (w.start_xy[0] + ux * h.end_m, w.start_xy[1] + uy * h.end_m),
                    )
                )
    for (ax, ay), (bx, by) in ends:
        if abs(ax - bx) < 1e-9:  # vertical door line
            if rect.x0 - 1e-6 <= ax <= rect.x1 + 1e-6:
                zones.append((ax - 1.1, min(ay, by) - 0.25, ax + 1.1, max(ay, by) + 0.25))
        elif rect.y0 - 1e-6 <= ay <= rect.y1 + 1e-6:
            zones.append((min(ax, bx) - 0.25, ay - 1.1, max(ax, bx) + 0.25, ay + 1.1))
    return zones


@cache
def _recipes() -> tuple[
    dict[str, list[tuple[str, str, float, int]]], dict[str, list[tuple[str, float]]]
]:
    """Furnishing recipes and what stands on each support (``sim/data/procedural_recipes.json``).

    Recipes: room type -> (object type, placement, probability, max count), placement one of
    wall | free | hang | corner; on top: support type -> (object type, probability).
    """
    raw = _data()
    recipes = {
        room: [(str(t), str(how), float(p), int(n)) for t, how, p, n in rows]
        for room, rows in raw["recipes"].items()
    }
    on_top = {
        support: [(str(t), float(p)) for t, p in rows] for support, rows in raw["on_top"].items()
    }
    return recipes, on_top


def _furnish(
    b: _Builder,
    room: HouseRoom,
    rect: _Rect,
    doors: list[tuple[tuple[float, float], tuple[float, float]]],
    walls: list[Wall],
) -> None:
    rng = b.rng
    zones = _door_zones(rect, doors, walls)
    own_walls = [w for w in walls if w.room_id == room.id]
    budget = 0.38 * rect.area
    used = 0.0
    for object_type, how, prob, max_count in _recipes()[0].get(room.room_type, []):
        count = 0
        for _ in range(max_count):
            if rng.random() >= prob:
                break
            sx, sy, _ = OBJECT_SIZES[object_type]
            if how != "hang" and used + sx * sy > budget:
                break
            obj = None
            for _attempt in range(25):
                obj = _try_place(b, room, rect, object_type, how, zones, own_walls)
                if obj is not None:
                    break
            if obj is None:
                break
            count += 1
            if how != "hang":
                used += sx * sy
            _add_children(b, obj)
            if object_type == "DiningTable":
                _chairs_around(b, obj, rect, zones)
            if object_type == "Desk":
                _chairs_around(b, obj, rect, zones, sides=((1, 0),))
        del count


def _inside(box: Box, rect: _Rect, margin: float = 0.02) -> bool:
    return (
        box[0] >= rect.x0 + margin
        and box[1] >= rect.y0 + margin
        and box[2] <= rect.x1 - margin
        and box[3] <= rect.y1 - margin
    )


def _free(b: _Builder, box: Box, zones: list[Box], skip: int = -1) -> bool:
    if any(_overlap(box, z) for z in zones):
        return False
    return not any(p.obj.instance_id != skip and _overlap(box, p.box, 0.05) for p in b.placed)


def _try_place(
    b: _Builder,
    room: HouseRoom,
    rect: _Rect,
    object_type: str,
    how: str,
    zones: list[Box],
    own_walls: list[Wall],
) -> SimObject | None:
    rng = b.rng
    sx, sy, sz = OBJECT_SIZES[object_type]
    if how == "free":
        yaw = float(rng.integers(4)) * math.pi / 2
        box0 = _aabb(0, 0, yaw, sx, sy)
        m = 0.75
        lo_x, hi_x = rect.x0 + m - box0[0], rect.x1 - m - box0[2]
        lo_y, hi_y = rect.y0 + m - box0[1], rect.y1 - m - box0[3]
        if lo_x > hi_x or lo_y > hi_y:
            return None
        cx, cy = float(rng.uniform(lo_x, hi_x)), float(rng.uniform(lo_y, hi_y))
        box = _aabb(cx, cy, yaw, sx, sy)
        if not _free(b, box, zones):
            return None
        obj = b.make(object_type, room.id, (cx, cy, sz / 2), yaw)
        b.placed.append(_Placed(obj, box, True))
        return obj
    # against a wall: choose an edge; inward normal of a rectangle edge
    edges = [
        ((rect.x0, rect.y0), (rect.x1, rect.y0), (0.0, 1.0)),
        ((rect.x1, rect.y0), (rect.x1, rect.y1), (-1.0, 0.0)),
        ((rect.x1, rect.y1), (rect.x0, rect.y1), (0.0, -1.0)),
        ((rect.x0, rect.y1), (rect.x0, rect.y0), (1.0, 0.0)),
    ]
    p, q, nrm = edges[int(rng.integers(4))]
    length = math.dist(p, q)
    ux, uy = (q[0] - p[0]) / length, (q[1] - p[1]) / length
    if length < sy + 0.1:
        return None
    if how == "corner":
        s = sy / 2 + 0.05 if rng.random() < 0.5 else length - sy / 2 - 0.05
    else:
        s = float(rng.uniform(sy / 2 + 0.05, length - sy / 2 - 0.05))
    yaw = math.atan2(nrm[1], nrm[0])
    if how == "hang":
        # on the wall face, clear of holes, centre height by type
        zc = {"Painting": 1.6, "Television": 1.45, "TowelHolder": 1.0}.get(object_type, 1.5)
        cx = p[0] + ux * s + nrm[0] * (sx / 2 + 0.005)
        cy = p[1] + uy * s + nrm[1] * (sx / 2 + 0.005)
        for w in own_walls:
            same = math.dist(w.start_xy, p) < 1e-6 and math.dist(w.end_xy, q) < 1e-6
            if same and any(
                h.start_m - 0.1 < s + sy / 2 and s - sy / 2 < h.end_m + 0.1 for h in w.holes
            ):
                return None
        box = _aabb(cx, cy, yaw, sx, sy)
        if any(_overlap(box, hb, 0.1) for _, hb in b.hung):
            return None
        if zc - sz / 2 < 1.2 and not _free(b, box, []):
            return None
        obj = b.make(object_type, room.id, (cx, cy, zc), yaw)
        b.hung.append((obj.instance_id, box))
        if zc - sz / 2 < 1.2:
            b.placed.append(_Placed(obj, box, False))
        else:
            b.children.append(obj)
        return obj
    cx = p[0] + ux * s + nrm[0] * (sx / 2 + 0.03)
    cy = p[1] + uy * s + nrm[1] * (sx / 2 + 0.03)
    box = _aabb(cx, cy, yaw, sx, sy)
    # keep 0.6 m of floor in front of wall furniture
    reach = _aabb(cx + nrm[0] * 0.3, cy + nrm[1] * 0.3, yaw, sx + 0.6, sy)
    if not _inside(reach, rect) or not _free(b, box, zones):
        return None
    obj = b.make(object_type, room.id, (cx, cy, sz / 2), yaw)
    b.placed.append(_Placed(obj, box, object_type not in ("Bed", "Toilet", "Sofa", "Fridge")))
    return obj


def _chairs_around(
    b: _Builder,
    table: SimObject,
    rect: _Rect,
    zones: list[Box],
    sides: tuple[tuple[int, int], ...] = ((1, 0), (-1, 0), (0, 1), (0, -1)),
) -> None:
    rng = b.rng
    sx, sy, _ = OBJECT_SIZES["Chair"]
    c, s = math.cos(table.yaw_rad), math.sin(table.yaw_rad)
    for ix, iy in sides:
        if len(sides) > 1 and rng.random() < 0.3:
            continue
        dist = (table.size[0] / 2 if ix else table.size[1] / 2) + 0.2
        lx, ly = ix * dist, iy * dist
        cx = table.center[0] + c * lx - s * ly
        cy = table.center[1] + s * lx + c * ly
        # face the table, with some jitter
        yaw = math.atan2(table.center[1] - cy, table.center[0] - cx) + float(rng.normal(0, 0.25))
        box = _aabb(cx, cy, yaw, sx, sy)
        if not _inside(box, rect) or not _free(b, box, zones, skip=table.instance_id):
            continue
        obj = b.make("Chair", table.room_id or 0, (cx, cy, OBJECT_SIZES["Chair"][2] / 2), yaw)
        b.placed.append(_Placed(obj, box, True))


def _add_children(b: _Builder, parent: SimObject) -> None:
    rng = b.rng
    options = _recipes()[1].get(parent.object_type, [])
    if not options:
        return
    z0 = parent.z_range_m[0]
    if parent.object_type == "ShelvingUnit":
        levels = shelf_board_tops(z0, parent.size[2])[:-1]
    else:
        levels = [support_height(parent)]
    c, s = math.cos(parent.yaw_rad), math.sin(parent.yaw_rad)
    taken: list[Box] = []
    for object_type, prob in options:
        if rng.random() >= prob:
            continue
        sx, sy, sz = OBJECT_SIZES[object_type]
        level = levels[int(rng.integers(len(levels)))]
        if object_type == "Television" and parent.object_type == "TVStand":
            lx, ly = -0.05, 0.0
        else:
            span_x = max(0.0, parent.size[0] / 2 - sx / 2 - 0.04)
            span_y = max(0.0, parent.size[1] / 2 - sy / 2 - 0.04)
            lx, ly = float(rng.uniform(-span_x, span_x)), float(rng.uniform(-span_y, span_y))
        cx = parent.center[0] + c * lx - s * ly
        cy = parent.center[1] + s * lx + c * ly
        box = (lx - sx / 2, ly - sy / 2, lx + sx / 2, ly + sy / 2, level)
        if any(t[4] == level and _overlap(box, t) for t in taken):
            continue
        taken.append(box)
        yaw = parent.yaw_rad + (0.0 if object_type == "Television" else float(rng.normal(0, 0.3)))
        child = b.make(
            object_type, parent.room_id or 0, (cx, cy, level + sz / 2), yaw, parent.instance_id
        )
        b.children.append(child)


def _prune_blocking(
    b: _Builder, rooms: tuple[HouseRoom, ...], walls: list[Wall], tag: int, n: int
) -> tuple[SimObject, ...]:
    """Drop removable floor furniture (newest first) until every room is reachable."""
    from scipy import ndimage

    from strive.sim.world import ground_truth_map

    def assemble(placed: list[_Placed]) -> tuple[SimObject, ...]:
        alive = {p.obj.instance_id for p in placed}
        objs = [p.obj for p in placed] + [
            c for c in b.children if c.parent_id is None or c.parent_id in alive
        ]
        # children of dropped parents go too; hung objects have no parent
        objs = [o for o in objs if o.parent_id is None or o.parent_id in alive]
        return tuple(sorted(objs, key=lambda o: o.instance_id))

    placed = list(b.placed)
    for _ in range(40):
        house = House(f"procedural-{n}-{tag:09d}", rooms, tuple(walls), assemble(placed))
        gt = ground_truth_map(house, resolution_m=0.1, agent_radius_m=0.2)
        labels, count = ndimage.label(gt.traversable, structure=np.ones((3, 3)))
        if count == 0:
            break
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        main = int(np.argmax(sizes))
        bad = []
        for room in rooms:
            cells = gt.traversable & (gt.room_ids == room.id + 1)
            if cells.sum() == 0 or (labels[cells] == main).mean() < 0.9:
                bad.append(room.id)
        if not bad:
            break
        candidates = [i for i, p in enumerate(placed) if p.removable and p.obj.room_id in bad]
        if not candidates:
            candidates = [i for i, p in enumerate(placed) if p.obj.room_id in bad]
        if not candidates:
            candidates = [i for i, p in enumerate(placed) if p.removable]
        if not candidates:
            break
        placed.pop(candidates[-1])
    return assemble(placed)


BuildingKind = Literal["home", "office"]
BUILDING_KINDS: tuple[BuildingKind, ...] = get_args(BuildingKind)


def _widths(total: float, n: int, rng: np.random.Generator) -> list[float]:
    """``n`` widths of at least 2.6 m summing to ``total`` (rounded to cm)."""
    w = rng.uniform(0.8, 1.2, n)
    w = 2.6 + (total - 2.6 * n) * w / w.sum()
    out = [round(float(x), 2) for x in w[:-1]]
    return [*out, round(total - sum(out), 2)]


def _building_types(kind: BuildingKind, n: int, rng: np.random.Generator) -> list[str]:
    """Room types of the ``n`` non-corridor rooms of a building (shuffled)."""
    if kind == "office":
        fixed = ["Kitchen", "LivingRoom"] + ["Bathroom"] * max(1, n // 6)
        fixed += ["MeetingRoom"] * max(1, n // 5)
        rest = ["Office"] * max(0, n - len(fixed))
    else:
        fixed = ["LivingRoom", "Kitchen"] + ["Bathroom"] * max(1, n // 4)
        fixed += ["Office"] * (1 if n >= 9 else 0) + ["LivingRoom"] * (1 if n >= 14 else 0)
        rest = ["Bedroom"] * max(0, n - len(fixed))
    types = (fixed + rest)[:n]
    order = rng.permutation(n)
    return [types[i] for i in order]


def generate_building(
    *, n_rooms: int = 12, kind: BuildingKind = "home", rng: np.random.Generator
) -> House:
    """A large home or office of ``n_rooms`` rooms (8–25) along corridors in several wings.

    Parameters
    ----------
    n_rooms : int
        Rooms other than corridors, 8 to 25.
    kind : {"home", "office"}
        Which room types and furniture.
    rng : numpy.random.Generator
        The only source of randomness.

    Returns
    -------
    House
        ``source == "procedural"``; ``house_id`` is ``"procedural-<kind>-<n>-<tag>"``. Its rooms
        are the ``n_rooms`` rooms plus one corridor per wing and the spine.

    Examples
    --------
    >>> b = generate_building(n_rooms=12, kind="office", rng=np.random.default_rng(0))
    >>> sum(r.room_type != "Corridor" for r in b.rooms)
    12
    >>> "Office" in {r.room_type for r in b.rooms}
    True
    """
    n = check_int(n_rooms, "n_rooms", minimum=8)
    if n > 25:
        raise InputError(f"n_rooms must be in [8, 25]; got {n}")
    from strive.core.checks import check_option

    check_option(kind, "kind", BUILDING_KINDS)
    check_instance(rng, "rng", np.random.Generator, what="a numpy.random.Generator")
    tag = int(rng.integers(0, 1_000_000_000))
    wings = 1 if n <= 10 else 2 if n <= 17 else 3
    n_south = max(2, round(n * 0.25))
    per_wing = [
        (n - n_south) // wings + (1 if k < (n - n_south) % wings else 0) for k in range(wings)
    ]
    cw = round(float(rng.uniform(1.4, 1.8)), 2)  # corridor width
    rects: list[_Rect] = []
    types_of: list[str] = []
    corridor_of: list[int] = []  # index of the corridor each room opens onto
    # wings: corridor plus rooms on both sides
    depth_s = round(float(rng.uniform(3.5, 4.5)), 2)
    x = 0.0
    wing_rects = []
    for k in range(wings):
        left = per_wing[k] // 2
        right = per_wing[k] - left
        dl = round(float(rng.uniform(3.2, 4.4)), 2)
        dr = round(float(rng.uniform(3.2, 4.4)), 2)
        length = round(max(left, right) * float(rng.uniform(3.0, 3.8)), 2)
        y0 = depth_s + cw
        wing_rects.append((x, dl, dr, length, left, right, y0))
        x = round(x + dl + cw + dr, 2)
    total_w = x
    spine = _Rect(0.0, depth_s, total_w, depth_s + cw)
    rects.append(spine)
    types_of.append("Corridor")
    corridor_of.append(-1)
    for xs, w in zip(
        np.cumsum([0.0, *_widths(total_w, n_south, rng)])[:-1],
        _widths(total_w, n_south, rng),
        strict=True,
    ):
        rects.append(_Rect(round(float(xs), 2), 0.0, round(float(xs) + w, 2), depth_s))
        types_of.append("")
        corridor_of.append(0)
    # make the south rooms tile exactly
    south = rects[1:]
    for i in range(len(south) - 1):
        south[i].x1 = south[i + 1].x0
    south[-1].x1 = total_w
    for xk, dl, dr, length, left, right, y0 in wing_rects:
        c_idx = len(rects)
        rects.append(_Rect(xk + dl, y0, round(xk + dl + cw, 2), round(y0 + length, 2)))
        types_of.append("Corridor")
        corridor_of.append(0)
        for count, x0, x1 in ((left, xk, xk + dl), (right, xk + dl + cw, xk + dl + cw + dr)):
            if count == 0:
                continue
            ys = np.cumsum([0.0, *_widths(length, count, rng)])
            for a, b_ in itertools.pairwise(ys):
                rects.append(_Rect(round(x0, 2), round(y0 + a, 2), round(x1, 2), round(y0 + b_, 2)))
                types_of.append("")
                corridor_of.append(c_idx)
    room_types = iter(_building_types(kind, n, rng))
    types_of = [t if t == "Corridor" else next(room_types) for t in types_of]
    m = len(rects)
    rooms = _rect_rooms(rects, types_of)
    # doors: each room to its corridor, corridors to the spine (wide), some extra neighbours
    door_pairs: dict[tuple[int, int], float] = {}
    for i in range(m):
        j = corridor_of[i]
        if j >= 0:
            door_pairs[(min(i, j), max(i, j))] = cw - 0.2 if types_of[i] == "Corridor" else _DOOR_W
    for i in range(m):
        for j in range(i + 1, m):
            if (i, j) in door_pairs or "Corridor" in (types_of[i], types_of[j]):
                continue
            if "Bathroom" in (types_of[i], types_of[j]):
                continue
            seg = _shared(rects[i], rects[j])
            if seg is not None and math.dist(*seg) >= _DOOR_W + 0.6 and rng.random() < 0.15:
                door_pairs[(i, j)] = _DOOR_W
    doors: list[tuple[tuple[float, float], tuple[float, float]]] = []
    for (i, j), width in sorted(door_pairs.items()):
        seg = _shared(rects[i], rects[j])
        if seg is None:
            continue
        (ax, ay), (bx, by) = seg
        length = math.dist((ax, ay), (bx, by))
        width = min(width, length - 0.2)
        if width < 0.8:
            continue
        lo, hi = 0.1 + width / 2, length - 0.1 - width / 2
        c = float(rng.uniform(lo, hi)) if hi > lo else length / 2
        doors.append(_door_ends((ax, ay), (bx, by), c, width))
    wall_h = round(float(rng.uniform(2.6, 3.0)), 2)
    walls: list[Wall] = []
    front_done = False
    for room in rooms:
        corners = room.polygon
        for e in range(4):
            p, q = corners[e], corners[(e + 1) % 4]
            length = math.dist(p, q)
            holes = _door_holes(p, q, doors)
            outside = abs(p[1]) < 1e-9 and abs(q[1]) < 1e-9  # the south facade
            if outside and length >= 2.0 and not holes:
                c = length / 2
                if room.room_type == "LivingRoom" and not front_done:
                    holes.append(WallHole(c - 0.5, c + 0.5, 0.0, _DOOR_H, "door"))
                    front_done = True
                elif rng.random() < 0.6:
                    holes.append(WallHole(c - 0.5, c + 0.5, 0.9, 2.0, "window"))
            walls.append(Wall(p, q, wall_h, holes=tuple(holes), room_id=room.id))
    return _furnished_house(
        f"procedural-{kind}-{n}-{tag:09d}", rng, wall_h, rooms, rects, doors, walls, tag, m
    )
