"""Ground-truth grid: free space, agent radius, doors, geodesics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_helpers import box_house, obj, two_rooms

from strive.core.errors import InputError
from strive.geometry.grid import cell_to_world
from strive.sim.procedural import generate_house
from strive.sim.world import (
    geodesic_distance_field,
    ground_truth_map,
    nearest_traversable_cell,
)


def test_agent_radius_keeps_clear_of_walls() -> None:
    gt = ground_truth_map(box_house(6.0, 4.0))
    assert gt.is_traversable((3.0, 2.0))
    assert gt.is_traversable((0.26, 2.0))
    assert not gt.is_traversable((0.12, 2.0))
    assert gt.free[gt.cell_of((0.12, 2.0))]
    assert not gt.is_traversable((-0.5, 2.0))  # outside the house
    assert gt.room_ids[gt.cell_of((3.0, 2.0))] == 1  # room id 0 -> 1
    assert gt.room_ids[gt.cell_of((-0.5, 2.0))] == 0


def test_grids_are_read_only() -> None:
    gt = ground_truth_map(box_house())
    with pytest.raises(ValueError, match="read-only"):
        gt.traversable[0, 0] = True


def test_door_connects_and_window_does_not() -> None:
    open_gt = ground_truth_map(two_rooms())
    d = geodesic_distance_field(open_gt, [(2.0, 2.0)])
    assert d[open_gt.cell_of((6.0, 2.0))] == pytest.approx(4.0, abs=0.1)
    shut = ground_truth_map(two_rooms(door=False, window=True))
    assert math.isinf(geodesic_distance_field(shut, [(2.0, 2.0)])[shut.cell_of((6.0, 2.0))])


def test_objects_block_by_height() -> None:
    dresser = obj(1, "Dresser", (3.0, 2.0, 0.5), (0.6, 1.2, 1.0))
    tv = obj(2, "Television", (3.0, 0.1, 1.9), (0.1, 1.0, 0.6), yaw_rad=math.pi / 2)
    gt = ground_truth_map(box_house(objects=(dresser, tv)))
    assert not gt.free[gt.cell_of((3.0, 2.0))]
    assert gt.free[gt.cell_of((3.0, 0.1))]  # the TV hangs above the obstacle band


def test_nearest_traversable_cell_snaps() -> None:
    gt = ground_truth_map(box_house())
    cell = nearest_traversable_cell(gt, (0.1, 2.0))
    assert cell is not None
    x, _ = cell_to_world(cell, gt.spec)
    assert 0.2 < x < 0.35
    assert nearest_traversable_cell(gt, (-3.0, 2.0)) is None


def test_bad_parameters() -> None:
    with pytest.raises(InputError, match="resolution_m must be > 0"):
        ground_truth_map(box_house(), resolution_m=0.0)
    with pytest.raises(InputError, match="obstacle_band_m"):
        ground_truth_map(box_house(), obstacle_band_m=(1.0, 0.5))


HOUSE = generate_house(n_rooms=5, rng=np.random.default_rng(11))
GT = ground_truth_map(HOUSE)
CELLS = np.argwhere(GT.traversable)


@settings(max_examples=15)
@given(i=st.integers(0, len(CELLS) - 1), j=st.integers(0, len(CELLS) - 1))
def test_geodesic_is_at_least_euclidean(i: int, j: int) -> None:
    field = geodesic_distance_field(GT, CELLS[i : i + 1], sources_are_cells=True)
    d = field[tuple(CELLS[j])]
    a, b = cell_to_world(CELLS[[i, j]], GT.spec)
    assert d >= math.dist(a, b) - 1e-6
    assert field[tuple(CELLS[i])] == 0.0
