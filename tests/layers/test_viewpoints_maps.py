"""Tests of strive.layers.viewpoint_maps and the viewpoint layer on the shared ProcTHOR houses."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from strive.core.errors import HouseFormatError
from strive.geometry import world_to_cell
from strive.layers.viewpoint_maps import (
    coverage_quality,
    explore,
    house_grids,
    iter_houses,
    look_around,
    synthetic_house,
)
from strive.layers.viewpoints import ViewpointConfig, ViewpointLayer


def _room(x0: float, z0: float, x1: float, z1: float) -> list[dict[str, float]]:
    return [
        {"x": x0, "y": 0, "z": z0},
        {"x": x0, "y": 0, "z": z1},
        {"x": x1, "y": 0, "z": z1},
        {"x": x1, "y": 0, "z": z0},
    ]


def _wall(wid: str, a: tuple[float, float], b: tuple[float, float]) -> dict[str, object]:
    return {
        "id": wid,
        "polygon": [
            {"x": a[0], "y": 0, "z": a[1]},
            {"x": b[0], "y": 0, "z": b[1]},
            {"x": a[0], "y": 2.5, "z": a[1]},
            {"x": b[0], "y": 2.5, "z": b[1]},
        ],
    }


#: Two 3 × 3 m rooms side by side, a 1 m door in the middle of the shared wall at x = 3.
TWO_ROOMS = {
    "rooms": [{"floorPolygon": _room(0, 0, 3, 3)}, {"floorPolygon": _room(3, 0, 6, 3)}],
    "walls": [
        _wall("w|mid", (3, 0), (3, 3)),
        _wall("w|s", (0, 0), (6, 0)),
        _wall("w|n", (0, 3), (6, 3)),
        _wall("w|w", (0, 0), (0, 3)),
        _wall("w|e", (6, 0), (6, 3)),
    ],
    "doors": [
        {
            "room0": "room|1",
            "room1": "room|2",
            "wall0": "w|mid",
            "holePolygon": [{"x": 1.0, "y": 0, "z": 0}, {"x": 2.0, "y": 2, "z": 0}],
        }
    ],
    "objects": [],
    "metadata": {"agent": {"position": {"x": 1.5, "y": 0.9, "z": 1.5}}},
}


def test_house_grids_of_two_rooms_with_a_door() -> None:
    g = house_grids(TWO_ROOMS, resolution_m=0.05)
    assert g.n_rooms == 2
    assert g.spec.shape == (80, 140)
    assert g.start_xy == pytest.approx((1.525, 1.525), abs=0.05)
    # the door at z in [1, 2] on x = 3 is open, the wall beside it is not
    door = world_to_cell(np.array([[3.0, 1.5], [3.0, 0.5]]), g.spec)
    assert g.free[door[0, 0], door[0, 1]]
    assert not g.free[door[1, 0], door[1, 1]]
    # free floor is the two rooms minus the one-cell walls: about 18 m²
    assert g.free.sum() * g.spec.cell_area_m2 == pytest.approx(18.0, rel=0.06)


def test_empty_walls_are_open() -> None:
    house = json.loads(json.dumps(TWO_ROOMS))
    house["doors"] = []
    closed = house_grids(house, resolution_m=0.05)
    house["walls"][0]["empty"] = True  # the shared wall is an open boundary
    opened = house_grids(house, resolution_m=0.05)
    mid = world_to_cell(np.array([3.0, 0.5]), closed.spec)
    assert not closed.free[mid[0], mid[1]]
    assert opened.free[mid[0], mid[1]]


def test_look_around_does_not_see_through_walls() -> None:
    g = house_grids(TWO_ROOMS, resolution_m=0.05)
    seen = look_around(g.free, g.spec, (1.5, 0.6), max_range_m=5.0)
    behind = world_to_cell(np.array([[4.5, 0.4], [2.0, 2.0]]), g.spec)
    assert not seen[behind[0, 0], behind[0, 1]]  # other room, no line through the door
    assert seen[behind[1, 0], behind[1, 1]]


def test_synthetic_house_explores_fully() -> None:
    g = synthetic_house(rows=1, cols=2, room_m=3.0)
    layer = ViewpointLayer()
    stops = explore(g, layer, max_stops=20)
    q = coverage_quality(layer, stops[-1].observed, g.free, g.spec)
    assert q["covered_share"] > 0.97
    assert q["explored_free_m2"] == pytest.approx(g.free.sum() * g.spec.cell_area_m2, rel=0.05)


def test_house_without_floor_is_rejected() -> None:
    with pytest.raises(HouseFormatError, match="floorPolygon"):
        house_grids({"rooms": [{"id": 1}]})


def test_iter_houses_names_the_bad_line(tmp_path: Path) -> None:
    path = tmp_path / "h.jsonl.gz"
    with gzip.open(path, "wt") as fh:
        fh.write(json.dumps(TWO_ROOMS) + "\nnot json\n")
    it = iter_houses(path)
    assert next(it)["rooms"]
    with pytest.raises(HouseFormatError, match="line 2 is not JSON"):
        next(it)


@pytest.mark.parametrize("method", ["iterative", "maximal"])
def test_procthor_house_coverage(procthor_dir: Path, method: str) -> None:
    assets = json.loads((procthor_dir / "asset-database.json").read_text())
    house = next(iter_houses(procthor_dir / "houses" / "procthor-2to3rooms.jsonl.gz"))
    g = house_grids(house, assets=assets)
    assert g.traversable[tuple(world_to_cell(np.array(g.start_xy), g.spec))]
    layer = ViewpointLayer(ViewpointConfig(clique_method=method))
    stops = explore(g, layer, max_stops=25)
    final = stops[-1]
    cells = world_to_cell(np.array([n.position[:2] for n in layer.nodes]), g.spec)
    assert final.traversable[cells[:, 0], cells[:, 1]].all()
    q = coverage_quality(layer, final.observed, g.free, g.spec)
    assert q["covered_share"] > 0.9
    assert 5 < q["viewpoints_per_100m2"] < 60
