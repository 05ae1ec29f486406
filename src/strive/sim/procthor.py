"""Load ProcTHOR houses (JSON Lines, one house per line) into :class:`~strive.sim.house.House`.

Frame conversion (DESIGN.md §3, ``data/procthor/FORMAT.md``): Unity ``(u.x, u.y, u.z)`` with y up
maps to world ``(x, y, z) = (u.x, u.z, u.y)``; a Unity yaw ``θ`` (degrees, clockwise from +z seen
from above, asset front = local +z) becomes the world heading ``radians(90 − θ)``. Asset bounding
boxes ``(bx, by, bz)`` become object sizes ``(bz, bx, by)`` (front, left, up).

Walls marked ``"empty": true`` are open boundaries between rooms (open-plan kitchens) and are
left out. Walls come once per side in ProcTHOR (room A's, room B's, and ``exterior`` faces); segments with
the same end points are merged into one :class:`~strive.sim.house.Wall` that carries every door
and window hole of either side. Objects whose asset size is unknown (Objaverse assets) are
skipped and counted in ``House.skipped_objects``; their children are kept (their positions are
in world coordinates).

Houses are numbered by line; for a folder, files are read in sorted name order and the numbering
runs on across them. ``house_id`` is ``"<file name>#<line index in the file>"``. A ``.json`` (or
``.json.gz``) file given by name holds one house object or a JSON array of them, numbered in
array order; folders are searched for JSON Lines files only (a folder also holds
``asset-database.json`` and often other JSON). :func:`house_texts` yields each house's JSON
text in one form for both: the line of a JSON Lines file, ``json.dumps`` of a ``.json`` file's
house (the same text for ProcTHOR's own lines), so :func:`strive.core.split.house_key` names a
house the same way in either.
"""

from __future__ import annotations

import gzip
import json
import logging
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

from strive.core.errors import FileFormatError, HouseFormatError, InputError
from strive.sim.house import House, HouseRoom, SimObject, Wall, WallHole
from strive.sim.labels import label_for_type

__all__ = [
    "AssetTable",
    "count_procthor_houses",
    "house_from_procthor",
    "house_texts",
    "iter_procthor_houses",
    "load_asset_database",
    "load_procthor_houses",
    "procthor_files",
]

logger = logging.getLogger(__name__)

#: assetId -> (objectType, (bx, by, bz) Unity bounding box in metres).
AssetTable = Mapping[str, tuple[str, tuple[float, float, float]]]

_ROOM_NUMBER = re.compile(r"-?\d+")


#: House file endings: JSON Lines (also found in folders) and JSON (only when named).
JSONL_SUFFIXES = (".jsonl", ".jsonl.gz")
JSON_SUFFIXES = (".json", ".json.gz")


def procthor_files(path: str | Path) -> list[Path]:
    """The house files at ``path``: the file itself, or the ``.jsonl`` / ``.jsonl.gz`` files of
    a folder searched recursively."""
    p = Path(path)
    if p.is_file():
        return [p]
    if p.is_dir():
        files = sorted(f for f in p.rglob("*") if f.is_file() and f.name.endswith(JSONL_SUFFIXES))
        if not files:
            raise FileFormatError(f"{p}: folder holds no .jsonl or .jsonl.gz house files")
        return files
    raise FileFormatError(f"{p}: no such file or folder")


def _open(path: Path) -> TextIO:
    if path.name.endswith(".gz"):
        return gzip.open(path, "rt", encoding="utf-8")
    return path.open("r", encoding="utf-8")


def _default_asset_database(files: Sequence[Path], path: Path) -> Path:
    base = path if path.is_dir() else path.parent
    for cand in (base / "asset-database.json", base.parent / "asset-database.json"):
        if cand.is_file():
            return cand
    raise FileFormatError(
        f"{path}: no asset-database.json next to the house file or in its parent folder; "
        "pass asset_database="
    )


def load_asset_database(path: str | Path) -> dict[str, tuple[str, tuple[float, float, float]]]:
    """Read ``asset-database.json`` into ``{assetId: (objectType, (bx, by, bz))}``."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot read asset database ({exc})") from exc
    except json.JSONDecodeError as exc:
        raise FileFormatError(f"{p}: not valid JSON ({exc})") from exc
    if not isinstance(data, dict):
        raise FileFormatError(f"{p}: asset database must be a JSON object of type -> assets")
    out: dict[str, tuple[str, tuple[float, float, float]]] = {}
    for object_type, assets in data.items():
        for i, asset in enumerate(assets):
            try:
                bb = asset["boundingBox"]
                out[str(asset["assetId"])] = (
                    str(asset.get("objectType", object_type)),
                    (float(bb["x"]), float(bb["y"]), float(bb["z"])),
                )
            except (KeyError, TypeError, ValueError) as exc:
                raise FileFormatError(
                    f"{p}: {object_type}[{i}] lacks assetId or boundingBox x/y/z ({exc!r})"
                ) from exc
    return out


def _json_houses(f: Path) -> list[dict[str, Any]]:
    """The house objects of a ``.json`` / ``.json.gz`` file (one object or a list)."""
    try:
        with _open(f) as fh:
            data = json.load(fh)
    except OSError as exc:
        raise FileFormatError(f"{f}: cannot read houses ({exc})") from exc
    except json.JSONDecodeError as exc:
        raise HouseFormatError(f"{f}: not valid JSON ({exc})") from exc
    houses = data if isinstance(data, list) else [data]
    for i, house in enumerate(houses):
        if not isinstance(house, dict):
            raise HouseFormatError(
                f"house {f.name}#{i}: a .json house file holds a house object or a list of "
                f"them; got {type(house).__name__}"
            )
    return houses


def house_texts(path: str | Path) -> Iterator[str]:
    """The JSON text of every house of one house file, in order (module notes).

    Raises
    ------
    HouseFormatError
        A ``.json`` file that is not valid JSON, or not a house object or a list of them.
    FileFormatError
        The file cannot be read.
    """
    f = Path(path)
    if f.name.endswith(JSON_SUFFIXES):
        for house in _json_houses(f):
            yield json.dumps(house)
        return
    try:
        with _open(f) as fh:
            for line in fh:
                text = line.strip()
                if text:
                    yield text
    except OSError as exc:
        raise FileFormatError(f"{f}: cannot read houses ({exc})") from exc


def count_procthor_houses(path: str | Path) -> int:
    """Number of houses (non-empty lines, or the houses of a ``.json`` file) at ``path``."""
    n = 0
    for f in procthor_files(path):
        if f.name.endswith(JSON_SUFFIXES):
            n += len(_json_houses(f))
        else:
            with _open(f) as fh:
                n += sum(1 for line in fh if line.strip())
    return n


def iter_procthor_houses(
    path: str | Path,
    *,
    indices: Sequence[int] | None = None,
    asset_database: Path | str | None = None,
) -> Iterator[House]:
    """Yield the houses at ``path`` (all, or those at ``indices``, in file order).

    Parameters
    ----------
    path : path
        A ``.jsonl`` / ``.jsonl.gz`` file, a ``.json`` / ``.json.gz`` file of one house or a
        list of them, or a folder of JSON Lines files.
    indices : sequence of int, optional
        House numbers to load (see the module notes on numbering).
    asset_database : path, optional
        ``asset-database.json``; defaults to the one next to the file or in its parent folder.

    Raises
    ------
    HouseFormatError
        On malformed house JSON; the message names the house and the field.
    FileFormatError
        When a file or the asset database cannot be read.
    """
    p = Path(path)
    files = procthor_files(p)
    db_path = Path(asset_database) if asset_database is not None else None
    if db_path is None:
        db_path = _default_asset_database(files, p)
    table = load_asset_database(db_path)
    wanted: set[int] | None = None
    if indices is not None:
        wanted = set()
        for i in indices:
            if isinstance(i, bool) or not isinstance(i, int) or i < 0:
                raise InputError(f"indices must be integers >= 0; got {i!r}")
            wanted.add(int(i))
    index = 0
    last = max(wanted, default=-1) if wanted is not None else None
    for f in files:
        for line_no, text in enumerate(house_texts(f)):
            house_id = f"{f.name}#{line_no}"
            if wanted is None or index in wanted:
                try:
                    raw = json.loads(text)
                except json.JSONDecodeError as exc:
                    raise HouseFormatError(f"house {house_id}: not valid JSON ({exc})") from exc
                yield house_from_procthor(raw, table, house_id=house_id, source=str(f))
            index += 1
            if last is not None and index > last:
                return


def load_procthor_houses(
    path: str | Path,
    *,
    indices: Sequence[int] | None = None,
    asset_database: Path | str | None = None,
) -> list[House]:
    """The houses at ``path`` as a list (see :func:`iter_procthor_houses`)."""
    return list(iter_procthor_houses(path, indices=indices, asset_database=asset_database))


# --------------------------------------------------------------------------------------------
class _Reader:
    """Field access that names the house and the JSON path on failure."""

    def __init__(self, house_id: str) -> None:
        self.house_id = house_id

    def fail(self, where: str, problem: str) -> HouseFormatError:
        return HouseFormatError(f"house {self.house_id}: field {where}: {problem}")

    def get(self, obj: Any, key: str | int, where: str) -> Any:
        try:
            return obj[key]
        except (KeyError, IndexError, TypeError):
            return self._missing(where)

    def _missing(self, where: str) -> Any:
        raise self.fail(where, "missing or of the wrong type")

    def seq(self, obj: Any, key: str, where: str) -> list[Any]:
        v = self.get(obj, key, where)
        if not isinstance(v, list):
            raise self.fail(where, f"must be a list; got {type(v).__name__}")
        return v

    def num(self, obj: Any, key: str, where: str) -> float:
        v = self.get(obj, key, where)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.fail(where, f"must be a finite number; got {v!r}")
        return float(v)

    def vec(self, obj: Any, key: str, where: str) -> tuple[float, float, float]:
        v = self.get(obj, key, where)
        return (
            self.num(v, "x", f"{where}.x"),
            self.num(v, "y", f"{where}.y"),
            self.num(v, "z", f"{where}.z"),
        )


def _room_number(text: Any, reader: _Reader, where: str) -> int:
    m = _ROOM_NUMBER.search(str(text))
    if not isinstance(text, str) or m is None:
        raise reader.fail(where, f"expected 'room|<n>'; got {text!r}")
    return int(m.group())


def _segment_key(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, ...]:
    p, q = sorted([(round(a[0], 3), round(a[1], 3)), (round(b[0], 3), round(b[1], 3))])
    return (*p, *q)


def house_from_procthor(
    raw: Mapping[str, Any], assets: AssetTable, *, house_id: str, source: str = ""
) -> House:
    """Convert one decoded ProcTHOR house (a dict) to a :class:`House` in the world frame."""
    r = _Reader(house_id)
    if not isinstance(raw, Mapping):
        raise r.fail("<top level>", f"must be a JSON object; got {type(raw).__name__}")

    rooms: list[HouseRoom] = []
    for i, room in enumerate(r.seq(raw, "rooms", "rooms")):
        where = f"rooms[{i}]"
        rid = _room_number(r.get(room, "id", f"{where}.id"), r, f"{where}.id")
        poly = []
        for j, pt in enumerate(r.seq(room, "floorPolygon", f"{where}.floorPolygon")):
            x, y, z = r.vec({"p": pt}, "p", f"{where}.floorPolygon[{j}]")
            if abs(y) > 1e-3:
                raise r.fail(
                    f"{where}.floorPolygon[{j}].y",
                    f"floor at height {y} m: multi-storey houses are not supported",
                )
            poly.append((x, z))
        room_type = r.get(room, "roomType", f"{where}.roomType")
        if not isinstance(room_type, str):
            raise r.fail(f"{where}.roomType", f"must be a string; got {room_type!r}")
        try:
            rooms.append(HouseRoom(id=rid, room_type=room_type, polygon=tuple(poly)))
        except InputError as exc:
            raise r.fail(f"{where}.floorPolygon", str(exc)) from exc
    if not rooms:
        raise r.fail("rooms", "a house needs at least one room")

    # walls: segment, height, reference frame of each id --------------------------------
    frames: dict[str, tuple[tuple[float, float], tuple[float, float], float]] = {}
    canon: dict[tuple[float, ...], dict[str, Any]] = {}
    id_to_key: dict[str, tuple[float, ...]] = {}
    empty_ids: set[str] = set()
    for i, wall in enumerate(r.seq(raw, "walls", "walls")):
        where = f"walls[{i}]"
        wid = r.get(wall, "id", f"{where}.id")
        if isinstance(wall, Mapping) and wall.get("empty") is True:
            empty_ids.add(str(wid))  # an open boundary: ProcTHOR draws no wall here
            continue
        pts = [
            r.vec({"p": pt}, "p", f"{where}.polygon[{j}]")
            for j, pt in enumerate(r.seq(wall, "polygon", f"{where}.polygon"))
        ]
        if min((p[1] for p in pts), default=0.0) < -1e-3:
            raise r.fail(f"{where}.polygon", "wall below the floor")
        distinct: list[tuple[float, float]] = []
        for x, _, z in pts:
            if all(math.dist((x, z), d) > 1e-6 for d in distinct):
                distinct.append((x, z))
        if len(distinct) != 2:
            raise r.fail(f"{where}.polygon", f"expected 2 distinct floor points; got {distinct}")
        height = max(p[1] for p in pts)
        if height <= 0:
            raise r.fail(f"{where}.polygon", "wall has no height")
        p0 = (pts[0][0], pts[0][2])
        p1 = (pts[1][0], pts[1][2])
        if math.dist(p0, p1) < 1e-6:
            p0, p1 = distinct[0], distinct[1]
        frames[str(wid)] = (p0, p1, height)
        key = _segment_key(distinct[0], distinct[1])
        id_to_key[str(wid)] = key
        room_id = None
        rid_raw = wall.get("roomId") if isinstance(wall, Mapping) else None
        if isinstance(rid_raw, str) and "exterior" not in str(wid):
            room_id = _room_number(rid_raw, r, f"{where}.roomId")
        if key not in canon:
            canon[key] = {
                "start": distinct[0],
                "end": distinct[1],
                "height": height,
                "holes": [],
                "room": room_id,
            }
        else:
            canon[key]["height"] = max(canon[key]["height"], height)

    # doors and windows -> holes on the canonical walls -----------------------------------
    for group, kind in (("doors", "door"), ("windows", "window")):
        items = raw.get(group, [])
        if not isinstance(items, list):
            raise r.fail(group, "must be a list")
        for i, item in enumerate(items):
            where = f"{group}[{i}]"
            w0 = str(r.get(item, "wall0", f"{where}.wall0"))
            if w0 in empty_ids:
                continue  # a doorway in an open boundary
            if w0 not in frames:
                raise r.fail(f"{where}.wall0", f"names wall {w0!r}, which is not in walls")
            hp = r.seq(item, "holePolygon", f"{where}.holePolygon")
            if len(hp) < 2:
                raise r.fail(f"{where}.holePolygon", "needs [min, max] points")
            lo = r.vec({"p": hp[0]}, "p", f"{where}.holePolygon[0]")
            hi = r.vec({"p": hp[1]}, "p", f"{where}.holePolygon[1]")
            a, b, _ = frames[w0]
            length = math.dist(a, b)
            ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
            ends = [(a[0] + s * ux, a[1] + s * uy) for s in (min(lo[0], hi[0]), max(lo[0], hi[0]))]
            bottom, top = min(lo[1], hi[1]), max(lo[1], hi[1])
            targets = {id_to_key[w0]}
            w1 = item.get("wall1") if isinstance(item, Mapping) else None
            if isinstance(w1, str) and w1 in id_to_key:
                targets.add(id_to_key[w1])
            for key in targets:
                c = canon[key]
                s, e = c["start"], c["end"]
                ln = math.dist(s, e)
                dx, dy = (e[0] - s[0]) / ln, (e[1] - s[1]) / ln
                along = sorted((p[0] - s[0]) * dx + (p[1] - s[1]) * dy for p in ends)
                if along[1] - along[0] > 1e-6 and top - bottom > 1e-6:
                    c["holes"].append(WallHole(along[0], along[1], bottom, top, kind))  # type: ignore[arg-type]
    walls = tuple(
        Wall(c["start"], c["end"], c["height"], holes=tuple(c["holes"]), room_id=c["room"])
        for c in canon.values()
    )

    # objects ---------------------------------------------------------------------------
    objects: list[SimObject] = []
    skipped = 0

    def visit(obj: Any, where: str, parent: int | None) -> None:
        nonlocal skipped
        if not isinstance(obj, Mapping):
            raise r.fail(where, "must be a JSON object")
        asset_id = r.get(obj, "assetId", f"{where}.assetId")
        px, py, pz = r.vec(obj, "position", f"{where}.position")
        rot = obj.get("rotation", {"x": 0, "y": 0, "z": 0})
        theta = r.num(rot, "y", f"{where}.rotation.y")
        known = assets.get(str(asset_id))
        object_type = obj.get("objectType") or (known[0] if known else None)
        if not isinstance(object_type, str):
            raise r.fail(f"{where}.objectType", f"unknown asset {asset_id!r} and no objectType")
        room_id = None
        oid = obj.get("id")
        if isinstance(oid, str):
            m = _ROOM_NUMBER.search(oid)
            room_id = int(m.group()) if m else None
        this = parent
        if known is None:
            skipped += 1
        else:
            bx, by, bz = known[1]
            yaw = math.radians(90.0 - theta)
            yaw = math.atan2(math.sin(yaw), math.cos(yaw))
            this = len(objects) + 1
            try:
                objects.append(
                    SimObject(
                        instance_id=this,
                        object_type=object_type,
                        label=label_for_type(object_type),
                        room_id=room_id,
                        center=(px, pz, py),
                        size=(max(bz, 1e-3), max(bx, 1e-3), max(by, 1e-3)),
                        yaw_rad=yaw,
                        parent_id=parent,
                    )
                )
            except InputError as exc:
                raise r.fail(where, str(exc)) from exc
        children = obj.get("children", [])
        if children is None:
            children = []
        if not isinstance(children, list):
            raise r.fail(f"{where}.children", "must be a list")
        for j, child in enumerate(children):
            visit(child, f"{where}.children[{j}]", this)

    for i, obj in enumerate(r.seq(raw, "objects", "objects")):
        visit(obj, f"objects[{i}]", None)
    if skipped:
        logger.debug("house %s: skipped %d objects of unknown size", house_id, skipped)
    return House(
        house_id=house_id,
        rooms=tuple(rooms),
        walls=walls,
        objects=tuple(objects),
        skipped_objects=skipped,
        source=source,
    )
