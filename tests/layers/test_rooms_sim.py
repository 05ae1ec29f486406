"""The room layer on the real 2.5-D map: simulator frames -> OccupancyMap -> RoomLayer."""

from __future__ import annotations

import numpy as np
import pytest

from strive.geometry.grid import cell_to_world
from strive.layers.rooms import RoomLayer
from strive.mapping import OccupancyMap
from strive.sim.procedural import generate_house
from strive.sim.robot import SimRobot
from strive.sim.world import ground_truth_map, nearest_traversable_cell


def test_rooms_on_the_incremental_map_keep_their_ids() -> None:
    house = generate_house(n_rooms=4, rng=np.random.default_rng(1))
    gt = ground_truth_map(house)
    occupancy = OccupancyMap()
    layer = RoomLayer()
    history: list[dict[int, float]] = []
    visited: list[tuple[np.ndarray, int | None]] = []
    for room in house.rooms:
        cell = nearest_traversable_cell(
            gt, np.asarray(room.polygon).mean(axis=0), max_distance_m=1.5
        )
        assert cell is not None
        xy = cell_to_world(np.array(cell), gt.spec)
        robot = SimRobot(house, start_xy=(float(xy[0]), float(xy[1])), start_yaw_rad=0.0)
        for _ in range(12):  # a full turn on the spot
            occupancy.integrate(robot.observe())
            robot.act("turn_left")
        seg = layer.update(
            wall_evidence=occupancy.wall_evidence,
            observed=occupancy.observed,
            obstacle=occupancy.obstacle,
            free=occupancy.free,
            spec=occupancy.spec,
        )
        history.append({r.label: r.area_m2 for r in seg.rooms})
        visited.append((xy, layer.room_at(xy)))
    # Every visited room centre lies in a room, and different rooms got different ids.
    ids = [rid for _, rid in visited]
    assert all(rid is not None for rid in ids)
    assert len(set(ids)) == len(ids)
    # The first room keeps its id (and size) while the rest of the house is mapped.
    first = ids[0]
    assert first is not None
    assert all(first in h for h in history)
    assert history[-1][first] == pytest.approx(history[0][first], rel=0.25)
    # The room where each visit started still has the same id at the end.
    for xy, rid in visited:
        assert layer.room_at(xy) == rid
