"""Renderer: analytic depth (to 1 cm), occlusion, floor under tables, pixel alignment."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_helpers import box_house, obj, two_rooms

from strive.core import CameraIntrinsics, Pose3D
from strive.core.errors import InputError, InputTypeError
from strive.sim.procedural import generate_house
from strive.sim.render import Renderer, label_color, render_boxes
from strive.sim.world import ground_truth_map

CAM = CameraIntrinsics.from_hfov()
H_CAM = 0.88


def row_for(height_m: float, depth_m: float) -> int:
    """The image row whose ray is at ``height_m`` at depth ``depth_m`` (nearest)."""
    return round(CAM.cy + CAM.fy * (H_CAM - height_m) / depth_m)


def test_wall_at_known_distance() -> None:
    r = Renderer(box_house(6.0, 4.0))
    f = r.render(Pose3D.camera_from_base(2.0, 2.0, 0.0))
    # wall x = 6 is 4 m ahead: every pixel of the middle row that meets it reads 4.0 m
    xn = (np.arange(640) - CAM.cx) / CAM.fx
    cols = np.abs(xn * 4.0) < 1.9
    assert np.allclose(f.depth[240, cols], 4.0, atol=0.01)
    assert (f.instance_ids == 0).all()
    assert f.rgb.dtype == np.uint8
    assert f.depth.dtype == np.float32
    assert f.instance_ids.dtype == np.int32


def test_floor_depth_is_analytic() -> None:
    f = Renderer(box_house(6.0, 4.0)).render(Pose3D.camera_from_base(2.0, 2.0, 0.0))
    rows = np.arange(340, 480)
    yn = (rows - CAM.cy) / CAM.fy
    assert np.allclose(f.depth[rows, 320], H_CAM / yn, atol=0.01)


def test_box_occludes_wall() -> None:
    box = obj(7, "Dresser", (3.25, 2.0, 0.5), (0.5, 1.0, 1.0))
    f = Renderer(box_house(5.0, 4.0, objects=(box,))).render(Pose3D.camera_from_base(1.0, 2.0, 0.0))
    v_box = row_for(0.5, 2.0)
    assert f.instance_ids[v_box, 320] == 7
    assert f.depth[v_box, 320] == pytest.approx(2.0, abs=0.01)
    v_wall = row_for(1.5, 4.0)  # above the box: the wall behind, 4 m away
    assert f.instance_ids[v_wall, 320] == 0
    assert f.depth[v_wall, 320] == pytest.approx(4.0, abs=0.01)
    # the box covers the columns of its 1 m width at 2 m: |xn| < 0.25
    xn = (np.arange(640) - CAM.cx) / CAM.fx
    assert (f.instance_ids[v_box, np.abs(xn) < 0.24] == 7).all()
    assert (f.instance_ids[v_box, np.abs(xn) > 0.26] == 0).all()


def test_floor_visible_under_a_table() -> None:
    table = obj(3, "DiningTable", (3.0, 2.0, 0.375), (1.0, 1.0, 0.75))
    f = Renderer(box_house(5.0, 4.0, objects=(table,))).render(
        Pose3D.camera_from_base(1.0, 2.0, 0.0)
    )
    v = 354  # floor point 3.0 m ahead, under the table top
    yn = (v - CAM.cy) / CAM.fy
    assert f.instance_ids[v, 320] == 0
    assert f.depth[v, 320] == pytest.approx(H_CAM / yn, abs=0.01)
    # the edge of the slab (0.70-0.75 m) at the table's front (x = 2.5, 1.5 m away)
    v_slab = row_for(0.725, 1.5)
    assert f.instance_ids[v_slab, 320] == 3
    assert f.depth[v_slab, 320] == pytest.approx(1.5, abs=0.01)
    # the top face is seen from above: its depth follows the row
    v_top = row_for(0.75, 2.0)
    assert f.instance_ids[v_top, 320] == 3
    assert f.depth[v_top, 320] == pytest.approx(0.13 / ((v_top - CAM.cy) / CAM.fy), abs=0.01)


def test_wall_mounted_tv_floats_and_book_on_shelf() -> None:
    tv = obj(4, "Television", (3.95, 2.0, 1.6), (0.1, 1.0, 0.6), yaw_rad=math.pi)
    f = Renderer(box_house(4.0, 4.0, objects=(tv,))).render(Pose3D.camera_from_base(1.0, 2.0, 0.0))
    assert f.instance_ids[row_for(1.6, 2.9), 320] == 4
    assert f.depth[row_for(1.6, 2.9), 320] == pytest.approx(2.9, abs=0.01)
    assert f.instance_ids[row_for(1.0, 3.0), 320] == 0  # wall below the TV
    assert f.depth[row_for(1.0, 3.0), 320] == pytest.approx(3.0, abs=0.01)

    shelf = obj(5, "ShelvingUnit", (3.0, 2.0, 0.8), (0.4, 1.0, 1.6), yaw_rad=math.pi)
    tops = [b[6] for b in render_boxes(shelf)[3:]]
    book = obj(6, "Book", (3.0, 2.0, tops[1] + 0.02), (0.25, 0.2, 0.04))
    f = Renderer(box_house(4.0, 4.0, objects=(shelf, book))).render(
        Pose3D.camera_from_base(1.3, 2.0, 0.0)
    )
    assert (f.instance_ids == 6).sum() > 20
    assert (f.instance_ids == 5).sum() > 1000


def test_view_through_a_door() -> None:
    f = Renderer(two_rooms()).render(Pose3D.camera_from_base(2.0, 2.0, 0.0))
    assert f.depth[240, 320] == 0.0  # the far wall is 6 m away: beyond depth_max
    assert f.depth[2, 320] == pytest.approx(2.0, abs=0.01)  # the lintel above the door
    closed = Renderer(two_rooms(door=False)).render(Pose3D.camera_from_base(2.0, 2.0, 0.0))
    assert closed.depth[240, 320] == pytest.approx(2.0, abs=0.01)


@settings(max_examples=40)
@given(
    w=st.floats(2.0, 9.0),
    d=st.floats(2.0, 9.0),
    fx=st.floats(0.05, 0.95),
    fy=st.floats(0.05, 0.95),
    yaw=st.floats(-math.pi, math.pi),
)
def test_centre_depth_matches_ray_box_exit(
    w: float, d: float, fx: float, fy: float, yaw: float
) -> None:
    x, y = fx * w, fy * d
    f = Renderer(box_house(w, d)).render(Pose3D.camera_from_base(x, y, yaw))
    c, s = math.cos(yaw), math.sin(yaw)
    ts = []
    if abs(c) > 1e-9:
        ts.append(((w if c > 0 else 0.0) - x) / c)
    if abs(s) > 1e-9:
        ts.append(((d if s > 0 else 0.0) - y) / s)
    expected = min(ts)
    got = float(f.depth[240, 320])
    if 0.5 + 0.01 < expected < 5.0 - 0.01:
        assert got == pytest.approx(expected, abs=0.01)
    elif expected > 5.01 or expected < 0.49:
        assert got == 0.0


def test_pixels_are_aligned_with_objects() -> None:
    house = generate_house(n_rooms=4, rng=np.random.default_rng(5))
    gt = ground_truth_map(house)
    renderer = Renderer(house)
    cells = np.argwhere(gt.traversable)
    rng = np.random.default_rng(0)
    seen = 0
    for c in cells[rng.choice(len(cells), 12, replace=False)]:
        x = gt.spec.origin_xy[0] + (c[1] + 0.5) * gt.spec.resolution_m
        y = gt.spec.origin_xy[1] + (c[0] + 0.5) * gt.spec.resolution_m
        pose = Pose3D.camera_from_base(x, y, float(rng.uniform(-math.pi, math.pi)))
        f = renderer.render(pose)
        vv, uu = np.nonzero((f.instance_ids > 0) & (f.depth > 0))
        if vv.size == 0:
            continue
        seen += 1
        rays = np.stack([(uu - CAM.cx) / CAM.fx, (vv - CAM.cy) / CAM.fy, np.ones(vv.size)], axis=1)
        pts = pose.transform_points(rays * f.depth[vv, uu, None])
        for k in np.unique(f.instance_ids[vv, uu]):
            o = house.object(int(k))
            sel = f.instance_ids[vv, uu] == k
            rel = pts[sel, :2] - np.asarray(o.center[:2])
            ca, sa = math.cos(o.yaw_rad), math.sin(o.yaw_rad)
            lx = rel[:, 0] * ca + rel[:, 1] * sa
            ly = -rel[:, 0] * sa + rel[:, 1] * ca
            z0, z1 = o.z_range_m
            assert (np.abs(lx) <= o.size[0] / 2 + 0.02).all()
            assert (np.abs(ly) <= o.size[1] / 2 + 0.02).all()
            assert ((pts[sel, 2] >= z0 - 0.02) & (pts[sel, 2] <= z1 + 0.02)).all()
            # RGB is a shade of the label colour at the same pixels
            base = np.asarray(label_color(o.label), dtype=np.float64)
            rgb = f.rgb[vv[sel], uu[sel]].astype(np.float64)
            ratio = rgb.sum(axis=1) / max(base.sum(), 1.0)
            assert ((ratio > 0.45) & (ratio < 1.02)).all()
    assert seen >= 3


def test_renderer_rejects_bad_cameras() -> None:
    r = Renderer(box_house())
    with pytest.raises(InputError, match="camera height"):
        r.render(Pose3D.camera_from_base(2.0, 2.0, 0.0, height_m=3.5))
    with pytest.raises(InputTypeError, match="must be a Pose3D"):
        r.render("pose")  # type: ignore[arg-type]
    with pytest.raises(InputTypeError, match="must be a House"):
        Renderer("house")  # type: ignore[arg-type]


def test_small_intrinsics_and_render_is_pure() -> None:
    cam = CameraIntrinsics.from_hfov(width=64, height=48)
    house = box_house()
    r = Renderer(house, intrinsics=cam)
    pose = Pose3D.camera_from_base(2.0, 2.0, 0.3)
    a, b = r.render(pose), r.render(pose)
    assert a.rgb.shape == (48, 64, 3)
    assert np.array_equal(a.depth, b.depth)
    assert np.array_equal(a.rgb, b.rgb)


def test_render_benchmark_quick() -> None:
    from strive.bench.render import run

    entry = run(quick=True)
    assert entry["frame"] == "640x480"
    assert entry["rooms"] == 10
    assert entry["median_ms"] > 0
    assert entry["p95_ms"] >= entry["median_ms"]
    assert entry["objects"] > 0


def test_coincident_walls_show_the_camera_rooms_face() -> None:
    from dataclasses import replace

    from strive.sim.house import Wall
    from strive.sim.render import _ROOM_TINT

    base = two_rooms(door=False)
    walls = tuple(w for w in base.walls if w.start_xy != (4.0, 0.0) or w.end_xy != (4.0, 4.0))
    # the kitchen's face first and longer, so that neither order nor rounding picks the face
    walls = (
        Wall((4, 7.3), (4, -0.7), 2.7, room_id=1),
        Wall((4, 0), (4, 4), 2.7, room_id=0),
        *walls,
    )
    house = replace(base, walls=walls)
    for x, yaw, room_type in ((2.0, 0.0, "LivingRoom"), (6.0, math.pi, "Kitchen")):
        f = Renderer(house).render(Pose3D.camera_from_base(x, 2.0, yaw))
        rgb = f.rgb[240, 200:440].astype(np.float64)
        hue = rgb / rgb.sum(axis=1, keepdims=True)
        tint = np.asarray(_ROOM_TINT[room_type][0], dtype=np.float64)
        assert np.abs(hue - tint / tint.sum()).max() < 0.004


@pytest.mark.parametrize("pitch", [0.2, -0.15])
def test_small_pitch_matches_geometry(pitch: float) -> None:
    box = obj(7, "Dresser", (3.25, 2.0, 0.5), (0.5, 1.0, 1.0))
    r = Renderer(box_house(6.0, 4.0, objects=(box,)))
    pose = Pose3D.camera_from_base(2.0, 2.0, 0.0, pitch_rad=pitch)
    f = r.render(pose)
    rot = pose.rotation
    vv, uu = np.mgrid[0:480, 0:640]
    rays = np.stack([(uu - CAM.cx) / CAM.fx, (vv - CAM.cy) / CAM.fy, np.ones_like(uu, float)], -1)
    d = rays @ rot.T  # world directions, optical depth 1
    with np.errstate(divide="ignore", invalid="ignore"):
        t_wall = (6.0 - 2.0) / d[..., 0]
        t_floor = np.where(d[..., 2] < 0, H_CAM / -d[..., 2], np.inf)
        hit_z = H_CAM + t_wall * d[..., 2]
        y_wall = 2.0 + t_wall * d[..., 1]
    wall = (hit_z > 0.05) & (hit_z < 2.6) & (np.abs(y_wall - 2.0) < 1.9) & (f.instance_ids == 0)
    wall &= (t_wall < t_floor) & (t_wall < 5.0)
    assert wall.sum() > 1000
    assert np.allclose(f.depth[wall], t_wall[wall], atol=0.01)
    with np.errstate(invalid="ignore"):
        fx_ = 2.0 + t_floor * d[..., 0]
        fy_ = 2.0 + t_floor * d[..., 1]
    inside = (fx_ > 0.05) & (fx_ < 5.95) & (fy_ > 0.05) & (fy_ < 3.95)
    floor = inside & (t_floor < 4.5) & (f.instance_ids == 0) & (t_floor > 0.6)
    if pitch > 0:
        assert floor.sum() > 1000
    assert np.allclose(f.depth[floor], t_floor[floor], atol=0.03)
    assert (f.instance_ids == 7).sum() > 500
    assert f.rgb.shape == (480, 640, 3)
    assert f.instance_ids.dtype == np.int32


def test_pitch_limits() -> None:
    r = Renderer(box_house())
    with pytest.raises(InputError, match="pitch must be within"):
        r.render(Pose3D.camera_from_base(2.0, 2.0, 0.0, pitch_rad=0.8))
    rolled = Pose3D.camera_from_base(2.0, 2.0, 0.0).compose(
        Pose3D.from_rotation_translation(
            [[math.cos(0.1), -math.sin(0.1), 0], [math.sin(0.1), math.cos(0.1), 0], [0, 0, 1]],
            [0, 0, 0],
        )
    )
    with pytest.raises(InputError, match="no roll"):
        r.render(rolled)
