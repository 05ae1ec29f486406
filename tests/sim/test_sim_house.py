"""House value types: wall pieces, footprints, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_helpers import box_house, obj

from strive.core.errors import InputError
from strive.sim.house import House, HouseRoom, SimObject, Wall, WallHole


def test_wall_pieces_door_and_window() -> None:
    w = Wall(
        (0, 0),
        (5, 0),
        2.5,
        holes=(WallHole(1.0, 2.0, 0.0, 2.0, "door"), WallHole(3.0, 4.0, 0.9, 2.0, "window")),
    )
    assert w.pieces() == [
        (0.0, 1.0, 0.0, 2.5),
        (1.0, 2.0, 2.0, 2.5),
        (2.0, 3.0, 0.0, 2.5),
        (3.0, 4.0, 0.0, 0.9),
        (3.0, 4.0, 2.0, 2.5),
        (4.0, 5.0, 0.0, 2.5),
    ]


def test_wall_pieces_clip_holes_to_the_wall() -> None:
    w = Wall((0, 0), (2, 0), 2.5, holes=(WallHole(-1.0, 0.5, 0.0, 3.0),))
    assert w.pieces() == [(0.5, 2.0, 0.0, 2.5)]


def test_footprint_rotated_90() -> None:
    o = obj(1, "Bed", (1.0, 2.0, 0.3), (2.0, 1.0, 0.6), yaw_rad=math.pi / 2)
    fp = o.footprint()
    assert np.allclose(np.sort(fp[:, 0]), [0.5, 0.5, 1.5, 1.5])
    assert np.allclose(np.sort(fp[:, 1]), [1.0, 1.0, 3.0, 3.0])
    assert o.z_range_m == pytest.approx((0.0, 0.6))


def test_house_lookup_and_bounds() -> None:
    o = obj(3, "Chair", (1.0, 1.0, 0.4), (0.5, 0.5, 0.8))
    h = box_house(objects=(o,))
    assert h.object(3) is o
    assert h.bounds_xy == (0.0, 0.0, 6.0, 4.0)
    assert h.ceiling_height_m == pytest.approx(2.7)
    assert h.objects_of_type("Chair") == (o,)
    with pytest.raises(InputError, match="no object with instance_id 9"):
        h.object(9)


def test_duplicate_instance_ids_rejected() -> None:
    o = obj(1, "Chair", (1.0, 1.0, 0.4), (0.5, 0.5, 0.8))
    with pytest.raises(InputError, match="duplicate instance_id 1"):
        box_house(objects=(o, o))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"instance_id": 0}, "instance_id must be an integer >= 1"),
        ({"size": (0.0, 1.0, 1.0)}, "size must be 3 numbers > 0"),
        ({"center": (math.nan, 0.0, 0.0)}, "center must be 3 finite numbers"),
    ],
)
def test_sim_object_validation(kwargs: dict[str, object], match: str) -> None:
    base: dict[str, object] = {
        "instance_id": 1,
        "object_type": "Chair",
        "label": "chair",
        "room_id": 0,
        "center": (0.0, 0.0, 0.4),
        "size": (0.5, 0.5, 0.8),
    }
    base.update(kwargs)
    with pytest.raises(InputError, match=match):
        SimObject(**base)  # type: ignore[arg-type]


def test_room_area_and_validation() -> None:
    r = HouseRoom(id=0, room_type="Kitchen", polygon=((0, 0), (3, 0), (3, 2), (0, 2)))
    assert r.area_m2 == pytest.approx(6.0)
    assert r.centroid_xy == pytest.approx((1.5, 1.0))
    with pytest.raises(InputError, match="at least 3 vertices"):
        HouseRoom(id=0, room_type="Kitchen", polygon=((0, 0), (1, 0)))
    with pytest.raises(InputError, match="no rooms"):
        House("empty", (), (), ())
    with pytest.raises(InputError, match="end > start"):
        WallHole(2.0, 1.0, 0.0, 1.0)
