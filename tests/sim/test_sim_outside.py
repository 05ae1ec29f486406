"""There is no floor outside the house: a door or window to the outside shows nothing."""

from __future__ import annotations

import math

import numpy as np

from strive.core import CameraIntrinsics, Pose3D
from strive.sim.house import House, HouseRoom, Wall, WallHole
from strive.sim.render import Renderer


def _one_room_with_front_door() -> House:
    room = HouseRoom(
        id=0, room_type="LivingRoom", polygon=((0.0, 0.0), (0.0, 4.0), (4.0, 4.0), (4.0, 0.0))
    )
    walls = (
        Wall(start_xy=(0.0, 0.0), end_xy=(4.0, 0.0), height_m=2.7, room_id=0),
        Wall(start_xy=(0.0, 4.0), end_xy=(4.0, 4.0), height_m=2.7, room_id=0),
        Wall(start_xy=(0.0, 0.0), end_xy=(0.0, 4.0), height_m=2.7, room_id=0),
        # the +x wall has a 1.2 m wide door from y = 1.4 to 2.6
        Wall(
            start_xy=(4.0, 0.0),
            end_xy=(4.0, 4.0),
            height_m=2.7,
            room_id=0,
            holes=(WallHole(start_m=1.4, end_m=2.6, bottom_m=0.0, top_m=2.1, kind="door"),),
        ),
    )
    return House(house_id="front-door", rooms=(room,), walls=walls, objects=())


def test_floor_through_the_front_door_is_invalid_and_inside_floor_is_valid() -> None:
    cam = CameraIntrinsics.from_hfov(width=160, height=120, hfov_rad=math.radians(79.0))
    frame = Renderer(_one_room_with_front_door(), intrinsics=cam).render(
        Pose3D.camera_from_base(1.0, 2.0, 0.0)
    )
    depth = frame.depth
    centre = cam.width // 2
    col = depth[:, centre]
    # a row that looks at the floor inside the room, about 2 m ahead
    v_in = int(cam.cy + cam.fy * 0.88 / 2.0)
    assert 1.9 < col[v_in] < 2.2
    # a row that would see the floor beyond the door (x = 5, i.e. 4 m ahead)
    v_out = int(cam.cy + cam.fy * 0.88 / 4.0)
    assert col[v_out] == 0.0
    assert np.all(frame.rgb[v_out, centre] == 0)
    # the wall beside the door is still there
    side = int(cam.cx + cam.fx * 0.8 / 3.0)  # looking at y = 1.2, on the wall at x = 4
    assert 2.9 < depth[int(cam.cy), side] < 3.1
