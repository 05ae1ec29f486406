"""ObjectNav episodes on simulator houses, stored in the shape of habitat-lab ObjectNav episodes.

For each HM3D category (:data:`strive.sim.labels.HM3D_CATEGORIES`) present in a house, the goal
region is the set of traversable cells whose centre lies within ``success_distance_m`` (2-D
Euclidean distance to the footprint rectangle) of any instance and in the instance's room (so
that a cell on the far side of a wall does not count; when no such cell exists the room
condition is dropped); the start is a traversable cell
from which the goal region is reachable and at least ``min_start_distance_m`` away (geodesic);
``info.geodesic_distance`` is the geodesic distance on the simulator's ground-truth grid
(:func:`strive.sim.world.geodesic_distance_field`).

Difficulty (DESIGN.md §9). Rooms are connected where the traversable grid crosses from one
room to another (a door or an open connection; :func:`room_graph`). ``info.start_room_hops``
counts such connections from the start room to the room of the *nearest* goal instance
(geodesically). An episode is **hard** when the house has at least 4 rooms and
``start_room_hops >= 2`` or ``geodesic_distance >= 8 m`` (:func:`is_hard`); with
``difficulty="hard"`` :func:`generate_episodes` draws starts only among hard cells.

Frames. habitat-lab is y-up with the agent looking along −z. DESIGN.md §3: world
``x = −z_h, y = −x_h, z = y_h``, so ``start_position = (−y, z, −x)`` and a world heading ``ψ`` is
the rotation by ``ψ`` about habitat +y, ``start_rotation = (0, sin ψ/2, 0, cos ψ/2)`` as
``[x, y, z, w]``.

>>> world_to_habitat_position((1.0, 2.0, 0.0))
(-2.0, 0.0, -1.0)
>>> habitat_to_world_position((-2.0, 0.0, -1.0))
(1.0, 2.0, 0.0)
>>> round(habitat_rotation_to_yaw(yaw_to_habitat_rotation(0.7)), 6)
0.7
"""

from __future__ import annotations

import gzip
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from strive.core.checks import check_array, check_instance, check_int, check_option, check_positive
from strive.core.defaults import SUCCESS_DISTANCE_M
from strive.core.errors import FileFormatError, InputError, InputTypeError
from strive.geometry.grid import cell_to_world
from strive.sim.house import House, SimObject
from strive.sim.labels import HM3D_CATEGORIES
from strive.sim.world import (
    GroundTruthMap,
    geodesic_distance_field,
    ground_truth_map,
    nearest_traversable_cell,
)

__all__ = [
    "DIFFICULTIES",
    "HARD_MIN_GEODESIC_M",
    "HARD_MIN_HOPS",
    "HARD_MIN_ROOMS",
    "Difficulty",
    "Episode",
    "GoalOracle",
    "generate_episodes",
    "habitat_rotation_to_yaw",
    "habitat_to_world_position",
    "is_hard",
    "load_episodes",
    "room_graph",
    "room_hops",
    "save_episodes",
    "world_to_habitat_position",
    "yaw_to_habitat_rotation",
]


Difficulty = Literal["any", "hard"]
"""Which starts :func:`generate_episodes` may draw: ``"any"``, no condition of its own;
``"hard"``, only the starts of hard episodes (:func:`is_hard`)."""
DIFFICULTIES: tuple[Difficulty, ...] = get_args(Difficulty)

#: A hard episode's house has at least this many rooms ...
HARD_MIN_ROOMS = 4
#: ... and its nearest goal is at least this many room connections away ...
HARD_MIN_HOPS = 2
#: ... or at least this far (geodesic metres).
HARD_MIN_GEODESIC_M = 8.0


def is_hard(*, n_rooms: int, start_room_hops: float, geodesic_distance_m: float) -> bool:
    """DESIGN.md §9: ``rooms >= 4 and (start_room_hops >= 2 or geodesic_distance_m >= 8)``.

    >>> is_hard(n_rooms=5, start_room_hops=2, geodesic_distance_m=3.0)
    True
    >>> is_hard(n_rooms=5, start_room_hops=1, geodesic_distance_m=7.9)
    False
    >>> is_hard(n_rooms=3, start_room_hops=3, geodesic_distance_m=12.0)
    False
    >>> is_hard(n_rooms=5, start_room_hops=float("inf"), geodesic_distance_m=3.0)
    False
    """
    far_rooms = math.isfinite(start_room_hops) and start_room_hops >= HARD_MIN_HOPS
    return n_rooms >= HARD_MIN_ROOMS and (far_rooms or geodesic_distance_m >= HARD_MIN_GEODESIC_M)


def room_graph(gt_map: GroundTruthMap) -> dict[int, set[int]]:
    """Room adjacency: ``room id -> ids of rooms reachable through one door or opening``.

    Two rooms are connected where two 4-neighbouring *traversable* cells carry the two room
    ids, i.e. where the agent can walk from one into the other. Every room of the grid is a
    key (possibly with no neighbours).
    """
    ids = np.asarray(gt_map.room_ids)
    trav = np.asarray(gt_map.traversable)
    lab = np.where(trav, ids, 0)
    out: dict[int, set[int]] = {int(r) - 1: set() for r in np.unique(ids) if r > 0}
    for a, b in ((lab[:, :-1], lab[:, 1:]), (lab[:-1, :], lab[1:, :])):
        m = (a > 0) & (b > 0) & (a != b)
        if not m.any():
            continue
        pairs = np.unique(np.stack([a[m], b[m]], axis=1), axis=0)
        for u, v in pairs:
            out.setdefault(int(u) - 1, set()).add(int(v) - 1)
            out.setdefault(int(v) - 1, set()).add(int(u) - 1)
    return out


def room_hops(graph: dict[int, set[int]], start_room: int) -> dict[int, int]:
    """Breadth-first hop counts from ``start_room`` over :func:`room_graph` (reachable rooms)."""
    hops = {start_room: 0}
    frontier = [start_room]
    while frontier:
        nxt = []
        for r in frontier:
            for q in graph.get(r, ()):
                if q not in hops:
                    hops[q] = hops[r] + 1
                    nxt.append(q)
        frontier = nxt
    return hops


def world_to_habitat_position(xyz: Sequence[float]) -> tuple[float, float, float]:
    """World ``(x, y, z)`` → habitat ``(x_h, y_h, z_h) = (−y, z, −x)``."""
    x, y, z = (float(v) for v in xyz)
    return (-y + 0.0, z + 0.0, -x + 0.0)


def habitat_to_world_position(xyz_h: Sequence[float]) -> tuple[float, float, float]:
    """Habitat ``(x_h, y_h, z_h)`` → world ``(x, y, z) = (−z_h, −x_h, y_h)``."""
    xh, yh, zh = (float(v) for v in xyz_h)
    return (-zh + 0.0, -xh + 0.0, yh + 0.0)


def yaw_to_habitat_rotation(yaw_rad: float) -> tuple[float, float, float, float]:
    """World heading → habitat quaternion ``[x, y, z, w]`` (rotation about habitat +y)."""
    h = 0.5 * float(yaw_rad)
    return (0.0, math.sin(h), 0.0, math.cos(h))


def habitat_rotation_to_yaw(quaternion_xyzw: Sequence[float]) -> float:
    """Habitat quaternion ``[x, y, z, w]`` → world heading of the agent's forward (−z_h) axis."""
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n < 1e-12:
        raise InputError("start_rotation must be a non-zero quaternion [x, y, z, w]")
    x, y, z, w = x / n, y / n, z / n, w / n
    # third column of the rotation matrix, negated: R @ (0, 0, -1)
    fx = -(2 * (x * z + y * w))
    fz = -(1 - 2 * (x * x + y * y))
    # habitat (fx, fz) -> world (x = -z_h, y = -x_h)
    return math.atan2(-fx, -fz)


class Episode(BaseModel):
    """One ObjectNav episode in habitat-lab shape plus strive's fields.

    Attributes
    ----------
    episode_id, scene_id : str
    start_position : [x, y, z]
        Habitat frame (see the module notes).
    start_rotation : [x, y, z, w]
        Habitat quaternion.
    object_category : str
        An HM3D category (``"bed"``, ``"chair"``, ``"plant"``, ``"sofa"``, ``"toilet"``,
        ``"tv_monitor"``).
    info : dict
        ``{"geodesic_distance": metres, "start_room_hops": room connections}`` (the hops to
        the room of the nearest goal instance; ``inf`` when the start is in no room).
    house_index : int or None
        Index of the house in its source file or folder.
    goal_instance_ids : list of int
        ``SimObject.instance_id`` of every instance of the category.
    success_distance_m : float
        The success radius used for the goal region (default
        :data:`strive.core.defaults.SUCCESS_DISTANCE_M`).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    episode_id: str
    scene_id: str
    start_position: tuple[float, float, float]
    start_rotation: tuple[float, float, float, float]
    object_category: str
    info: dict[str, float]
    house_index: int | None = None
    goal_instance_ids: tuple[int, ...] = ()
    success_distance_m: float = Field(default=SUCCESS_DISTANCE_M, gt=0)

    @property
    def start_xy_yaw(self) -> tuple[float, float, float]:
        """Start ``(x, y, yaw_rad)`` in the world frame of DESIGN.md §3."""
        x, y, _ = habitat_to_world_position(self.start_position)
        return (x, y, habitat_rotation_to_yaw(self.start_rotation))

    @property
    def geodesic_distance_m(self) -> float:
        """``info["geodesic_distance"]``."""
        return float(self.info["geodesic_distance"])


def _box_distance(points: NDArray[np.float64], obj: SimObject) -> NDArray[np.float64]:
    """Euclidean distance from ``(N, 2)`` points to the footprint rectangle of ``obj``."""
    c, s = math.cos(obj.yaw_rad), math.sin(obj.yaw_rad)
    rel = points - np.asarray(obj.center[:2])
    lx = rel[:, 0] * c + rel[:, 1] * s
    ly = -rel[:, 0] * s + rel[:, 1] * c
    dx = np.maximum(np.abs(lx) - obj.size[0] / 2, 0.0)
    dy = np.maximum(np.abs(ly) - obj.size[1] / 2, 0.0)
    out: NDArray[np.float64] = np.hypot(dx, dy)
    return out


class GoalOracle:
    """Geodesic distance to the goal region of one category (ground truth, for metrics).

    Parameters
    ----------
    house : House
    gt_map : GroundTruthMap
        The ground-truth map of ``house``.
    category : str
        An HM3D category.
    success_distance_m : float
        Radius around each instance footprint (2-D Euclidean; default
        :data:`strive.core.defaults.SUCCESS_DISTANCE_M`).
    snap_distance_m : float
        A query point off the traversable grid is moved to the nearest traversable cell within
        this distance (else it is unreachable).
    """

    def __init__(
        self,
        house: House,
        gt_map: GroundTruthMap,
        *,
        category: str,
        success_distance_m: float = SUCCESS_DISTANCE_M,
        snap_distance_m: float = 0.5,
    ) -> None:
        check_instance(gt_map, "gt_map", GroundTruthMap)
        self.category = check_option(category, "category", tuple(HM3D_CATEGORIES))
        self.success_distance_m = check_positive(success_distance_m, "success_distance_m")
        self.snap_distance_m = check_positive(snap_distance_m, "snap_distance_m", allow_zero=True)
        self.house = house
        self.gt_map = gt_map
        self.instances: tuple[SimObject, ...] = house.objects_of_type(*HM3D_CATEGORIES[category])
        region = np.zeros(gt_map.spec.shape, dtype=bool)
        cells = np.argwhere(gt_map.traversable)
        if self.instances and len(cells):
            pts = cell_to_world(cells, gt_map.spec)
            rooms = gt_map.room_ids[cells[:, 0], cells[:, 1]]
            near = np.zeros(len(cells), dtype=bool)
            for o in self.instances:
                close = _box_distance(pts, o) <= self.success_distance_m
                if o.room_id is not None and np.any(close & (rooms == o.room_id + 1)):
                    close &= rooms == o.room_id + 1  # not through the wall from the next room
                near |= close
            region[cells[near, 0], cells[near, 1]] = True
        region.flags.writeable = False
        self.region: NDArray[np.bool_] = region
        field = geodesic_distance_field(gt_map, region)
        field.flags.writeable = False
        self.distance_field: NDArray[np.float64] = field

    @classmethod
    def for_episode(cls, house: House, gt_map: GroundTruthMap, episode: Episode) -> GoalOracle:
        """The oracle of ``episode``'s category and success distance."""
        return cls(
            house,
            gt_map,
            category=episode.object_category,
            success_distance_m=episode.success_distance_m,
        )

    @property
    def goal_instance_ids(self) -> tuple[int, ...]:
        """Instance ids of the category's objects."""
        return tuple(o.instance_id for o in self.instances)

    def distance_fields_by_room(self) -> dict[int, NDArray[np.float64]]:
        """Geodesic distance field to the goal-region cells of each room.

        Keyed by the room id of the goal cells (``-1`` for cells in no room); the minimum
        over the fields is :attr:`distance_field`.
        """
        cells = np.argwhere(self.region)
        rooms = np.asarray(self.gt_map.room_ids)[cells[:, 0], cells[:, 1]] - 1
        out: dict[int, NDArray[np.float64]] = {}
        for room in sorted({int(r) for r in rooms}):
            sel = cells[rooms == room]
            out[room] = geodesic_distance_field(self.gt_map, sel, sources_are_cells=True)
        return out

    def distance_to_goal_m(self, xy: ArrayLike) -> float:
        """Geodesic distance in metres from world ``xy`` to the goal region (0 inside, inf if
        unreachable)."""
        cell = nearest_traversable_cell(
            self.gt_map,
            check_array(xy, "xy", shape=(2,), dtype=np.float64, finite=True),
            max_distance_m=self.snap_distance_m,
        )
        if cell is None:
            return math.inf
        return float(self.distance_field[cell])

    def in_goal_region(self, xy: ArrayLike) -> bool:
        """Whether world ``xy`` lies in the goal region."""
        return self.distance_to_goal_m(xy) == 0.0


def generate_episodes(
    house: House,
    *,
    rng: np.random.Generator,
    per_category: int = 1,
    gt_map: GroundTruthMap | None = None,
    success_distance_m: float = SUCCESS_DISTANCE_M,
    min_start_distance_m: float = 1.0,
    house_index: int | None = None,
    scene_id: str | None = None,
    categories: Sequence[str] | None = None,
    difficulty: Difficulty = "any",
) -> list[Episode]:
    """ObjectNav episodes for the HM3D categories present in ``house``.

    Parameters
    ----------
    house : House
    rng : numpy.random.Generator
        Draws start cells and headings.
    per_category : int
        Episodes per category (fewer when there are fewer start cells).
    gt_map : GroundTruthMap, optional
        Precomputed ground-truth map (default: :func:`ground_truth_map` of ``house``).
    success_distance_m : float
        Goal-region radius (default :data:`strive.core.defaults.SUCCESS_DISTANCE_M`).
    min_start_distance_m : float
        Smallest geodesic start distance.
    house_index : int, optional
        Stored in each episode.
    scene_id : str, optional
        Defaults to ``house.house_id``.
    categories : sequence of str, optional
        Restrict to these categories (default: all HM3D categories, in their fixed order).
    difficulty : {"any", "hard"}
        ``"hard"`` draws starts only where :func:`is_hard` holds (none in houses with fewer
        than 4 rooms).

    Returns
    -------
    list of Episode
        Every episode's start reaches its goal region; categories absent or unreachable (or
        with no hard start) are skipped.
    """
    check_instance(rng, "rng", np.random.Generator, what="a numpy.random.Generator")
    k = check_int(per_category, "per_category", minimum=1)
    min_d = check_positive(min_start_distance_m, "min_start_distance_m", allow_zero=True)
    gt = gt_map if gt_map is not None else ground_truth_map(house)
    check_option(difficulty, "difficulty", DIFFICULTIES)
    cats = list(HM3D_CATEGORIES) if categories is None else list(categories)
    for c in cats:
        check_option(c, "categories", tuple(HM3D_CATEGORIES))
    episodes: list[Episode] = []
    n_rooms = len(house.rooms)
    if difficulty == "hard" and n_rooms < HARD_MIN_ROOMS:
        return episodes
    graph = room_graph(gt)
    for cat in cats:
        if not house.objects_of_type(*HM3D_CATEGORIES[cat]):
            continue
        oracle = GoalOracle(house, gt, category=cat, success_distance_m=success_distance_m)
        field = oracle.distance_field
        ok = np.isfinite(field) & (field >= max(min_d, 1e-9)) & gt.traversable
        hops_grid = _hops_grid(oracle, gt, graph)
        if difficulty == "hard":  # unknown hops (inf) never make an episode hard
            far_rooms = np.isfinite(hops_grid) & (hops_grid >= HARD_MIN_HOPS)
            ok &= far_rooms | (field >= HARD_MIN_GEODESIC_M)
        cells = np.argwhere(ok)
        if len(cells) == 0:
            continue
        pick = rng.choice(len(cells), size=min(k, len(cells)), replace=False)
        for i, j in enumerate(np.sort(pick)):
            cell = cells[j]
            x, y = (float(v) for v in cell_to_world(cell, gt.spec))
            yaw = float(rng.uniform(-math.pi, math.pi))
            episodes.append(
                Episode(
                    episode_id=f"{house.house_id}:{cat}:{i}",
                    scene_id=scene_id if scene_id is not None else house.house_id,
                    start_position=world_to_habitat_position((x, y, 0.0)),
                    start_rotation=yaw_to_habitat_rotation(yaw),
                    object_category=cat,
                    info={
                        "geodesic_distance": float(field[cell[0], cell[1]]),
                        "start_room_hops": float(hops_grid[cell[0], cell[1]]),
                    },
                    house_index=house_index,
                    goal_instance_ids=oracle.goal_instance_ids,
                    success_distance_m=oracle.success_distance_m,
                )
            )
    return episodes


def _hops_grid(
    oracle: GoalOracle, gt: GroundTruthMap, graph: dict[int, set[int]]
) -> NDArray[np.float64]:
    """Per cell: room hops from the cell's room to the room of the nearest goal instance."""
    fields = oracle.distance_fields_by_room()
    shape = gt.spec.shape
    if not fields:
        return np.full(shape, np.inf)
    goal_rooms = list(fields)
    nearest = np.argmin(np.stack([fields[r] for r in goal_rooms]), axis=0)
    start_rooms = np.asarray(gt.room_ids) - 1
    # hop table: start room x goal room
    rooms = sorted(graph)
    table = np.full((max(rooms, default=-1) + 2, len(goal_rooms)), np.inf)
    for r in rooms:
        h = room_hops(graph, r)
        for k, g in enumerate(goal_rooms):
            if g in h:
                table[r, k] = h[g]
    out: NDArray[np.float64] = np.where(
        start_rooms >= 0, table[np.clip(start_rooms, 0, None), nearest], np.inf
    )
    return out


def save_episodes(path: str | Path, episodes: Sequence[Episode]) -> None:
    """Write ``{"episodes": [...]}`` JSON (gzip when ``path`` ends in ``.gz``), atomically."""
    from strive.core.graph import atomic_write_text

    items = []
    for i, ep in enumerate(episodes):
        if not isinstance(ep, Episode):
            raise InputTypeError(f"episodes[{i}] must be an Episode; got {type(ep).__name__}")
        items.append(ep.model_dump(mode="json"))
    text = json.dumps({"episodes": items}, indent=None if str(path).endswith(".gz") else 1)
    p = Path(path)
    if p.name.endswith(".gz"):
        import os
        import tempfile

        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
        try:
            with os.fdopen(fd, "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", mtime=0) as gz:
                gz.write(text.encode("utf-8"))
            os.replace(tmp, p)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    else:
        atomic_write_text(p, text + "\n")


def load_episodes(path: str | Path) -> list[Episode]:
    """Read episodes written by :func:`save_episodes` (or habitat-style ``{"episodes": [...]}``
    with our fields)."""
    p = Path(path)
    try:
        if p.name.endswith(".gz"):
            with gzip.open(p, "rt", encoding="utf-8") as fh:
                data: Any = json.load(fh)
        else:
            data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot read episodes ({exc})") from exc
    except (json.JSONDecodeError, UnicodeDecodeError, EOFError, gzip.BadGzipFile) as exc:
        raise FileFormatError(f"{p}: not valid episode JSON ({exc})") from exc
    if not isinstance(data, dict) or not isinstance(data.get("episodes"), list):
        raise FileFormatError(f'{p}: expected an object {{"episodes": [...]}}')
    out = []
    for i, item in enumerate(data["episodes"]):
        try:
            out.append(Episode.model_validate(item))
        except ValidationError as exc:
            first = exc.errors()[0]
            loc = ".".join(str(v) for v in first["loc"])
            raise FileFormatError(f"{p}: episodes[{i}].{loc}: {first['msg']}") from exc
    return out
