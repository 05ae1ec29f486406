"""ProcTHOR loading: all shared houses, frame conversion, errors naming house and field."""

from __future__ import annotations

import copy
import gzip
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from strive.core.errors import FileFormatError, HouseFormatError
from strive.sim.procthor import (
    count_procthor_houses,
    house_from_procthor,
    house_texts,
    iter_procthor_houses,
    load_procthor_houses,
)

ASSETS = {
    "Bed_1": ("Bed", (1.4, 0.9, 2.2)),
    "Book_1": ("Book", (0.2, 0.03, 0.25)),
}


def _raw() -> dict[str, Any]:
    """A minimal two-room ProcTHOR house (Unity frame)."""

    def pt(x: float, y: float, z: float) -> dict[str, float]:
        return {"x": x, "y": y, "z": z}

    return {
        "rooms": [
            {
                "id": "room|2",
                "roomType": "Bedroom",
                "floorPolygon": [pt(0, 0, 0), pt(0, 0, 4), pt(4, 0, 4), pt(4, 0, 0)],
            },
            {
                "id": "room|3",
                "roomType": "Kitchen",
                "floorPolygon": [pt(4, 0, 0), pt(4, 0, 4), pt(8, 0, 4), pt(8, 0, 0)],
            },
        ],
        "walls": [
            {
                "id": "wall|2|4.00|0.00|4.00|4.00",
                "roomId": "room|2",
                "polygon": [pt(4, 0, 0), pt(4, 0, 4), pt(4, 2.5, 0), pt(4, 2.5, 4)],
            },
            {
                "id": "wall|3|4.00|0.00|4.00|4.00",
                "roomId": "room|3",
                "polygon": [pt(4, 0, 4), pt(4, 0, 0), pt(4, 2.5, 4), pt(4, 2.5, 0)],
            },
        ],
        "doors": [
            {
                "id": "door|2|3",
                "room0": "room|2",
                "room1": "room|3",
                "wall0": "wall|3|4.00|0.00|4.00|4.00",
                "wall1": "wall|2|4.00|0.00|4.00|4.00",
                "holePolygon": [pt(1.0, 0, 0), pt(2.0, 2.1, 0)],
            }
        ],
        "windows": [],
        "objects": [
            {
                "id": "Bed|2|0",
                "assetId": "Bed_1",
                "position": pt(2.0, 0.45, 1.5),
                "rotation": pt(0, 90, 0),
                "children": [
                    {
                        "id": "Book|2|1",
                        "assetId": "Book_1",
                        "position": pt(2.0, 0.915, 1.5),
                        "rotation": pt(0, 0, 0),
                    }
                ],
            },
            {
                "id": "3|7",
                "assetId": "0123456789abcdef0123456789abcdef",
                "objectType": "ObjaPainting",
                "position": pt(6.0, 1.5, 3.9),
                "rotation": pt(0, 180, 0),
            },
        ],
        "metadata": {"schema": "1.0.0"},
    }


def test_frame_conversion_of_a_small_house() -> None:
    h = house_from_procthor(_raw(), ASSETS, house_id="tiny#0")
    assert [r.id for r in h.rooms] == [2, 3]
    assert h.rooms[0].polygon == ((0, 0), (0, 4), (4, 4), (4, 0))
    bed, book = h.objects
    # Unity (x, y, z) -> world (x, z, y); size (bx, by, bz) -> (bz, bx, by)
    assert bed.center == (2.0, 1.5, 0.45)
    assert bed.size == (2.2, 1.4, 0.9)
    # Unity yaw 90 (faces +x) -> world heading 0; yaw 0 (faces +z = world +y) -> pi/2
    assert bed.yaw_rad == pytest.approx(0.0)
    assert book.yaw_rad == pytest.approx(math.pi / 2)
    assert book.parent_id == bed.instance_id
    assert book.room_id == 2
    assert (bed.instance_id, book.instance_id) == (1, 2)
    assert h.skipped_objects == 1  # the Objaverse painting has no size


def test_walls_merge_and_door_hole_in_wall0_frame() -> None:
    h = house_from_procthor(_raw(), ASSETS, house_id="tiny#0")
    assert len(h.walls) == 1  # both sides of x = 4 merge
    w = h.walls[0]
    # wall0 runs from (4, 4) to (4, 0): hole x in [1, 2] -> y in [2, 3]
    ys = sorted(
        w.start_xy[1] + s * (w.end_xy[1] - w.start_xy[1]) / w.length_m
        for hole in w.holes
        for s in (hole.start_m, hole.end_m)
    )
    assert ys[0] == pytest.approx(2.0)
    assert ys[-1] == pytest.approx(3.0)
    assert w.holes[0].top_m == pytest.approx(2.1)
    assert w.height_m == pytest.approx(2.5)


def _breaks(raw: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(raw)
    node: Any = out
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[int(k)] if k.isdigit() else node[k]
    last = keys[-1]
    if value is KeyError:
        del node[int(last) if last.isdigit() else last]
    else:
        node[int(last) if last.isdigit() else last] = value
    return out


@pytest.mark.parametrize(
    ("path", "value", "match"),
    [
        ("rooms", KeyError, r"house bad#0: field rooms: missing"),
        (
            "rooms.0.floorPolygon.1.x",
            "two",
            r"field rooms\[0\]\.floorPolygon\[1\]\.x: must be a finite",
        ),
        ("rooms.1.floorPolygon.0.y", 3.0, r"rooms\[1\]\.floorPolygon\[0\]\.y: .*multi-storey"),
        ("objects.0.position", KeyError, r"field objects\[0\]\.position: missing"),
        ("objects.0.children.0.rotation", {"x": 0}, r"objects\[0\]\.children\[0\]\.rotation\.y"),
        ("doors.0.wall0", "wall|9|0|0|1|1", r"doors\[0\]\.wall0: names wall"),
        ("walls.0.polygon", [], r"walls\[0\]\.polygon: expected 2 distinct"),
        ("objects.1.objectType", None, r"objects\[1\]\.objectType: unknown asset"),
    ],
)
def test_malformed_house_names_house_and_field(path: str, value: Any, match: str) -> None:
    with pytest.raises(HouseFormatError, match=match):
        house_from_procthor(_breaks(_raw(), path, value), ASSETS, house_id="bad#0")


def test_invalid_json_line_names_house(tmp_path: Path) -> None:
    f = tmp_path / "h.jsonl"
    f.write_text(json.dumps(_raw()) + "\n{not json\n", encoding="utf-8")
    db = tmp_path / "asset-database.json"
    db.write_text(
        json.dumps(
            {
                "Bed": [{"assetId": "Bed_1", "boundingBox": {"x": 1.4, "y": 0.9, "z": 2.2}}],
                "Book": [{"assetId": "Book_1", "boundingBox": {"x": 0.2, "y": 0.03, "z": 0.25}}],
            }
        ),
        encoding="utf-8",
    )
    assert count_procthor_houses(f) == 2
    assert load_procthor_houses(f, indices=[0])[0].house_id == "h.jsonl#0"
    with pytest.raises(HouseFormatError, match=r"house h\.jsonl#1: not valid JSON"):
        load_procthor_houses(f)


def test_json_house_files_hold_one_house_or_a_list(procthor_dir: Path, tmp_path: Path) -> None:
    from strive.core.split import house_key

    src = procthor_dir / "houses" / "procthor-multiroom.jsonl.gz"
    lines = list(house_texts(src))[:3]
    (tmp_path / "asset-database.json").write_text(
        (procthor_dir / "asset-database.json").read_text("utf-8"), encoding="utf-8"
    )
    one = tmp_path / "one.json"
    one.write_text(json.dumps(json.loads(lines[1]), indent=2), encoding="utf-8")
    many = tmp_path / "many.json.gz"
    with gzip.open(many, "wt", encoding="utf-8") as fh:
        json.dump([json.loads(x) for x in lines], fh, indent=1)
    assert count_procthor_houses(one) == 1
    assert count_procthor_houses(many) == 3
    # a house has the same text, so the same key, in a JSON Lines line and a pretty .json file
    assert list(house_texts(one)) == [lines[1]]
    assert [house_key(t) for t in house_texts(many)] == [house_key(x) for x in lines]
    ref = load_procthor_houses(src, indices=[1])[0]
    got = load_procthor_houses(many, indices=[1])[0]
    assert got.house_id == "many.json.gz#1"
    assert load_procthor_houses(one)[0].house_id == "one.json#0"
    assert [(r.id, r.room_type) for r in got.rooms] == [(r.id, r.room_type) for r in ref.rooms]
    assert [(o.label, o.center, o.size) for o in got.objects] == [
        (o.label, o.center, o.size) for o in ref.objects
    ]
    # a folder is searched for JSON Lines files only: its .json files are not houses
    with pytest.raises(FileFormatError, match=r"no \.jsonl or \.jsonl\.gz house files"):
        count_procthor_houses(tmp_path)


@pytest.mark.parametrize(
    ("text", "match"),
    [("[1, 2]", r"bad\.json#0: a \.json house file holds a house object"), ("{", "not valid JSON")],
)
def test_bad_json_house_files_name_the_file(tmp_path: Path, text: str, match: str) -> None:
    f = tmp_path / "bad.json"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(HouseFormatError, match=match):
        count_procthor_houses(f)


def test_missing_file_and_asset_database(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="no such file or folder"):
        load_procthor_houses(tmp_path / "nope.jsonl")
    f = tmp_path / "h.jsonl.gz"
    with gzip.open(f, "wt", encoding="utf-8") as fh:
        fh.write(json.dumps(_raw()) + "\n")
    with pytest.raises(FileFormatError, match=r"no asset-database\.json"):
        load_procthor_houses(f)


def test_all_shared_houses_load(procthor_dir: Path) -> None:
    houses_dir = procthor_dir / "houses"
    assert count_procthor_houses(houses_dir) == 220
    skipped: dict[str, int] = {}
    n = 0
    for h in iter_procthor_houses(houses_dir):
        n += 1
        name = h.house_id.split("#")[0]
        skipped[name] = skipped.get(name, 0) + h.skipped_objects
        assert 1 <= len(h.rooms) <= 10
        assert h.walls
        assert h.objects
        assert all(o.instance_id == i + 1 for i, o in enumerate(h.objects))
    assert n == 220
    # THOR-only files have every size; Objaverse assets are skipped and counted
    assert skipped["procthor-2to3rooms.jsonl.gz"] == 0
    assert skipped["procthor-multiroom.jsonl.gz"] == 0
    assert skipped["procthor-multiroom-objaverse.jsonl.gz"] == 2212


def test_indices_select_across_files(procthor_dir: Path) -> None:
    houses = load_procthor_houses(procthor_dir / "houses", indices=[121, 0])
    assert [h.house_id for h in houses] == [
        "procthor-2to3rooms.jsonl.gz#0",
        "procthor-multiroom-objaverse.jsonl.gz#1",
    ]


def test_objects_lie_in_their_rooms(procthor_dir: Path) -> None:
    from shapely.geometry import Point, Polygon

    for h in load_procthor_houses(procthor_dir / "houses", indices=range(0, 220, 20)):
        polys = {r.id: Polygon(r.polygon).buffer(0.05) for r in h.rooms}
        for o in h.objects:
            if o.room_id in polys:
                assert polys[o.room_id].contains(Point(o.center[:2])), (h.house_id, o)


def test_empty_walls_are_open_boundaries() -> None:
    raw = _raw()
    for w in raw["walls"]:
        w["empty"] = True
    h = house_from_procthor(raw, ASSETS, house_id="open#0")
    assert h.walls == ()  # the door on the open boundary is dropped with it


@pytest.mark.slow
def test_shared_houses_are_navigable(procthor_dir: Path) -> None:
    """The generator's agent start is traversable (checks the frame conversion) and every
    room is reachable from the largest free component (checks doors and open walls)."""
    from scipy import ndimage

    from strive.sim.world import ground_truth_map

    houses_dir = procthor_dir / "houses"
    starts = []
    for f in sorted(houses_dir.glob("*.jsonl.gz")):
        with gzip.open(f, "rt", encoding="utf-8") as fh:
            for line in fh:
                a = json.loads(line)["metadata"]["agent"]["position"]
                starts.append((a["x"], a["z"]))
    start_ok = connected = 0
    for h, start in zip(iter_procthor_houses(houses_dir), starts, strict=True):
        gt = ground_truth_map(h)
        start_ok += gt.is_traversable(start)
        labels, _ = ndimage.label(gt.traversable, structure=np.ones((3, 3)))
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        main = int(np.argmax(sizes))
        connected += all(
            (labels[gt.traversable & (gt.room_ids == r.id + 1)] == main).mean() >= 0.5
            for r in h.rooms
        )
    assert start_ok >= 215  # measured: 219 of 220
    assert connected >= 215  # measured: 218 of 220
