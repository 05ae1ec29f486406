"""Procedural houses: seeded, valid, furnished by room type, every room reachable."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from strive.core.errors import InputError, InputTypeError
from strive.sim.procedural import generate_house
from strive.sim.world import ground_truth_map

ROOM_TYPES = {"Kitchen", "LivingRoom", "Bedroom", "Bathroom"}


def test_seeded() -> None:
    a = generate_house(n_rooms=5, rng=np.random.default_rng(42))
    b = generate_house(n_rooms=5, rng=np.random.default_rng(42))
    assert a == b
    assert a != generate_house(n_rooms=5, rng=np.random.default_rng(43))


@pytest.mark.parametrize(
    ("n", "error", "match"),
    [
        (1, InputError, "n_rooms must be >= 2"),
        (11, InputError, r"\[2, 10\]"),
        ("3", InputTypeError, "integer"),
    ],
)
def test_bad_room_counts(n: object, error: type[Exception], match: str) -> None:
    with pytest.raises(error, match=match):
        generate_house(n_rooms=n, rng=np.random.default_rng(0))  # type: ignore[arg-type]


def test_rng_required() -> None:
    with pytest.raises(InputTypeError, match=r"numpy\.random\.Generator"):
        generate_house(n_rooms=3, rng=42)  # type: ignore[arg-type]


def test_typical_furniture() -> None:
    h = generate_house(n_rooms=4, rng=np.random.default_rng(0))
    types = {o.object_type for o in h.objects}
    assert {"Bed", "Sofa", "Toilet", "Fridge"} <= types
    bed_rooms = {
        h.room(o.room_id).room_type for o in h.objects_of_type("Bed") if o.room_id is not None
    }
    assert bed_rooms == {"Bedroom"}


@settings(max_examples=12)
@given(n=st.integers(2, 10), seed=st.integers(0, 10**6))
def test_houses_are_valid_and_connected(n: int, seed: int) -> None:
    from scipy import ndimage

    h = generate_house(n_rooms=n, rng=np.random.default_rng(seed))
    assert len(h.rooms) == n
    assert {r.room_type for r in h.rooms} <= ROOM_TYPES
    assert h.rooms[0].room_type  # non-empty
    polys = {r.id: Polygon(r.polygon).buffer(0.01) for r in h.rooms}
    for o in h.objects:
        assert o.instance_id >= 1
        assert o.room_id is not None
        assert polys[o.room_id].contains(Point(o.center[:2]))
        if o.parent_id is not None:
            parent = h.object(o.parent_id)
            assert o.z_range_m[0] >= parent.z_range_m[0] - 1e-9
    gt = ground_truth_map(h)
    labels, _ = ndimage.label(gt.traversable, structure=np.ones((3, 3)))
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    main = int(np.argmax(sizes))
    for r in h.rooms:
        cells = gt.traversable & (gt.room_ids == r.id + 1)
        assert cells.any(), r
        assert (labels[cells] == main).mean() >= 0.5, r


@pytest.mark.parametrize(("n", "kind"), [(8, "home"), (15, "office"), (25, "home")])
def test_large_buildings_are_connected_and_furnished_by_room_type(n: int, kind: str) -> None:
    from collections import Counter

    from strive.sim.episodes import generate_episodes, room_graph, room_hops
    from strive.sim.procedural import generate_building

    b = generate_building(n_rooms=n, kind=kind, rng=np.random.default_rng(n))  # type: ignore[arg-type]
    types = Counter(r.room_type for r in b.rooms)
    assert sum(v for t, v in types.items() if t != "Corridor") == n
    assert types["Corridor"] >= 2  # the spine and at least one wing
    gt = ground_truth_map(b)
    graph = room_graph(gt)
    assert len(room_hops(graph, 0)) == len(b.rooms)  # every room reachable from the spine
    by_room = {r.id: r.room_type for r in b.rooms}
    for o in b.objects:
        if o.object_type == "Toilet":
            assert by_room[o.room_id] == "Bathroom"
        if o.object_type == "Bed":
            assert by_room[o.room_id] == "Bedroom"
    if kind == "office":
        assert types["Office"] >= 3
        assert types["MeetingRoom"] >= 1
        assert "Bed" not in {o.object_type for o in b.objects}
    hard = generate_episodes(b, rng=np.random.default_rng(0), gt_map=gt, difficulty="hard")
    assert len(hard) >= 3


def test_building_checks() -> None:
    from strive.sim.procedural import generate_building

    with pytest.raises(InputError, match=r"n_rooms must be in \[8, 25\]"):
        generate_building(n_rooms=26, rng=np.random.default_rng(0))
    with pytest.raises(InputError, match="kind must be one of 'home', 'office'"):
        generate_building(kind="castle", rng=np.random.default_rng(0))  # type: ignore[arg-type]
    a = generate_building(n_rooms=9, rng=np.random.default_rng(1))
    b = generate_building(n_rooms=9, rng=np.random.default_rng(1))
    assert a == b


def test_every_type_the_recipes_place_has_a_positive_size() -> None:
    from strive.sim.procedural import OBJECT_SIZES, _recipes

    recipes, on_top = _recipes()
    placed = {t for rows in recipes.values() for t, *_ in rows}
    placed |= set(on_top) | {t for rows in on_top.values() for t, _ in rows}
    assert placed <= set(OBJECT_SIZES), sorted(placed - set(OBJECT_SIZES))
    assert all(min(size) > 0 for size in OBJECT_SIZES.values())
