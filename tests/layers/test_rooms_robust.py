"""Room segmentation on robot-map-like input: grey walls, speckle, ragged furnished rooms,
partial maps, unknown pockets, rotation and resolution (synthetic floors, Bormann scores).

Each case here failed on the segmentation before issue 13 (merges through grey walls, unknown
or speckle cells labelled, ragged furnished offices merged by the furniture filter, rack
insides labelled as rooms).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from strive.bench.rooms_eval import (
    SyntheticFloor,
    perturb,
    score_segmentation,
    synthetic_office,
    synthetic_wing_floor,
)
from strive.core.grid import GridSpec
from strive.io.occupancy import classify_pixels
from strive.layers.rooms import RoomParams, RoomSegmentation, segment_occupancy


def _segment(floor: SyntheticFloor) -> tuple[RoomSegmentation, np.ndarray]:
    """Segment a floor image read with the bare-image contract (>= 250 free, <= 89 occupied)."""
    occ, free = classify_pixels(floor.image, occupied_thresh=0.65, free_thresh=5.5 / 255)
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=floor.resolution_m, shape=occ.shape)
    return segment_occupancy(occ, free, spec), free


def _check(floor: SyntheticFloor, min_f1: float) -> dict[str, float]:
    seg, free = _segment(floor)
    assert not seg.labels[~free].any(), "a cell that is not free got a room label"
    s = score_segmentation(seg.labels, floor.gt_labels)
    assert s["f1"] >= min_f1, s
    assert s["recall"] >= 0.95, s
    assert s["precision"] >= 0.95, s
    return s


@pytest.mark.parametrize("seed", range(4))
def test_grey_thin_walls_stay_walls(seed: int) -> None:
    # 0.05 m partition walls drawn anti-aliased at a sub-pixel offset: no pixel of them is
    # black, they are all grey (unknown). They must still separate the offices.
    rng = np.random.default_rng(seed)
    floor = synthetic_office(rng, wall_m=0.05, antialias=True)
    grey = (floor.image > 89) & (floor.image < 250) & (floor.image != 205)
    assert grey.any()
    _check(floor, 0.95)


@pytest.mark.parametrize("seed", range(3))
def test_speckle_and_dropouts_are_not_labelled(seed: int) -> None:
    rng = np.random.default_rng(seed)
    floor = perturb(synthetic_office(rng), rng, speckle=0.003)
    _check(floor, 0.95)


@pytest.mark.parametrize("seed", range(4))
def test_ragged_furnished_offices_stay_apart(seed: int) -> None:
    # Laser-map outlines (30 % of the pixels along walls flipped) and three boxes per office.
    rng = np.random.default_rng(seed)
    floor = perturb(synthetic_office(rng), rng, jagged=0.3, furniture=3)
    _check(floor, 0.9)


@pytest.mark.parametrize("seed", range(4))
def test_free_standing_tables_do_not_split_offices(seed: int) -> None:
    # Three tables or desks in the middle of every office, 0.5 m or more from its walls: the
    # passages around them are door-wide, and before the free-standing rule they split
    # offices (F1 0.86-0.96 on these seeds).
    rng = np.random.default_rng(seed)
    floor = perturb(synthetic_office(rng), rng, tables=3)
    assert (floor.image == 0).sum() > (
        synthetic_office(np.random.default_rng(seed)).image == 0
    ).sum()
    s = _check(floor, 0.99)
    assert s["n_pred"] == s["n_gt"]


def test_free_standing_rule_keeps_wall_pieces_and_can_be_disabled() -> None:
    rng = np.random.default_rng(1)
    floor = perturb(synthetic_office(rng), rng, tables=3)
    occ, free = classify_pixels(floor.image, occupied_thresh=0.65, free_thresh=5.5 / 255)
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=floor.resolution_m, shape=occ.shape)
    off = segment_occupancy(occ, free, spec, params=RoomParams(blob_max_area_m2=0))
    assert score_segmentation(off.labels, floor.gt_labels)["f1"] < 0.99
    # A 2 m x 0.1 m piece of wall standing alone (between two doors) is too thin to be
    # furniture, and a box touching a wall is part of it: neither becomes passable.
    occ2 = np.zeros((80, 120), dtype=bool)
    occ2[[0, -1], :] = True
    occ2[:, [0, -1]] = True
    occ2[10:50, 60:62] = True  # a lone wall piece, 2.0 m x 0.1 m
    occ2[1:20, 20:40] = True  # a 1 m x 1 m cabinet against the top wall
    occ2[30:50, 20:40] = True  # a free-standing 1 m x 1 m table
    from strive.layers.rooms import _free_standing

    spec2 = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=occ2.shape)
    blobs = _free_standing(occ2, spec2, RoomParams())
    assert blobs[30:50, 20:40].all()
    assert blobs.sum() == 400
    # A chair 0.1 m from the table: the two form a group, both free-standing.
    occ2[30:39, 42:51] = True
    blobs = _free_standing(occ2, spec2, RoomParams())
    assert blobs[30:50, 20:40].all()
    assert blobs[30:39, 42:51].all()
    assert not blobs[10:50, 60:62].any()
    assert not blobs[1:20, 20:40].any()


@pytest.mark.parametrize("furnished", [False, True])
def test_two_wing_office_floor(furnished: bool) -> None:
    # About 45 offices along an L of two corridor wings, black outside; furnished: tables,
    # cabinets and chairs in every office. Without the free-standing rule the furnished floor
    # splits its offices (F1 0.6 on these seeds).
    floor = synthetic_wing_floor(np.random.default_rng(1), furnished=furnished)
    assert floor.gt_labels.max() >= 40
    s = _check(floor, 0.9)
    if furnished:
        occ, free = classify_pixels(floor.image, occupied_thresh=0.65, free_thresh=5.5 / 255)
        spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=floor.resolution_m, shape=occ.shape)
        off = segment_occupancy(occ, free, spec, params=RoomParams(blob_max_area_m2=0))
        assert score_segmentation(off.labels, floor.gt_labels)["f1"] < s["f1"] - 0.2


@pytest.mark.parametrize("seed", range(3))
def test_partial_map_with_unexplored_corners(seed: int) -> None:
    rng = np.random.default_rng(seed)
    floor = perturb(synthetic_office(rng), rng, explored=0.6)
    img = floor.image.copy()
    # Unexplored corners: 0.6 m x 0.3 m unknown patches against the walls of the offices (not
    # the corridor: patches facing each other across it narrow it like a doorway).
    occ = img <= 89
    office = (floor.gt_labels > 0) & (floor.gt_labels < floor.gt_labels.max())
    rows, cols = np.nonzero(occ[:-12, :-6] & office[12:, 6:] & (img[1:-11, 1:-5] >= 250))
    pick = rng.choice(len(rows), size=min(40, len(rows)), replace=False)
    for r, c in zip(rows[pick], cols[pick], strict=True):
        img[r + 1 : r + 13, c + 1 : c + 7] = 205
    gt = np.where(img >= 250, floor.gt_labels, 0).astype(np.int32)
    _check(SyntheticFloor(image=img, gt_labels=gt, resolution_m=floor.resolution_m), 0.9)


@pytest.mark.parametrize("res", [0.02, 0.1])
def test_other_resolutions(res: float) -> None:
    floor = synthetic_office(np.random.default_rng(5), resolution_m=res, antialias=True)
    _check(floor, 0.95)


def test_rack_outlines_are_never_rooms() -> None:
    # A 20 m x 12 m warehouse hall with 1.2 m x 1.0 m rack outlines whose insides are (90 %)
    # unknown.
    res = 0.05
    img = np.full((280, 440), 205, np.uint8)
    img[10:270, 10:430] = 0
    img[12:268, 12:428] = 254
    insides = np.zeros(img.shape, dtype=bool)
    for r in range(40, 240, 50):
        for c in range(40, 400, 60):
            img[r : r + 20, c : c + 24] = 0
            img[r + 1 : r + 19, c + 1 : c + 23] = 205
            insides[r + 1 : r + 19, c + 1 : c + 23] = True
            # Two laser rays seen through the rack (free), the rest of the inside unknown.
            img[r + 10, c + 1 : c + 23] = 254
            img[r + 1 : r + 19, c + 12] = 254
    floor = SyntheticFloor(image=img, gt_labels=np.zeros(img.shape, np.int32), resolution_m=res)
    seg, free = _segment(floor)
    assert not seg.labels[insides].any()
    assert not seg.labels[~free].any()
    assert all(r.area_m2 > 50 for r in seg.rooms)


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.0, 0.004), st.floats(0.5, 1.0))
def test_property_labels_only_on_free_cells(seed: int, speckle: float, explored: float) -> None:
    rng = np.random.default_rng(seed)
    floor = perturb(
        synthetic_office(rng, rooms_per_side=3), rng, speckle=speckle, explored=explored
    )
    seg, free = _segment(floor)
    assert not seg.labels[~free].any()
    for r in seg.rooms:
        assert r.area_m2 >= 1.0 - 1e-9  # RoomParams.min_room_area_m2


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 3))
def test_property_rotation_by_quarter_turns_keeps_the_partition(seed: int, k: int) -> None:
    floor = synthetic_office(np.random.default_rng(seed), rooms_per_side=3)
    seg, _ = _segment(floor)
    turned = perturb(floor, np.random.default_rng(0), rotate=k)
    seg_t, _ = _segment(turned)
    assert len(seg_t.rooms) == len(seg.rooms)
    back = np.rot90(seg_t.labels, -k)
    # The same partition up to the ids (the coarse seed grid may move a boundary by a cell).
    s = score_segmentation(back, seg.labels)
    assert s["f1"] == 1.0
    assert s["recall"] > 0.99
    assert s["precision"] > 0.99


@settings(max_examples=15, deadline=None)
@given(
    st.floats(3.0, 8.0),
    st.floats(3.0, 8.0),
    st.lists(
        st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0.3, 1.5), st.floats(0.3, 1.5)),
        min_size=1,
        max_size=4,
    ),
)
def test_property_free_standing_tables_never_split_a_room(
    w_m: float, h_m: float, tables: list[tuple[float, float, float, float]]
) -> None:
    # One closed rectangular room; tables at least 0.5 m from its walls. With the rule it
    # stays one room whatever the tables do to its free space; the tables are never labelled.
    res = 0.05
    h, w = int(h_m / res) + 4, int(w_m / res) + 4
    occ = np.zeros((h, w), dtype=bool)
    occ[:2, :] = occ[-2:, :] = True
    occ[:, :2] = occ[:, -2:] = True
    clear = int(0.5 / res) + 2
    for fx, fy, tw, th in tables:
        a, b = int(th / res), int(tw / res)
        if h - 2 * clear <= a or w - 2 * clear <= b:
            continue
        r = clear + int(fy * (h - 2 * clear - a))
        c = clear + int(fx * (w - 2 * clear - b))
        occ[r : r + a, c : c + b] = True
    free = ~occ
    free[:2, :] = free[-2:, :] = False
    free[:, :2] = free[:, -2:] = False
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=res, shape=occ.shape)
    seg = segment_occupancy(occ, free, spec)
    assert len(seg.rooms) == 1
    assert not seg.labels[occ].any()
