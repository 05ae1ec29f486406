"""The float32 map update against a plain float64 integration of the same frame.

``_reference`` below is the map's definition written the slow, obvious way: float64 world
points from :func:`strive.geometry.depth_to_points`, one loop-free pass per evidence grid and
``np.arctan2`` per point for the carving bins. The fast path (cached tilt rays, float32, one
flat cell index, per-column carving for a level camera) must agree with it: counts within 1,
and only the few cells whose points lie within float32 rounding of a cell or azimuth-bin edge
may differ.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from strive.bench.mapping import analytic_room_depth
from strive.core import CameraIntrinsics, GridSpec, Observation, Pose3D
from strive.geometry import depth_to_points
from strive.mapping import MapConfig, OccupancyMap


def _reference(obs: Observation, cfg: MapConfig, spec: GridSpec) -> dict[str, NDArray[Any]]:
    """Evidence of one frame integrated into an empty map of grid ``spec``, in float64."""
    s = cfg.pixel_stride
    pts = depth_to_points(
        obs.depth,
        obs.intrinsics,
        obs.camera2world,
        depth_min_m=cfg.depth_min_m,
        depth_max_m=cfg.depth_max_m,
        stride=s,
    )
    pts = pts[pts[:, 2] >= cfg.floor_min_z_m]
    res = spec.resolution_m
    h, w = spec.shape
    col = np.floor((pts[:, 0] - spec.origin_xy[0]) / res).astype(int)
    row = np.floor((pts[:, 1] - spec.origin_xy[1]) / res).astype(int)
    z = pts[:, 2]
    band = (z >= cfg.obstacle_min_z_m) & (z <= cfg.obstacle_max_z_m)
    floor = z < cfg.obstacle_min_z_m
    obstacle_hits = np.zeros((h, w), int)
    np.add.at(obstacle_hits, (row[band], col[band]), 1)
    floor_hits = np.zeros((h, w), int)
    np.add.at(floor_hits, (row[floor], col[floor]), 1)
    in_wall = (z >= cfg.wall_min_z_m) & (z < cfg.wall_max_z_m)
    hb = np.minimum(
        ((z[in_wall] - cfg.wall_min_z_m) / cfg.wall_bin_m).astype(int), cfg.n_wall_bins - 1
    )
    wall_bins = np.zeros((h, w, 32), bool)
    wall_bins[row[in_wall], col[in_wall], hb] = True
    height = np.full((h, w), -np.inf)
    np.maximum.at(height, (row, col), z)
    height[np.isneginf(height)] = np.nan
    # carving: per azimuth bin (two sampled columns wide) around the camera, up to the nearest
    # obstacle point or else the farthest low point
    cam = obs.camera2world.position
    k = obs.intrinsics
    bin_w = k.hfov_rad / max(8, k.width // (2 * s))
    n_bins = math.ceil(2 * math.pi / bin_w)
    low = band | floor
    dx, dy = pts[low, 0] - cam[0], pts[low, 1] - cam[1]
    rng = np.hypot(dx, dy)
    bins = ((np.arctan2(dy, dx) + math.pi) / bin_w).astype(int) % n_bins
    far = np.zeros(n_bins)
    np.maximum.at(far, bins, rng)
    near = np.full(n_bins, np.inf)
    np.minimum.at(near, bins[band[low]], rng[band[low]])
    limit = np.minimum(far, near - 0.5 * res)
    cy = spec.origin_xy[1] + (np.arange(h) + 0.5) * res - cam[1]
    cx = spec.origin_xy[0] + (np.arange(w) + 0.5) * res - cam[0]
    gx, gy = np.meshgrid(cx, cy)
    cell_bin = ((np.arctan2(gy, gx) + math.pi) / bin_w).astype(int) % n_bins
    carved = (np.hypot(gx, gy) <= limit[cell_bin]) if low.any() else np.zeros((h, w), bool)
    # the robot's footprint
    rad = math.ceil(cfg.agent_radius_m / res)
    yy, xx = np.mgrid[-rad : rad + 1, -rad : rad + 1]
    disc = np.hypot(yy, xx) * res <= cfg.agent_radius_m + 1e-9
    r_c = math.floor((cam[1] - spec.origin_xy[1]) / res)
    c_c = math.floor((cam[0] - spec.origin_xy[0]) / res)
    carved[r_c - rad : r_c + rad + 1, c_c - rad : c_c + rad + 1] |= disc
    observed = carved | (floor_hits > 0) | (obstacle_hits > 0)
    return {
        "obstacle_hits": obstacle_hits,
        "floor_hits": floor_hits,
        "wall_evidence": wall_bins.sum(axis=2) / cfg.n_wall_bins,
        "height_max_m": height,
        "observed": observed,
        "n_points": np.array(len(pts)),
    }


def _random_frame(
    seed: int, *, pitch_rad: float, scene: str = "rough", roll_rad: float = 0.0
) -> Observation:
    """A random frame with some invalid pixels and a random pose.

    ``rough``: smooth random depth plus speckle. ``room``: the analytic room (floor, walls, a
    box) plus depth noise, its front wall near (no floor seen before it) or far.
    """
    rng = np.random.default_rng(seed)
    cam = CameraIntrinsics.from_hfov(width=160, height=120, hfov_rad=math.radians(79.0))
    if scene == "room":
        depth = analytic_room_depth(
            cam,
            # nearer than 1.1 m the floor before the wall is below the field of view
            wall_ahead_m=(0.8, 1.0, 3.5)[seed % 3] + float(rng.uniform(0.0, 0.2)),
            half_width_m=float(rng.uniform(0.6, 2.5)),
        ).astype(np.float64)
        depth += rng.normal(0, 0.01, depth.shape)
    else:
        v, u = np.mgrid[0:120, 0:160]
        depth = 2.5 + 1.5 * np.sin(u / 17.0 + seed) * np.cos(v / 23.0)
        depth += rng.normal(0, 0.3, depth.shape)
    depth[rng.random((120, 160)) < 0.05] = np.nan
    depth[rng.random((120, 160)) < 0.02] = 7.0  # beyond the depth range
    pose = Pose3D.camera_from_base(
        float(rng.uniform(-3, 3)),
        float(rng.uniform(-3, 3)),
        float(rng.uniform(-math.pi, math.pi)),
        pitch_rad=pitch_rad,
    )
    if roll_rad:
        # roll about the optical axis (a tilted mount): azimuths vary along image columns
        c, s = math.cos(roll_rad), math.sin(roll_rad)
        roll = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        pose = Pose3D.from_rotation_translation(pose.rotation @ roll, pose.position)
    return Observation(
        rgb=np.zeros((120, 160, 3), np.uint8),
        depth=depth.astype(np.float32),
        camera2world=pose,
        intrinsics=cam,
    )


@pytest.mark.parametrize("stride", [1, 2])
@pytest.mark.parametrize(
    ("pitch_rad", "roll_rad"), [(0.0, 0.0), (-0.15, 0.0), (0.3, 0.0), (0.1, 0.2)]
)
@pytest.mark.parametrize("scene", ["rough", "room"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fast_path_matches_float64_reference(
    stride: int, pitch_rad: float, roll_rad: float, scene: str, seed: int
) -> None:
    cfg = MapConfig(pixel_stride=stride)
    obs = _random_frame(seed, pitch_rad=pitch_rad, scene=scene, roll_rad=roll_rad)
    m = OccupancyMap(cfg, initial_size_m=4.0)  # small on purpose: the frame makes it grow
    update = m.integrate(obs)
    assert update.grew
    ref = _reference(obs, cfg, m.spec)
    assert update.n_points == int(ref["n_points"])
    n_obs = int(ref["observed"].sum())
    assert n_obs > 200  # the frame is not degenerate
    # counts: each cell within 1, and only points on a cell edge (a handful) may move
    for name, fast in (("obstacle_hits", m.obstacle_hits), ("floor_hits", m._floor_hits)):
        diff = np.abs(fast.astype(int) - ref[name])
        assert diff.max() <= 1, name
        assert int((diff > 0).sum()) <= 4, name
    wall_diff = np.abs(m.wall_evidence - ref["wall_evidence"])
    assert int((wall_diff > 1e-6).sum()) <= 4
    fast_h, ref_h = m.height_max_m, ref["height_max_m"]
    np.testing.assert_array_equal(np.isnan(fast_h), np.isnan(ref_h))
    moved = np.abs(np.nan_to_num(fast_h) - np.nan_to_num(ref_h)) > 1e-5
    assert int(moved.sum()) <= 4  # a highest point on a cell edge
    # carving: a point within float32 rounding of an azimuth-bin edge may change one bin's reach
    mismatch = int((m.observed != ref["observed"]).sum())
    assert mismatch <= max(4, n_obs // 500)


def test_level_and_tilted_cameras_share_one_definition() -> None:
    """A pitch of 1e-7 rad leaves the per-column path; the map barely changes."""
    obs = _random_frame(5, pitch_rad=0.0)
    tilted = Observation(
        rgb=obs.rgb,
        depth=obs.depth,
        camera2world=Pose3D.camera_from_base(
            obs.camera2world.position[0],
            obs.camera2world.position[1],
            0.4,
            pitch_rad=1e-7,
        ),
        intrinsics=obs.intrinsics,
    )
    level = Observation(
        rgb=obs.rgb,
        depth=obs.depth,
        camera2world=Pose3D.camera_from_base(
            obs.camera2world.position[0], obs.camera2world.position[1], 0.4
        ),
        intrinsics=obs.intrinsics,
    )
    cfg = MapConfig(pixel_stride=1)
    a, b = OccupancyMap(cfg), OccupancyMap(cfg)
    a.integrate(level)
    b.integrate(tilted)
    assert a._rays.rays is not None
    assert a._rays.rays.columns
    assert b._rays.rays is not None
    assert not b._rays.rays.columns
    assert a.spec == b.spec
    assert int((a.observed != b.observed).sum()) <= max(4, int(a.observed.sum()) // 500)
    assert int(np.abs(a.obstacle_hits.astype(int) - b.obstacle_hits).max()) <= 1


def test_turning_and_driving_reuse_the_tilt_rays() -> None:
    cfg = MapConfig(pixel_stride=1)
    m = OccupancyMap(cfg)
    obs = _random_frame(3, pitch_rad=0.2)
    m.integrate(obs)
    rays = m._rays.rays
    for x, yaw in ((0.5, 1.0), (1.0, -2.5), (-0.7, 3.1)):
        pose = Pose3D.camera_from_base(x, 0.3, yaw, pitch_rad=0.2)
        m.integrate(
            Observation(rgb=obs.rgb, depth=obs.depth, camera2world=pose, intrinsics=obs.intrinsics)
        )
        assert m._rays.rays is rays
    pose = Pose3D.camera_from_base(0.0, 0.0, 0.0, pitch_rad=0.25)
    m.integrate(
        Observation(rgb=obs.rgb, depth=obs.depth, camera2world=pose, intrinsics=obs.intrinsics)
    )
    assert m._rays.rays is not rays
