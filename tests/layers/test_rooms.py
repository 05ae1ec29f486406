"""Room segmentation: label-image contract, robustness cases, frontiers, stable ids, nodes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from strive.core.errors import ConfigurationError, InputError, InputTypeError
from strive.core.grid import GridSpec
from strive.core.nodes import ViewpointNode
from strive.layers.rooms import (
    RoomLayer,
    RoomParams,
    RoomSegmentation,
    classify_frontier,
    match_room_ids,
    segment_map_arrays,
    segment_occupancy,
    segment_rooms,
    wall_mask_from_evidence,
)

RES = 0.05


def spec_of(shape: tuple[int, int], origin: tuple[float, float] = (0.0, 0.0)) -> GridSpec:
    return GridSpec(origin_xy=origin, resolution_m=RES, shape=shape)


def two_rooms(door_rows: tuple[int, int] | None = (28, 46)) -> tuple[np.ndarray, np.ndarray]:
    """Two 3.0 m x 3.5 m rooms side by side, a 0.1 m wall and a 0.9 m door; unknown outside."""
    occ = np.zeros((80, 140), dtype=bool)
    occ[4:76, 4:136] = True
    free = np.zeros_like(occ)
    free[6:74, 6:69] = True  # room A: cols 6..68
    free[6:74, 71:134] = True  # room B: cols 71..133 (wall at cols 69-70)
    if door_rows is not None:
        free[door_rows[0] : door_rows[1], 69:71] = True
    occ &= ~free
    return occ, free


def check_contract(seg: RoomSegmentation, spec: GridSpec) -> None:
    assert seg.labels.dtype == np.int32
    assert seg.labels.shape == spec.shape
    labels = sorted(int(v) for v in np.unique(seg.labels) if v > 0)
    assert labels == list(range(1, len(labels) + 1))
    assert [r.label for r in seg.rooms] == labels
    for r in seg.rooms:
        n = int((seg.labels == r.label).sum())
        assert r.area_m2 == pytest.approx(n * RES * RES)
        assert r.polygon.is_valid
        assert r.polygon.area <= r.area_m2 + 1e-9
    for a, b in seg.adjacency:
        assert 0 < a < b <= len(labels)


# --------------------------------------------------------------------------- core algorithm


def test_two_rooms_with_door() -> None:
    occ, free = two_rooms()
    spec = spec_of(occ.shape)
    seg = segment_occupancy(occ, free, spec)
    check_contract(seg, spec)
    assert len(seg.rooms) == 2
    assert seg.adjacency == ((1, 2),)
    # Labels only on free cells; walls and unknown are 0.
    assert not seg.labels[~free].any()
    # Each room is (nearly) one label: the door cells are split between them.
    left = seg.labels[6:74, 6:69]
    right = seg.labels[6:74, 71:134]
    assert np.unique(left).tolist() == [1]
    assert np.unique(right).tolist() == [2]
    assert seg.rooms[0].centroid_xy == pytest.approx((1.875, 2.0), abs=0.02)
    assert seg.room(2).label == 2
    with pytest.raises(InputError, match="label 7 is not a room"):
        seg.room(7)


def test_inputs_are_not_modified() -> None:
    occ, free = two_rooms()
    occ0, free0 = occ.copy(), free.copy()
    segment_occupancy(occ, free, spec_of(occ.shape))
    np.testing.assert_array_equal(occ, occ0)
    np.testing.assert_array_equal(free, free0)
    ev = occ.astype(np.float32)
    ev0 = ev.copy()
    segment_map_arrays(ev, free | occ, occ, free, spec_of(occ.shape))
    np.testing.assert_array_equal(ev, ev0)


def test_closed_door_gives_two_unconnected_rooms() -> None:
    occ, free = two_rooms(door_rows=None)
    seg = segment_occupancy(occ, free, spec_of(occ.shape))
    assert len(seg.rooms) == 2
    assert seg.adjacency == ()


def test_clutter_blocking_the_doorway_does_not_merge_or_split() -> None:
    occ, free = two_rooms()
    # A box (0.5 m x 0.6 m) in front of the door on room A's side, touching the jamb.
    occ[25:37, 58:69] = True
    free &= ~occ
    seg = segment_occupancy(occ, free, spec_of(occ.shape))
    assert len(seg.rooms) == 2
    assert len(np.unique(seg.labels[10:70, 10:40])) == 1
    assert len(np.unique(seg.labels[10:70, 100:130])) == 1


def test_speckle_and_unknown_holes_do_not_split() -> None:
    occ, free = two_rooms()
    rng = np.random.default_rng(3)
    speckle = (rng.random(occ.shape) < 0.003) & free
    holes = (rng.random(occ.shape) < 0.003) & free & ~speckle
    occ2 = occ | speckle
    free2 = free & ~speckle & ~holes  # holes: unknown cells in the middle of the rooms
    seg = segment_occupancy(occ2, free2, spec_of(occ.shape))
    assert len(seg.rooms) == 2
    # Unknown dropouts and speckle are passable but never labelled: only free cells are rooms.
    assert not seg.labels[holes].any()
    assert not seg.labels[speckle].any()
    assert seg.labels[free2].all()


def test_long_corridor_gets_a_seed() -> None:
    # 0.6 m x 15 m corridor: above the seed window until it is one cell thin.
    free = np.zeros((20, 320), dtype=bool)
    free[4:16, 10:310] = True
    occ = np.zeros_like(free)
    occ[2:18, 8:312] = True
    occ &= ~free
    seg = segment_occupancy(occ, free, spec_of(free.shape))
    assert len(seg.rooms) == 1
    assert seg.rooms[0].area_m2 == pytest.approx(free.sum() * RES * RES)


def test_large_hall_gets_a_seed_at_the_iteration_limit() -> None:
    occ, free = two_rooms()
    # The door closes after 9 dilations; at 12 both rooms are still far above the seed window.
    p = RoomParams(max_iterations=12, seed_resolution_m=RES)
    seg = segment_occupancy(occ, free, spec_of(occ.shape), params=p)
    assert len(seg.rooms) == 2


def test_l_shaped_room_is_one_room() -> None:
    free = np.zeros((100, 100), dtype=bool)
    free[5:95, 5:45] = True
    free[5:45, 5:95] = True  # an L of 2.0 m wide arms
    occ = np.zeros_like(free)
    occ[3:97, 3:97] = True
    occ &= ~free
    seg = segment_occupancy(occ, free, spec_of(free.shape))
    assert len(seg.rooms) == 1
    plain = segment_occupancy(occ, free, spec_of(free.shape), params=RoomParams(merge_ratio=0))
    assert len(plain.rooms) >= 1


def test_translation_changes_only_the_spec() -> None:
    occ, free = two_rooms()
    a = segment_occupancy(occ, free, spec_of(occ.shape))
    b = segment_occupancy(occ, free, spec_of(occ.shape, origin=(-12.5, 7.0)))
    np.testing.assert_array_equal(a.labels, b.labels)
    assert b.rooms[0].centroid_xy == pytest.approx(
        (a.rooms[0].centroid_xy[0] - 12.5, a.rooms[0].centroid_xy[1] + 7.0)
    )


@given(
    st.integers(min_value=30, max_value=70),
    st.integers(min_value=30, max_value=70),
    st.integers(min_value=0, max_value=3),
)
def test_property_enclosed_rooms_are_labelled_completely(h: int, w: int, k: int) -> None:
    """A closed rectangular room is one label covering exactly its free cells, under rotation."""
    free = np.zeros((h + 4, w + 4), dtype=bool)
    free[2:-2, 2:-2] = True
    occ = np.zeros_like(free)
    occ[1:-1, 1:-1] = True
    occ &= ~free
    occ, free = np.rot90(occ, k).copy(), np.rot90(free, k).copy()
    seg = segment_occupancy(occ, free, spec_of(free.shape))
    assert len(seg.rooms) == 1
    np.testing.assert_array_equal(seg.labels > 0, free)


def test_segment_rooms_masks_and_errors() -> None:
    spec = spec_of((40, 40))
    wall = np.zeros((40, 40), dtype=bool)
    wall[:, 20] = True
    seg = segment_rooms(wall, np.ones((40, 40), dtype=bool), spec)
    assert len(seg.rooms) == 2
    empty = segment_rooms(np.zeros((40, 40), dtype=bool), np.zeros((40, 40), dtype=bool), spec)
    assert empty.rooms == ()
    assert empty.adjacency == ()
    with pytest.raises(InputError, match=r"wall_mask must have shape \(40, 40\)"):
        segment_rooms(np.zeros((4, 4), dtype=bool), np.ones((40, 40), dtype=bool), spec)
    with pytest.raises(InputTypeError, match="scene_mask must be a boolean array"):
        segment_rooms(wall, np.ones((40, 40)), spec)
    with pytest.raises(InputTypeError, match="params must be a RoomParams"):
        segment_rooms(wall, wall, spec, params={"max_iterations": 3})  # type: ignore[arg-type]


def test_params_validation() -> None:
    with pytest.raises(ConfigurationError, match="seed_min_area_m2"):
        RoomParams(seed_min_area_m2=3.0, seed_max_area_m2=2.0)
    with pytest.raises(ConfigurationError, match="max_iterations"):
        RoomParams(max_iterations=0)
    assert RoomParams().seed_max_area_m2 == 2.25


def test_seed_window_is_in_square_metres() -> None:
    """The same plan at 0.05 m and 0.1 m gives the same rooms."""
    occ, free = two_rooms()
    fine = segment_occupancy(occ, free, spec_of(occ.shape))
    occ2, free2 = occ[::2, ::2], free[::2, ::2]
    coarse = segment_occupancy(
        occ2, free2, GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=occ2.shape)
    )
    assert len(coarse.rooms) == len(fine.rooms) == 2
    assert coarse.rooms[0].area_m2 == pytest.approx(fine.rooms[0].area_m2, rel=0.05)


# --------------------------------------------------------------------------- 2.5-D map


def test_wall_mask_ignores_furniture() -> None:
    spec = spec_of((5, 9))
    ev = np.zeros((5, 9))
    ev[:, 4] = 1.0
    ev[:, 1] = 0.4
    np.testing.assert_array_equal(wall_mask_from_evidence(ev, spec)[2], [0, 0, 0, 1, 1, 1, 0, 0, 0])
    assert not wall_mask_from_evidence(np.zeros((5, 9)), spec).any()
    nan = np.full((5, 9), np.nan)
    assert not wall_mask_from_evidence(nan, spec).any()


def test_segment_map_arrays_furniture_inside_rooms() -> None:
    occ, free = two_rooms()
    ev = np.where(occ, 1.0, 0.0).astype(np.float32)
    sofa = np.zeros_like(occ)
    sofa[30:50, 20:50] = True  # 1.0 m x 1.5 m sofa, low evidence
    ev[sofa] = 0.3
    observed = occ | free
    seg = segment_map_arrays(ev, observed, occ | sofa, free & ~sofa, spec_of(occ.shape))
    assert len(seg.rooms) == 2
    assert seg.labels[sofa].all()  # furniture lies inside its room


# --------------------------------------------------------------------------- frontiers


def _room_with_shadow() -> tuple[np.ndarray, np.ndarray, GridSpec]:
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(30, 30))
    labels = np.zeros((30, 30), dtype=np.int32)
    labels[2:28, 2:28] = 1
    blocked = np.zeros((30, 30), dtype=bool)
    blocked[1, 1:29] = blocked[28, 1:29] = blocked[1:29, 1] = blocked[1:29, 28] = True
    blocked[10:13, 2:8] = True  # a sofa against the west wall
    labels[blocked] = 0
    labels[13:16, 2:8] = 0  # its unseen shadow, bounded by sofa, wall and room
    labels[2:28, 22:28] = 0  # the unseen east part of the room, open to the outside
    blocked[1:29, 28] = False
    blocked[2:28, 29] = False
    return labels, blocked, spec


def test_frontier_behind_furniture_is_inner() -> None:
    labels, blocked, spec = _room_with_shadow()
    shadow_edge = [[0.25 + 0.1 * c, 1.65] for c in range(2, 8)]  # row 16, beside the shadow
    assert classify_frontier(shadow_edge, labels, spec, blocked=blocked) == "inner"


def test_frontier_on_the_room_boundary_is_true() -> None:
    labels, blocked, spec = _room_with_shadow()
    edge = [[2.15, 0.35 + 0.1 * r] for r in range(5, 20)]  # col 21 beside the unseen part
    assert classify_frontier(edge, labels, spec, blocked=blocked) == "true"
    assert classify_frontier(np.empty((0, 2)), labels, spec) == "true"
    # Points outside the grid are never inside.
    assert classify_frontier([[-5.0, -5.0]], labels, spec) == "true"


def test_frontier_share_threshold() -> None:
    labels, blocked, spec = _room_with_shadow()
    shadow = [[0.25 + 0.1 * c, 1.65] for c in range(2, 8)]
    edge = [[2.15, 0.35 + 0.1 * r] for r in range(5, 9)]
    mixed = shadow + edge  # 6 inside of 10
    assert classify_frontier(mixed, labels, spec, blocked=blocked) == "true"  # 60 % is not > 60 %
    assert classify_frontier(mixed, labels, spec, blocked=blocked, inner_share=0.5) == "inner"
    with pytest.raises(InputError, match="inner_share must be in"):
        classify_frontier(mixed, labels, spec, inner_share=1.5)
    with pytest.raises(InputError, match=r"points_xy must have shape \(N, 2\)"):
        classify_frontier(np.zeros((3, 3)), labels, spec)
    with pytest.raises(InputError, match="labels must have shape"):
        classify_frontier(mixed, labels[:5], spec)


def test_the_layer_classifies_frontiers_as_the_function_does_on_each_segmentation() -> None:
    labels, blocked, spec = _room_with_shadow()
    seg = segment_occupancy(blocked, labels > 0, spec)
    layer = RoomLayer()
    shadow = [[0.25 + 0.1 * c, 1.65] for c in range(2, 8)]
    edge = [[2.15, 0.35 + 0.1 * r] for r in range(5, 20)]
    mixed = shadow + edge[:4]
    for grow in (False, True):
        if grow:  # a new segmentation: the layer's room masks must follow it
            labels = labels.copy()
            labels[2:28, 22:28] = 1
            seg = segment_occupancy(blocked, labels > 0, spec)
        adopted = layer.update_segmentation(seg, blocked=blocked)
        for pts in (shadow, edge, mixed, np.empty((0, 2))):
            for share in (0.5, 0.6):
                want = classify_frontier(
                    pts, adopted.labels, spec, blocked=blocked, inner_share=share
                )
                assert layer.classify_frontier(pts, inner_share=share) == want
    with pytest.raises(InputError, match="inner_share must be in"):
        layer.classify_frontier(mixed, inner_share=1.5)


# --------------------------------------------------------------------------- stable ids


def test_match_room_ids() -> None:
    old = np.array([[1, 1, 2, 2]])
    assert match_room_ids(np.array([[5, 5, 5, 7]]), old) == {5: 1, 7: 2}
    assert match_room_ids(np.zeros((1, 4), dtype=int), old) == {}
    with pytest.raises(InputError, match="old_labels must have shape"):
        match_room_ids(old, old[:, :2])


def _map_arrays(occ: np.ndarray, free: np.ndarray) -> dict[str, np.ndarray]:
    return {
        "wall_evidence": occ.astype(np.float32),
        "observed": occ | free,
        "obstacle": occ.copy(),
        "free": free.copy(),
    }


def test_room_layer_ids_stable_when_the_map_grows() -> None:
    occ, free = two_rooms()
    layer = RoomLayer()
    # First only room A is seen.
    seen = np.zeros_like(occ)
    seen[:, :72] = True
    seg1 = layer.update(**_map_arrays(occ & seen, free & seen), spec=spec_of(occ.shape))
    assert [r.label for r in seg1.rooms] == [1]
    # The map grows by 10 cells to the west and south (origin shifts by whole cells).
    big_occ = np.zeros((90, 150), dtype=bool)
    big_free = np.zeros_like(big_occ)
    big_occ[10:, 10:] = occ
    big_free[10:, 10:] = free
    spec2 = spec_of(big_occ.shape, origin=(-0.5, -0.5))
    seg2 = layer.update(**_map_arrays(big_occ, big_free), spec=spec2)
    assert len(seg2.rooms) == 2
    assert layer.room_at((1.0, 2.0)) == 1  # room A keeps its id
    assert layer.room_at((5.0, 2.0)) == 2  # room B is new
    # Re-segmenting the same map keeps both ids.
    seg3 = layer.update(**_map_arrays(big_occ, big_free), spec=spec2)
    np.testing.assert_array_equal(seg3.labels, seg2.labels)
    assert layer.room_at((100.0, 0.0)) is None
    assert layer.room_at((1.0, 0.1)) is None  # on a wall / outside


def test_room_layer_never_reuses_ids() -> None:
    occ, free = two_rooms()
    layer = RoomLayer()
    spec = spec_of(occ.shape)
    layer.update(**_map_arrays(occ, free), spec=spec)
    # Room B disappears from the map (e.g. a reset), then a different room appears there.
    only_a = np.zeros_like(occ)
    only_a[:, :70] = True
    layer.update(**_map_arrays(occ & only_a, free & only_a), spec=spec)
    seg = layer.update(**_map_arrays(occ, free), spec=spec)
    assert sorted(r.label for r in seg.rooms) == [1, 3]


def test_room_layer_nodes_and_state() -> None:
    occ, free = two_rooms()
    layer = RoomLayer()
    with pytest.raises(InputError, match="call update"):
        layer.nodes([], {})
    assert layer.room_at((1.0, 1.0)) is None
    layer.update(**_map_arrays(occ, free), spec=spec_of(occ.shape))
    vps = [
        ViewpointNode(id=0, position=(1.0, 2.0, 0.0)),
        ViewpointNode(id=1, position=(5.0, 2.0, 0.0)),
        ViewpointNode(id=2, position=(3.46, 0.5, 0.0)),  # on the wall: nearest room within 0.5 m
        ViewpointNode(id=3, position=(20.0, 20.0, 0.0), has_true_frontier=True),  # far away
    ]
    nodes, edges = layer.nodes(vps, {0: False, 1: True})
    assert [n.id for n in nodes] == [1, 2]
    assert nodes[0].explored is True
    assert nodes[1].explored is False
    assert {(e.room_id, e.viewpoint_id) for e in edges} == {(1, 0), (2, 1), (1, 2)}
    assert nodes[0].area_m2 == pytest.approx(layer.segmentation.rooms[0].area_m2)  # type: ignore[union-attr]
    assert len(nodes[0].polygon) >= 4
    # A room with no viewpoint is unexplored; a missing flag falls back to the node's own.
    nodes2, _ = layer.nodes(vps[:1], {})
    assert [n.explored for n in nodes2] == [True, False]


def test_room_layer_classify_frontier() -> None:
    occ, free = two_rooms()
    layer = RoomLayer()
    observed = occ | free
    observed[:, 100:] = False  # east half of room B unseen
    arrays = _map_arrays(occ & observed, free & observed)
    layer.update(**arrays, spec=spec_of(occ.shape))
    edge = [[99 * RES + 0.025, (r + 0.5) * RES] for r in range(20, 40)]
    assert layer.classify_frontier(edge) == "true"


def test_furniture_filter_merges_a_room_split_by_furniture() -> None:
    """The optional furniture filter (off by default) on the paper's plain method."""
    occ, free = two_rooms()
    # A bed, a wardrobe and a desk in room A: the erosion splits the room between them. What
    # is left free in A is no wider than the door, so the default relative-width merge cannot
    # tell A from a corridor alcove (a documented limitation) and merges A into B.
    occ[6:40, 20:50] = True
    occ[50:74, 6:20] = True
    occ[60:74, 40:69] = True
    free &= ~occ
    spec = spec_of(occ.shape)
    plain = segment_occupancy(occ, free, spec, params=RoomParams(merge_saddle_ratio=0))
    assert len(plain.rooms) == 3
    filt = RoomParams(merge_saddle_ratio=0, furniture_min_width_m=0.45)
    seg = segment_occupancy(occ, free, spec, params=filt)
    check_contract(seg, spec)
    assert len(seg.rooms) == 2  # the door between A and B is still a room boundary
    assert seg.adjacency == ((1, 2),)
    assert len(np.unique(seg.labels[:, :69][free[:, :69]])) == 1


def test_open_door_leaf_does_not_split_or_merge() -> None:
    occ, free = two_rooms()
    # The open door leaf: a 0.05 m x 0.8 m line swung into room B from the door's hinge.
    occ[46:47, 71:87] = True
    free &= ~occ
    seg = segment_occupancy(occ, free, spec_of(occ.shape))
    assert len(seg.rooms) == 2
    assert seg.adjacency == ((1, 2),)
    assert len(np.unique(seg.labels[6:74, 80:134][free[6:74, 80:134]])) == 1


def test_thick_interior_wall_is_a_wall_not_furniture() -> None:
    # Two rooms behind a 0.4 m masonry wall with a 0.9 m door; the outside is unknown.
    free = np.zeros((80, 150), dtype=bool)
    free[6:74, 6:68] = True
    free[6:74, 76:144] = True
    free[30:48, 68:76] = True
    occ = np.zeros_like(free)
    occ[4:76, 4:146] = True
    occ &= ~free
    spec = spec_of(free.shape)
    assert len(segment_occupancy(occ, free, spec).rooms) == 2
    # A furniture filter thinner than the wall takes the wall for furniture (documented).
    thin_filter = RoomParams(furniture_min_width_m=0.25)
    assert len(segment_occupancy(occ, free, spec, params=thin_filter).rooms) == 1
