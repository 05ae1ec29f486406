"""Small hand-built houses with known geometry for the simulator tests."""

from __future__ import annotations

from strive.sim.house import House, HouseRoom, SimObject, Wall, WallHole, walls_around


def box_house(
    width_m: float = 6.0, depth_m: float = 4.0, *, objects: tuple[SimObject, ...] = ()
) -> House:
    """One bedroom ``[0, width] x [0, depth]`` with 2.7 m walls."""
    room = HouseRoom(
        id=0,
        room_type="Bedroom",
        polygon=((0.0, 0.0), (width_m, 0.0), (width_m, depth_m), (0.0, depth_m)),
    )
    return House("box", (room,), walls_around(room), objects, source="test")


def two_rooms(*, door: bool = True, window: bool = False) -> House:
    """Rooms ``[0, 4] x [0, 4]`` and ``[4, 8] x [0, 4]``; the shared wall x = 4 has a 1 m door
    at y in [1.5, 2.5] (and optionally a window at y in [0.5, 1.2])."""
    a = HouseRoom(id=0, room_type="LivingRoom", polygon=((0, 0), (4, 0), (4, 4), (0, 4)))
    b = HouseRoom(id=1, room_type="Kitchen", polygon=((4, 0), (8, 0), (8, 4), (4, 4)))
    holes = []
    if door:
        holes.append(WallHole(1.5, 2.5, 0.0, 2.1, "door"))
    if window:
        holes.append(WallHole(0.5, 1.2, 0.9, 2.0, "window"))
    walls = [
        Wall((0, 0), (4, 0), 2.7),
        Wall((4, 0), (8, 0), 2.7),
        Wall((8, 0), (8, 4), 2.7),
        Wall((8, 4), (4, 4), 2.7),
        Wall((4, 4), (0, 4), 2.7),
        Wall((0, 4), (0, 0), 2.7),
        Wall((4, 0), (4, 4), 2.7, holes=tuple(holes)),
    ]
    return House("two", (a, b), tuple(walls), (), source="test")


def obj(
    instance_id: int,
    object_type: str,
    center: tuple[float, float, float],
    size: tuple[float, float, float],
    yaw_rad: float = 0.0,
    label: str | None = None,
) -> SimObject:
    from strive.sim.labels import label_for_type

    return SimObject(
        instance_id=instance_id,
        object_type=object_type,
        label=label or label_for_type(object_type),
        room_id=0,
        center=center,
        size=size,
        yaw_rad=yaw_rad,
    )
