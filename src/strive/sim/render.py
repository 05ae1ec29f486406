"""A 2.5-D ray caster: RGB, depth and per-pixel instance ids of a house (camera without roll).

Walls are zero-thickness vertical rectangles with holes; objects are unions of oriented boxes
(tables are a top slab on four legs so the floor shows beneath them; chairs a seat on legs with
a backrest; sofas and arm chairs a seat block, backrest and armrests; beds a mattress and a
headboard; toilets a bowl and a tank; shelving units open boards with sides and a back panel,
so that what lies on a shelf is visible; everything else a solid box); the floor is the plane
``z = 0`` and the ceiling the plane at :attr:`House.ceiling_height_m`.

With zero pitch every image column looks along one horizontal ray, so the renderer intersects
the 640 column rays with all wall pieces and box footprints in the floor plane (vectorised
numpy), turns each hit into a run of rows (a vertical face at a constant depth, or a top/bottom
face whose depth follows the row), and resolves visibility with one z-buffer pass
(``np.minimum.at`` over packed ``depth | surface`` keys). Full-height solid walls end a column.

Depth is along the optical axis in metres (float32); pixels nearer than ``depth_min_m`` or
farther than ``depth_max_m`` (and pixels that see nothing) hold **0.0**. The floor exists only
inside the rooms: through a window or the front door the camera sees nothing (depth 0, black). ``instance_ids`` is
0 for walls, floor, ceiling and empty space, else :attr:`SimObject.instance_id`. RGB is flat
shading of a per-label colour (walls and floors tinted by room type).

Cameras must have no roll. A level camera (pitch 0) is rendered directly (the fast path); a
pitch of up to 30° either way is rendered level on a larger canvas and rotated into place by
a homography (nearest pixel), which costs roughly one extra frame. Other poses raise
:class:`~strive.core.errors.InputError`.

>>> from strive.core import Pose3D
>>> from strive.sim.house import House, HouseRoom, walls_around
>>> room = HouseRoom(id=0, room_type="Bedroom", polygon=((0, 0), (6, 0), (6, 4), (0, 4)))
>>> r = Renderer(House("box", (room,), walls_around(room), ()))
>>> frame = r.render(Pose3D.camera_from_base(3.0, 2.0, 0.0))   # 3 m from the +x wall
>>> frame.depth.shape, round(float(frame.depth[240, 320]), 4), int(frame.instance_ids.max())
((480, 640), 3.0, 0)
"""

from __future__ import annotations

import colorsys
import math
import zlib
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from strive.core.camera import CameraIntrinsics
from strive.core.checks import check_instance, check_positive
from strive.core.defaults import DEPTH_MAX_M, DEPTH_MIN_M
from strive.core.errors import InputError
from strive.core.pose import Pose3D
from strive.geometry.camera import intrinsics_matrix, pixel_rays
from strive.sim.house import House, SimObject

__all__ = [
    "LABEL_COLORS",
    "MAX_PITCH_RAD",
    "SEAT_TYPES",
    "SHELF_TYPES",
    "SOFA_TYPES",
    "TABLE_TYPES",
    "RenderedFrame",
    "Renderer",
    "label_color",
    "render_boxes",
    "shelf_board_tops",
    "support_height",
]

#: Types drawn as a top slab on four legs (floor visible underneath).
TABLE_TYPES = frozenset({"DiningTable", "CoffeeTable", "SideTable", "Desk"})
#: Types drawn as a seat on four legs (chairs also get a backrest).
SEAT_TYPES = frozenset({"Chair", "Stool"})
#: Types drawn as a seat block with a backrest and two armrests.
SOFA_TYPES = frozenset({"Sofa", "ArmChair"})
#: Types drawn as open shelves (boards, sides and a back panel).
SHELF_TYPES = frozenset({"ShelvingUnit", "Shelf", "Bookcase"})

#: Base colours (RGB 0-255) of common labels; others get a stable colour from their name.
LABEL_COLORS: dict[str, tuple[int, int, int]] = {
    "bed": (70, 110, 200),
    "chair": (200, 120, 40),
    "plant": (40, 170, 60),
    "sofa": (180, 40, 60),
    "toilet": (235, 235, 245),
    "tv_monitor": (25, 25, 30),
    "arm chair": (190, 80, 60),
    "stool": (170, 130, 70),
    "dining table": (140, 90, 50),
    "coffee table": (120, 80, 45),
    "side table": (150, 105, 60),
    "desk": (130, 100, 70),
    "tv stand": (90, 70, 55),
    "fridge": (200, 205, 210),
    "counter top": (110, 110, 120),
    "painting": (210, 160, 60),
    "laptop": (60, 60, 70),
    "book": (150, 30, 30),
    "shelving unit": (160, 130, 90),
    "dresser": (140, 100, 60),
}

_ROOM_TINT: dict[str, tuple[tuple[int, int, int], tuple[int, int, int]]] = {
    # room type -> (wall colour, floor colour)
    "Kitchen": ((225, 215, 185), (150, 150, 145)),
    "LivingRoom": ((220, 205, 190), (150, 110, 75)),
    "Bedroom": ((195, 210, 225), (165, 130, 95)),
    "Bathroom": ((215, 230, 230), (205, 205, 200)),
}
_DEFAULT_TINT = ((210, 210, 205), (140, 130, 120))
_CEILING = (235, 235, 230)

#: Largest camera pitch (either way) the renderer accepts.
MAX_PITCH_RAD = math.radians(30.0)
_EPS = 1e-6


def _inside_polygon(x: float, y: float, polygon: tuple[tuple[float, float], ...]) -> bool:
    """Even-odd point-in-polygon test."""
    inside = False
    n = len(polygon)
    for i in range(n):
        (x0, y0), (x1, y1) = polygon[i], polygon[(i + 1) % n]
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


def _pack(depth: NDArray[np.float64], index: NDArray[np.integer]) -> NDArray[np.int64]:
    """Keys ordering surfaces by depth: float32 bits of ``depth`` (> 0) above 32 index bits."""
    bits = np.asarray(depth, dtype=np.float32).view(np.int32).astype(np.int64)
    out: NDArray[np.int64] = (bits << 32) | np.asarray(index, dtype=np.int64)
    return out


def label_color(label: str) -> tuple[int, int, int]:
    """The base colour of ``label`` (stable across runs)."""
    if label in LABEL_COLORS:
        return LABEL_COLORS[label]
    h = (zlib.crc32(label.encode("utf-8")) % 360) / 360.0
    r, g, b = colorsys.hsv_to_rgb(h, 0.55, 0.8)
    return (int(r * 255), int(g * 255), int(b * 255))


@dataclass(frozen=True, eq=False)
class RenderedFrame:
    """One rendered view (all arrays pixel-aligned, shape ``(H, W)`` / ``(H, W, 3)``).

    Attributes
    ----------
    rgb : ndarray of uint8, shape (H, W, 3)
    depth : ndarray of float32, shape (H, W)
        Metres along the optical axis; 0.0 where invalid (outside the depth range).
    instance_ids : ndarray of int32, shape (H, W)
        0 for walls, floor, ceiling and nothing; else the object's ``instance_id``.
    """

    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    instance_ids: NDArray[np.int32]


def shelf_board_tops(z_bottom_m: float, height_m: float) -> list[float]:
    """Heights of the top faces of a shelving unit's boards (bottom board to top board).

    >>> shelf_board_tops(0.0, 1.6)
    [0.03, 0.553333, 1.076667, 1.6]
    """
    th = 0.03
    n = max(2, round(height_m / 0.5) + 1)
    return [round(z_bottom_m + th + k * (height_m - th) / (n - 1), 6) for k in range(n)]


def support_height(obj: SimObject) -> float:
    """Height (metres above the floor) of the surface things rest on: a seat, a mattress, a
    toilet bowl rim, else the object's top.

    >>> from strive.sim.house import SimObject
    >>> support_height(SimObject(1, "Bed", "bed", 0, (0.0, 0.0, 0.4), (2.0, 1.4, 0.8)))
    0.44
    """
    z0 = obj.center[2] - obj.size[2] / 2
    sz = obj.size[2]
    fraction = {
        "Bed": 0.55,
        "Sofa": 0.5,
        "ArmChair": 0.5,
        "Chair": 0.52,
        "Stool": 1.0,
        "Toilet": 0.5,
    }.get(obj.object_type, 1.0)
    return round(z0 + fraction * sz, 6)


def render_boxes(obj: SimObject) -> list[tuple[float, float, float, float, float, float, float]]:
    """The boxes that draw ``obj``: ``(cx, cy, yaw_rad, half_x, half_y, z_bottom, z_top)``.

    >>> from strive.sim.house import SimObject
    >>> t = SimObject(1, "DiningTable", "dining table", 0, (0.0, 0.0, 0.375), (1.0, 1.5, 0.75))
    >>> len(render_boxes(t)), render_boxes(t)[0][5:]
    (5, (0.7, 0.75))
    """
    cx, cy, cz = obj.center
    sx, sy, sz = obj.size
    yaw = obj.yaw_rad
    z0, z1 = cz - sz / 2.0, cz + sz / 2.0
    c, s = math.cos(yaw), math.sin(yaw)

    def at(lx: float, ly: float) -> tuple[float, float]:
        return (cx + c * lx - s * ly, cy + s * lx + c * ly)

    if obj.object_type in TABLE_TYPES and sz > 0.2 and min(sx, sy) > 0.2:
        top = min(0.05, 0.25 * sz)
        leg = min(0.06, 0.2 * min(sx, sy))
        boxes = [(cx, cy, yaw, sx / 2, sy / 2, z1 - top, z1)]
        for ix in (-1, 1):
            for iy in (-1, 1):
                px, py = at(ix * (sx / 2 - leg / 2), iy * (sy / 2 - leg / 2))
                boxes.append((px, py, yaw, leg / 2, leg / 2, z0, z1 - top))
        return boxes
    kind = obj.object_type
    if kind in SEAT_TYPES and sz > 0.3 and min(sx, sy) > 0.2:
        seat = support_height(obj)
        leg = min(0.04, 0.15 * min(sx, sy))
        boxes = [(cx, cy, yaw, sx / 2, sy / 2, seat - 0.05, seat)]
        for ix in (-1, 1):
            for iy in (-1, 1):
                px, py = at(ix * (sx / 2 - leg / 2), iy * (sy / 2 - leg / 2))
                boxes.append((px, py, yaw, leg / 2, leg / 2, z0, seat - 0.05))
        if kind == "Chair":
            bx, by = at(-sx / 2 + 0.025, 0.0)
            boxes.append((bx, by, yaw, 0.025, sy / 2, seat, z1))  # backrest
        return boxes
    if kind in SOFA_TYPES and sz > 0.3 and min(sx, sy) > 0.4:
        seat = support_height(obj)
        back = min(0.25, 0.3 * sx)
        arm = min(0.15, 0.12 * sy)
        bx, by = at(-sx / 2 + back / 2, 0.0)
        boxes = [
            (cx, cy, yaw, sx / 2, sy / 2, z0, seat),
            (bx, by, yaw, back / 2, sy / 2, seat, z1),
        ]
        for iy in (-1, 1):
            px, py = at(back / 2, iy * (sy / 2 - arm / 2))
            boxes.append((px, py, yaw, (sx - back) / 2, arm / 2, seat, z0 + 0.7 * sz))
        return boxes
    if kind == "Bed" and sz > 0.3 and sx > 0.5:
        mattress = support_height(obj)
        head = min(0.08, 0.1 * sx)
        bx, by = at(-sx / 2 + head / 2, 0.0)
        return [
            (cx, cy, yaw, sx / 2, sy / 2, z0, mattress),
            (bx, by, yaw, head / 2, sy / 2, mattress, z1),
        ]
    if kind == "Toilet" and sz > 0.3 and sx > 0.3:
        bowl = support_height(obj)
        tank = 0.3 * sx
        tx, ty = at(-sx / 2 + tank / 2, 0.0)
        bx, by = at(tank / 2, 0.0)
        return [
            (bx, by, yaw, (sx - tank) / 2, 0.8 * sy / 2, z0, bowl),
            (tx, ty, yaw, tank / 2, sy / 2, z0, z1),
        ]
    if kind in SHELF_TYPES and sz > 0.3 and sx > 0.1:
        th = min(0.03, 0.1 * sx)
        boxes = []
        bx, by = at(-sx / 2 + th / 2, 0.0)
        boxes.append((bx, by, yaw, th / 2, sy / 2, z0, z1))  # back panel
        for iy in (-1, 1):
            px, py = at(0.0, iy * (sy / 2 - th / 2))
            boxes.append((px, py, yaw, sx / 2, th / 2, z0, z1))  # sides
        for top_z in shelf_board_tops(z0, sz):
            boxes.append((cx, cy, yaw, sx / 2, sy / 2, top_z - 0.03, top_z))
        return boxes
    return [(cx, cy, yaw, sx / 2, sy / 2, z0, z1)]


class Renderer:
    """Renders RGB, depth and instance ids of ``house`` (see the module notes).

    Parameters
    ----------
    house : House
    intrinsics : CameraIntrinsics, optional
        Defaults to 640×480, HFOV 79°.
    depth_min_m, depth_max_m : float
        Valid depth range; depth outside it is reported as 0.0.
    """

    def __init__(
        self,
        house: House,
        *,
        intrinsics: CameraIntrinsics | None = None,
        depth_min_m: float = DEPTH_MIN_M,
        depth_max_m: float = DEPTH_MAX_M,
    ) -> None:
        check_instance(house, "house", House)
        self.house = house
        self.intrinsics = intrinsics or CameraIntrinsics.from_hfov()
        self.depth_min_m = check_positive(depth_min_m, "depth_min_m", allow_zero=True)
        self.depth_max_m = check_positive(depth_max_m, "depth_max_m")
        if self.depth_max_m <= self.depth_min_m:
            raise InputError("depth_max_m must exceed depth_min_m")
        self._ceiling_m = house.ceiling_height_m

        tints = {r.id: _ROOM_TINT.get(r.room_type, _DEFAULT_TINT) for r in house.rooms}
        # Wall pieces -------------------------------------------------------------------
        p0, p1, bot, top, col, inside = [], [], [], [], [], []
        rooms = {r.id: r for r in house.rooms}
        for w in house.walls:
            length = w.length_m
            if length < 1e-9:
                continue
            ux = (w.end_xy[0] - w.start_xy[0]) / length
            uy = (w.end_xy[1] - w.start_xy[1]) / length
            # Which side of the wall (along the normal (-uy, ux)) its room lies on: coincident
            # walls of two rooms then resolve to the one facing the camera.
            side = 0.0
            if w.room_id in rooms:
                mx = 0.5 * (w.start_xy[0] + w.end_xy[0]) - uy * 0.01
                my = 0.5 * (w.start_xy[1] + w.end_xy[1]) + ux * 0.01
                side = 1.0 if _inside_polygon(mx, my, rooms[w.room_id].polygon) else -1.0
            tint = (
                tints.get(w.room_id, _DEFAULT_TINT)[0]
                if w.room_id is not None
                else (_DEFAULT_TINT[0])
            )
            for s0, s1, b, t in w.pieces():
                p0.append((w.start_xy[0] + s0 * ux, w.start_xy[1] + s0 * uy))
                p1.append((w.start_xy[0] + s1 * ux, w.start_xy[1] + s1 * uy))
                bot.append(b)
                top.append(t)
                col.append(tint)
                inside.append(side)
        self._w_p0 = np.asarray(p0, dtype=np.float64).reshape(-1, 2)
        self._w_e = np.asarray(p1, dtype=np.float64).reshape(-1, 2) - self._w_p0
        self._w_bot = np.asarray(bot, dtype=np.float64)
        self._w_top = np.asarray(top, dtype=np.float64)
        self._w_col = np.asarray(col, dtype=np.float64).reshape(-1, 3)
        self._w_full = (self._w_bot <= 1e-6) & (self._w_top >= self._ceiling_m - 1e-6)
        self._w_inside = np.asarray(inside, dtype=np.float64)
        ln = np.hypot(self._w_e[:, 0], self._w_e[:, 1])
        self._w_n = (
            np.stack([-self._w_e[:, 1], self._w_e[:, 0]], axis=1) / np.maximum(ln, 1e-12)[:, None]
        )

        # Object boxes ------------------------------------------------------------------
        rows: list[tuple[float, ...]] = []
        for o in house.objects:
            color = label_color(o.label)
            for box in render_boxes(o):
                rows.append((*box, float(o.instance_id), *color))
        arr = np.asarray(rows, dtype=np.float64).reshape(-1, 11)
        self._b_c = arr[:, 0:2]
        self._b_cos = np.cos(arr[:, 2])
        self._b_sin = np.sin(arr[:, 2])
        self._b_h = arr[:, 3:5]
        self._b_z = arr[:, 5:7]
        self._b_id = arr[:, 7].astype(np.int32)
        self._b_col = arr[:, 8:11]
        self._b_rad = np.hypot(arr[:, 3], arr[:, 4])

        # Room colour lookup for the floor (0.1 m grid).
        self._floor_texture = self._make_floor_texture(tints)

    # ----------------------------------------------------------------------------------
    def _make_floor_texture(
        self, tints: dict[int, tuple[tuple[int, int, int], tuple[int, int, int]]]
    ) -> tuple[tuple[float, float], float, NDArray[np.uint8]]:
        """Top-view floor image (RGBA, 0.05 m per pixel): room-type colours, 0.5 m checker."""
        from skimage.draw import polygon as fill

        x0, y0, x1, y1 = self.house.bounds_xy
        res = 0.05
        gx, gy = x0 - 1.0, y0 - 1.0
        shape = (int(math.ceil((y1 - y0 + 2.0) / res)), int(math.ceil((x1 - x0 + 2.0) / res)))
        tex = np.zeros((*shape, 4), dtype=np.float64)
        tex[..., :3] = _DEFAULT_TINT[1]
        for room in self.house.rooms:
            p = np.asarray(room.polygon)
            rr, cc = fill((p[:, 1] - gy) / res - 0.5, (p[:, 0] - gx) / res - 0.5, shape=shape)
            tex[rr, cc, :3] = tints[room.id][1]
        yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]]
        checker = (
            np.floor((gx + (xx + 0.5) * res) * 2) + np.floor((gy + (yy + 0.5) * res) * 2)
        ) % 2
        tex[..., :3] *= (0.92 + 0.08 * checker)[..., None]
        # alpha marks floor that exists: inside the rooms (one texel of slack for the walls);
        # outside the house there is no floor, so a window or the front door shows nothing
        inside = np.zeros(shape, dtype=bool)
        for room in self.house.rooms:
            p = np.asarray(room.polygon)
            rr, cc = fill((p[:, 1] - gy) / res - 0.5, (p[:, 0] - gx) / res - 0.5, shape=shape)
            inside[rr, cc] = True
        from scipy.ndimage import binary_dilation

        inside = binary_dilation(inside, iterations=2)
        tex[..., 3] = np.where(inside, 255, 0)
        return ((gx, gy), res, np.ascontiguousarray(np.clip(tex, 0, 255).astype(np.uint8)))

    def render(self, camera2world: Pose3D) -> RenderedFrame:
        """Render the view of a camera with no roll.

        Parameters
        ----------
        camera2world : Pose3D
            Optical-frame camera pose (x right, y down, z forward), e.g. from
            :meth:`Pose3D.camera_from_base`. The image x axis must be horizontal (no roll);
            the pitch may be up to :data:`MAX_PITCH_RAD` either way. A level camera (pitch 0)
            is rendered directly; a pitched one is rendered level on a larger canvas and
            rotated into place with the homography ``K R K⁻¹`` (nearest pixel; depth
            rescaled to the pitched optical axis).

        Returns
        -------
        RenderedFrame
        """
        check_instance(camera2world, "camera2world", Pose3D)
        rot = camera2world.rotation
        if abs(rot[2, 0]) > 1e-6 or rot[2, 1] > -1e-6:
            raise InputError(
                "camera2world must have no roll and look no more than 90 degrees up or down: "
                f"the image x axis has world z component {rot[2, 0]:.3g} (want 0)"
            )
        pitch = math.atan2(-rot[2, 2], -rot[2, 1])  # > 0 looks down
        if abs(pitch) <= 1e-6:
            return self._render_level(camera2world, self.intrinsics)
        if abs(pitch) > MAX_PITCH_RAD:
            raise InputError(
                f"camera pitch must be within ±{math.degrees(MAX_PITCH_RAD):.0f} degrees; "
                f"got {math.degrees(pitch):.1f}"
            )
        return self._render_pitched(camera2world, pitch)

    def _render_pitched(self, camera2world: Pose3D, pitch: float) -> RenderedFrame:
        import cv2

        cam = self.intrinsics
        x, y, h = camera2world.position
        level = Pose3D.camera_from_base(x, y, camera2world.camera_yaw_rad, height_m=h)
        rel = level.rotation.T @ camera2world.rotation  # pitched optical -> level optical
        k = intrinsics_matrix(cam)
        k_inv = np.linalg.inv(k)
        w_img, h_img = cam.width, cam.height
        corners = np.array(
            [[0, 0, 1], [w_img - 1, 0, 1], [0, h_img - 1, 1], [w_img - 1, h_img - 1, 1]],
            dtype=np.float64,
        ).T
        src = k @ rel @ k_inv @ corners
        src = src[:2] / src[2]
        pad_u = int(math.ceil(max(0.0, -src[0].min(), src[0].max() - (w_img - 1)))) + 2
        pad_v = int(math.ceil(max(0.0, -src[1].min(), src[1].max() - (h_img - 1)))) + 2
        big = CameraIntrinsics(
            width=w_img + 2 * pad_u,
            height=h_img + 2 * pad_v,
            fx=cam.fx,
            fy=cam.fy,
            cx=cam.cx + pad_u,
            cy=cam.cy + pad_v,
        )
        frame = self._render_level(level, big)
        k_big = intrinsics_matrix(big)
        hom = k_big @ rel @ k_inv  # output pixel -> canvas pixel
        flags = cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP
        size = (w_img, h_img)
        rgb = cv2.warpPerspective(frame.rgb, hom, size, flags=flags)
        depth_level = cv2.warpPerspective(frame.depth, hom, size, flags=flags)
        ids = cv2.warpPerspective(frame.instance_ids.view(np.float32), hom, size, flags=flags).view(
            np.int32
        )
        xn, yn = pixel_rays(cam)
        rz = rel[2, 0] * xn[None, :] + rel[2, 1] * yn[:, None] + rel[2, 2]
        depth = (depth_level / rz).astype(np.float32)
        valid = (depth >= self.depth_min_m) & (depth <= self.depth_max_m) & (depth_level > 0)
        depth = np.where(valid, depth, np.float32(0.0))
        return RenderedFrame(
            rgb=np.ascontiguousarray(rgb, dtype=np.uint8),
            depth=depth,
            instance_ids=np.ascontiguousarray(ids, dtype=np.int32),
        )

    def _walls_in_view(
        self,
        origin: NDArray[np.float64],
        fwd: NDArray[np.float64],
        right: NDArray[np.float64],
        t_half: float,
    ) -> NDArray[np.intp]:
        """Indices (in order) of the wall pieces a ray of the image may hit.

        A ray hits at ``along > 0`` with ``|across| <= t_half · along`` (camera axes ``fwd``,
        ``right``; ``t_half`` the largest ``|x / z|`` of the image). A piece whose two ends lie
        more than 1 mm outside the same one of these half-planes (behind the camera, beyond
        the left or the right image edge) cannot be hit, so leaving it out changes no pixel.
        """
        rel0 = self._w_p0 - origin
        rel1 = rel0 + self._w_e
        a0, a1 = rel0 @ fwd, rel1 @ fwd
        c0, c1 = rel0 @ right, rel1 @ right
        m = 1e-3 * (1.0 + t_half)
        out = ((a0 < -m) & (a1 < -m)) | ((t_half * a0 - c0 < -m) & (t_half * a1 - c1 < -m))
        out |= (t_half * a0 + c0 < -m) & (t_half * a1 + c1 < -m)
        return np.flatnonzero(~out)

    def _render_level(self, camera2world: Pose3D, cam: CameraIntrinsics) -> RenderedFrame:
        rot = camera2world.rotation
        h_img, w_img = cam.height, cam.width
        xn_all, yn = pixel_rays(cam)
        cx, cy, cam_h = camera2world.position
        if not 0.0 < cam_h < self._ceiling_m:
            raise InputError(
                f"camera height must lie between the floor and the ceiling ({self._ceiling_m} m); "
                f"got {cam_h}"
            )
        fwd = rot[:2, 2]
        right = rot[:2, 0]
        dirs = fwd[None, :] + xn_all[:, None] * right[None, :]  # (W, 2), depth-parametrised
        origin = np.array([cx, cy])
        fy, vc = cam.fy, cam.cy

        # Background planes per row.
        with np.errstate(divide="ignore"):
            plane = np.where(
                yn > 0, cam_h / yn, np.where(yn < 0, (self._ceiling_m - cam_h) / -yn, np.inf)
            )

        # Walls -------------------------------------------------------------------------
        z_stop = np.full(w_img, np.inf)
        stop_col = np.zeros((w_img, 3))
        spans_u: list[NDArray[np.int64]] = []
        spans_z: list[NDArray[np.float64]] = []
        spans_b: list[NDArray[np.float64]] = []
        spans_t: list[NDArray[np.float64]] = []
        spans_col: list[NDArray[np.float64]] = []
        spans_id: list[NDArray[np.int32]] = []
        t_half = float(np.max(np.abs(xn_all)))
        k_in = self._walls_in_view(origin, fwd, right, t_half)
        if len(self._w_p0) and not k_in.size:
            stop_col = np.tile(np.asarray(_CEILING, dtype=np.float64), (w_img, 1))
        if k_in.size:
            w_n, w_full, w_inside = self._w_n[k_in], self._w_full[k_in], self._w_inside[k_in]
            w_col, w_bot, w_top = self._w_col[k_in], self._w_bot[k_in], self._w_top[k_in]
            # Ray u: origin + z * (fwd + xn_u * right); wall k: p0_k + s * e_k. With 2-D
            # cross products every (u, k) term is a_k + xn_u * b_k.
            rel = self._w_p0[k_in] - origin  # (K, 2)
            e = self._w_e[k_in]
            xn = xn_all[:, None]
            z_num = rel[:, 0] * e[:, 1] - rel[:, 1] * e[:, 0]
            denom = (fwd[0] * e[:, 1] - fwd[1] * e[:, 0]) + xn * (
                right[0] * e[:, 1] - right[1] * e[:, 0]
            )
            s_num = (rel[:, 0] * fwd[1] - rel[:, 1] * fwd[0]) + xn * (
                rel[:, 0] * right[1] - rel[:, 1] * right[0]
            )
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = 1.0 / denom
                z = z_num * inv
                s = s_num * inv
            hit = (z > _EPS) & (s >= -1e-9) & (s <= 1 + 1e-9) & (np.abs(denom) > 1e-12)
            # 0.1 mm farther for walls seen from the back, so that the face of the camera's
            # room wins over a coincident wall of the next room
            cam_side = np.sign(-(rel[:, 0] * w_n[:, 0] + rel[:, 1] * w_n[:, 1]))
            z = z + 1e-4 * ((cam_side != w_inside) & (w_inside != 0))
            zf = np.where(hit & w_full, z, np.inf)
            k_stop = np.argmin(zf, axis=1)
            cols = np.arange(w_img)
            z_stop = zf[cols, k_stop]
            unit = dirs / np.hypot(dirs[:, 0], dirs[:, 1])[:, None]
            n_stop = w_n[k_stop]
            shade_stop = 0.6 + 0.4 * np.abs(unit[:, 0] * n_stop[:, 0] + unit[:, 1] * n_stop[:, 1])
            stop_col = w_col[k_stop] * shade_stop[:, None]
            stop_col[~np.isfinite(z_stop)] = _CEILING
            part = hit & ~w_full & (z < z_stop[:, None])
            uu, kk = np.nonzero(part)
            n_part = w_n[kk]
            shade_part = 0.6 + 0.4 * np.abs(unit[uu, 0] * n_part[:, 0] + unit[uu, 1] * n_part[:, 1])
            spans_u.append(uu)
            spans_z.append(z[uu, kk])
            spans_b.append(w_bot[kk])
            spans_t.append(w_top[kk])
            spans_col.append(w_col[kk] * shade_part[:, None])
            spans_id.append(np.zeros(len(uu), dtype=np.int32))

        # Boxes -------------------------------------------------------------------------
        hz_u, hz_h, hz_lo, hz_hi, hz_col, hz_id = [], [], [], [], [], []
        if len(self._b_id):
            vc_ = self._b_c - origin
            along = vc_ @ fwd
            across = vc_ @ right
            norm = math.sqrt(1 + t_half * t_half)
            keep = (along >= -self._b_rad) & (
                (np.abs(across) - along * t_half) / norm <= self._b_rad
            )
            idx = np.nonzero(keep)[0]
            if idx.size:
                cs, sn = self._b_cos[idx], self._b_sin[idx]
                # ray origin and direction in each box frame
                ox = -(vc_[idx, 0] * cs + vc_[idx, 1] * sn)
                oy = vc_[idx, 0] * sn - vc_[idx, 1] * cs
                dx = dirs[:, 0:1] * cs[None, :] + dirs[:, 1:2] * sn[None, :]
                dy = -dirs[:, 0:1] * sn[None, :] + dirs[:, 1:2] * cs[None, :]
                hx, hy = self._b_h[idx, 0], self._b_h[idx, 1]
                with np.errstate(divide="ignore", invalid="ignore"):
                    inv_x = 1.0 / np.where(np.abs(dx) < 1e-12, 1e-12, dx)
                    inv_y = 1.0 / np.where(np.abs(dy) < 1e-12, 1e-12, dy)
                tx1 = (-hx - ox) * inv_x
                tx2 = (hx - ox) * inv_x
                ty1 = (-hy - oy) * inv_y
                ty2 = (hy - oy) * inv_y
                txn, txf = np.minimum(tx1, tx2), np.maximum(tx1, tx2)
                tyn, tyf = np.minimum(ty1, ty2), np.maximum(ty1, ty2)
                t_near = np.maximum(txn, tyn)
                t_far = np.minimum(txf, tyf)
                hit = (t_near < t_far) & (t_far > _EPS) & (t_near < z_stop[:, None])
                uu, jj = np.nonzero(hit)
                if uu.size:
                    bi = idx[jj]
                    tn = t_near[uu, jj]
                    tf = np.minimum(t_far[uu, jj], z_stop[uu])
                    zb, zt = self._b_z[bi, 0], self._b_z[bi, 1]
                    col = self._b_col[bi]
                    ids = self._b_id[bi]
                    x_face = txn[uu, jj] >= tyn[uu, jj]
                    dd = np.where(x_face, dx[uu, jj], dy[uu, jj])
                    dn = np.hypot(dirs[uu, 0], dirs[uu, 1])
                    shade = 0.55 + 0.45 * np.abs(dd) / dn
                    front = tn > _EPS
                    spans_u.append(uu[front])
                    spans_z.append(tn[front])
                    spans_b.append(zb[front])
                    spans_t.append(zt[front])
                    spans_col.append(col[front] * shade[front][:, None])
                    spans_id.append(ids[front])
                    tn_c = np.maximum(tn, 1e-3)
                    above = zt < cam_h  # top face seen from above
                    below = zb > cam_h  # bottom face seen from below
                    for sel, hgt, lo_t, hi_t, sh in (
                        (above, zt, tf, tn_c, 1.0),
                        (below, zb, tn_c, tf, 0.5),
                    ):
                        if not sel.any():
                            continue
                        hh = hgt[sel]
                        hz_u.append(uu[sel])
                        hz_h.append(hh)
                        hz_lo.append(vc + fy * (cam_h - hh) / lo_t[sel])
                        hz_hi.append(vc + fy * (cam_h - hh) / hi_t[sel])
                        hz_col.append(col[sel] * sh)
                        hz_id.append(ids[sel])

        # Vertical spans -> row ranges.
        u_v = np.concatenate(spans_u) if spans_u else np.zeros(0, np.int64)
        z_v = np.concatenate(spans_z) if spans_z else np.zeros(0)
        b_v = np.concatenate(spans_b) if spans_b else np.zeros(0)
        t_v = np.concatenate(spans_t) if spans_t else np.zeros(0)
        lo_v = vc + fy * (cam_h - t_v) / z_v
        hi_v = vc + fy * (cam_h - b_v) / z_v
        u_h = np.concatenate(hz_u) if hz_u else np.zeros(0, np.int64)
        h_h = np.concatenate(hz_h) if hz_h else np.zeros(0)
        lo_h = np.concatenate(hz_lo) if hz_lo else np.zeros(0)
        hi_h = np.concatenate(hz_hi) if hz_hi else np.zeros(0)

        n_bg = 2 + w_img  # 0 ceiling, 1 floor, 2 + u: the stopping wall of column u
        n_v = len(u_v)
        table_col = np.concatenate(
            [
                np.asarray([_CEILING, (0.0, 0.0, 0.0)], dtype=np.float64),
                stop_col,
                *spans_col,
                *hz_col,
            ]
        )
        rgba_u8 = np.zeros((len(table_col), 4), dtype=np.uint8)
        rgba_u8[:, :3] = np.clip(table_col, 0, 255)
        rgba_u8[:, 3] = 255
        table_rgba = rgba_u8.view(np.uint32).reshape(-1)
        table_id = np.concatenate([np.zeros(n_bg, np.int32), *spans_id, *hz_id])

        # Background keys: packed (float32 depth bits << 32 | surface index); the minimum of
        # two keys is the nearer surface.
        row_key = _pack(plane, np.where(yn > 0, 1, 0))
        col_key = _pack(z_stop, 2 + np.arange(w_img))
        keys = np.minimum(row_key[:, None], col_key[None, :]).ravel()

        # Expand spans to pixels.
        lo_all = np.concatenate([lo_v, lo_h])
        hi_all = np.concatenate([hi_v, hi_h])
        u_all = np.concatenate([u_v, u_h]).astype(np.int64)
        with np.errstate(invalid="ignore"):
            v0 = np.clip(np.ceil(lo_all), 0, h_img).astype(np.int64)
            v1 = np.clip(np.floor(hi_all) + 1, 0, h_img).astype(np.int64)
        lengths = np.maximum(v1 - v0, 0)
        total = int(lengths.sum())
        if total:
            span = np.repeat(np.arange(len(lengths)), lengths)
            first = np.cumsum(lengths) - lengths
            rows = np.arange(total) - np.repeat(first - v0, lengths)
            pix = rows * w_img + np.repeat(u_all, lengths)
            # per-span depth numerator and per-row divisor: vertical faces z / 1,
            # horizontal faces (cam_h - h) / yn
            num = np.concatenate([z_v, cam_h - h_h])
            depth_px = np.repeat(num, lengths)
            n_vpix = int(lengths[:n_v].sum())
            with np.errstate(divide="ignore", invalid="ignore"):
                depth_px[n_vpix:] /= yn[rows[n_vpix:]]
            k = _pack(depth_px, span + n_bg)
            if n_vpix < total:
                k[n_vpix:][~(depth_px[n_vpix:] > 0)] = np.iinfo(np.int64).max
            np.minimum.at(keys, pix, k)

        # Little-endian int64 -> (low word = surface index, high word = float32 depth bits).
        # The surface index is taken as intp (masking the low word), so the two table
        # look-ups below need no index conversion.
        winner = np.bitwise_and(keys, np.int64(0xFFFFFFFF)).reshape(h_img, w_img)
        depth_bits = np.ascontiguousarray(keys.view(np.int32).reshape(h_img, w_img, 2)[..., 1])
        depth: NDArray[np.float32] = depth_bits.view(np.float32)
        rgba = np.take(table_rgba, winner)
        horizon = min(h_img, max(0, math.floor(vc) + 1))  # floor pixels lie below this row
        if horizon < h_img:
            low = rgba[horizon:]
            floor_low = winner[horizon:] == 1
            np.copyto(low, self._floor_image(camera2world, cam, horizon), where=floor_low)
            outside = floor_low & ((low >> np.uint32(24)) == 0)
            if outside.any():
                # no floor outside the house: nothing is seen there
                low[outside] = np.uint32(0xFF000000)
                depth[horizon:][outside] = 0.0
        import cv2

        rgb: NDArray[np.uint8] = np.asarray(
            cv2.cvtColor(rgba.view(np.uint8).reshape(h_img, w_img, 4), cv2.COLOR_RGBA2RGB),
            dtype=np.uint8,
        )
        ids = np.take(table_id, winner)
        valid = (depth >= self.depth_min_m) & (depth <= self.depth_max_m)
        # ``depth`` is this frame's own copy of the key words: out-of-range pixels are zeroed
        # in place
        np.copyto(depth, np.float32(0.0), where=np.logical_not(valid, out=valid))
        return RenderedFrame(rgb=rgb, depth=depth, instance_ids=ids)

    def _floor_image(
        self, camera2world: Pose3D, cam: CameraIntrinsics, first_row: int
    ) -> NDArray[np.uint32]:
        """Rows ``first_row:`` of the floor texture seen through the camera (a homography
        warp), packed RGBA."""
        import cv2

        (gx, gy), res, texture = self._floor_texture
        rot = camera2world.rotation
        ox, oy, h = camera2world.position
        f, r = rot[:2, 2], rot[:2, 0]
        # Image (u, v, 1) -> homogeneous floor point (X w, Y w, w) with w = (v - cy) / fy.
        m = np.array(
            [
                [
                    h * r[0] / cam.fx,
                    ox / cam.fy,
                    h * f[0] - h * r[0] * cam.cx / cam.fx - ox * cam.cy / cam.fy,
                ],
                [
                    h * r[1] / cam.fx,
                    oy / cam.fy,
                    h * f[1] - h * r[1] * cam.cx / cam.fx - oy * cam.cy / cam.fy,
                ],
                [0.0, 1.0 / cam.fy, -cam.cy / cam.fy],
            ]
        )
        to_tex = np.array([[1 / res, 0, -gx / res - 0.5], [0, 1 / res, -gy / res - 0.5], [0, 0, 1]])
        shift = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, float(first_row)], [0.0, 0.0, 1.0]])
        rows = cam.height - first_row
        warped = cv2.warpPerspective(
            texture,
            to_tex @ m @ shift,
            (cam.width, rows),
            flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
        out: NDArray[np.uint32] = warped.view(np.uint32).reshape(rows, cam.width)
        return out
