"""Tests for the incremental 2.5-D map."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from strive.bench.mapping import analytic_room_depth
from strive.core import CameraIntrinsics, InputTypeError, Observation, Pose3D
from strive.geometry import cell_to_world, world_to_cell
from strive.mapping import MapConfig, OccupancyMap

CAM = CameraIntrinsics.from_hfov(width=160, height=120, hfov_rad=math.radians(79.0))
#: the small test camera needs every pixel for 5 cm wall bins at 4 m
CFG = MapConfig(pixel_stride=1)


def _obs(depth: np.ndarray, pose: Pose3D, cam: CameraIntrinsics = CAM) -> Observation:
    return Observation(
        rgb=np.zeros((cam.height, cam.width, 3), np.uint8),
        depth=depth.astype(np.float32),
        camera2world=pose,
        intrinsics=cam,
    )


def _room_obs(x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> Observation:
    depth = analytic_room_depth(CAM)
    return _obs(depth, Pose3D.camera_from_base(x, y, yaw))


def _cell(m: OccupancyMap, x: float, y: float) -> tuple[int, int]:
    r, c = world_to_cell([[x, y]], m.spec)[0]
    return int(r), int(c)


def test_wall_and_box_are_obstacles_and_floor_before_them_is_free() -> None:
    m = OccupancyMap(CFG)
    m.integrate(_room_obs())
    # the far wall at x = 4 is an obstacle with full wall evidence
    assert m.obstacle[_cell(m, 4.02, -1.0)]
    assert m.wall_evidence[_cell(m, 4.02, -1.0)] > 0.9
    # the 0.5 m box front face at x = 2.0, y in [0.2, 0.7] is an obstacle, low wall evidence
    assert m.obstacle[_cell(m, 2.02, 0.45)]
    assert 0.0 < m.wall_evidence[_cell(m, 2.02, 0.45)] < 0.35
    # the floor between camera and wall is free and traversable
    assert m.free[_cell(m, 3.0, -1.0)]
    assert m.traversable[_cell(m, 3.0, -1.0)]
    # behind the box nothing is known
    assert not m.observed[_cell(m, 2.3, 0.45)]
    # next to the wall the agent radius removes traversability
    assert m.free[_cell(m, 3.9, -1.0)]
    assert not m.traversable[_cell(m, 3.9, -1.0)]


def test_frontier_cells_border_unknown_and_are_traversable() -> None:
    m = OccupancyMap(CFG)
    m.integrate(_room_obs())
    f = m.frontier
    assert f.any()
    unknown = ~np.pad(m.observed, 1, constant_values=False)
    rows, cols = np.nonzero(f)
    for r, c in zip(rows, cols, strict=True):
        assert m.traversable[r, c]
        assert unknown[r : r + 3, c : c + 3].any()


def test_growth_keeps_evidence_in_world_coordinates() -> None:
    m = OccupancyMap(CFG, initial_size_m=4.0)
    m.integrate(_room_obs())
    before = m.spec
    wall_xy = (4.02, -1.0)
    assert m.obstacle[_cell(m, *wall_xy)]
    # walking far away forces the grid to grow
    update = m.integrate(_room_obs(x=8.0, y=6.0, yaw=math.pi / 2))
    assert update.grew
    assert m.spec.shape[0] > before.shape[0] or m.spec.shape[1] > before.shape[1]
    assert m.obstacle[_cell(m, *wall_xy)]
    # origins differ by whole cells
    dx = (before.origin_xy[0] - m.spec.origin_xy[0]) / m.spec.resolution_m
    assert abs(dx - round(dx)) < 1e-6


def test_integrate_does_not_modify_the_frame() -> None:
    obs = _room_obs()
    depth_before = obs.depth.copy()
    OccupancyMap(CFG).integrate(obs)
    np.testing.assert_array_equal(obs.depth, depth_before)


def test_invalid_observation_type_is_rejected() -> None:
    with pytest.raises(InputTypeError, match="observation must be an Observation"):
        OccupancyMap(CFG).integrate("frame")  # type: ignore[arg-type]


def test_config_rejects_inverted_bands() -> None:
    with pytest.raises(ValueError, match="obstacle_min_z_m must be below obstacle_max_z_m"):
        MapConfig(obstacle_min_z_m=2.0, obstacle_max_z_m=1.0)


def test_large_house_memory_is_bounded() -> None:
    """A 50 m x 50 m house at 0.05 m stays far below 300 MB of evidence grids."""
    m = OccupancyMap(CFG, initial_size_m=50.0)
    assert m.spec.shape == (1000, 1000)
    assert m.nbytes() < 300e6
    # the derived grids add at most a few bytes per cell
    derived = sum(a.nbytes for a in (m.free, m.traversable, m.frontier, m.wall_evidence))
    assert m.nbytes() + derived < 300e6


bad_values = st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -1.0, 0.2, 7.5])


@settings(max_examples=25, deadline=None)
@given(
    bad=bad_values,
    share=st.floats(min_value=0.05, max_value=0.9),
    seed=st.integers(0, 2**16),
)
def test_invalid_depth_never_reaches_the_map(bad: float, share: float, seed: int) -> None:
    """Corrupting pixels with invalid depth leaves no evidence beyond the clean frame's."""
    rng = np.random.default_rng(seed)
    clean = analytic_room_depth(CAM)
    corrupt = clean.copy()
    hit = rng.random(clean.shape) < share
    corrupt[hit] = bad
    pose = Pose3D.camera_from_base(0.0, 0.0, 0.0)
    m_clean = OccupancyMap(CFG)
    m_clean.integrate(_obs(np.where(hit, np.nan, clean), pose))
    m_bad = OccupancyMap(CFG)
    m_bad.integrate(_obs(corrupt, pose))
    assert m_bad.spec == m_clean.spec
    np.testing.assert_array_equal(m_bad.obstacle_hits, m_clean.obstacle_hits)
    np.testing.assert_array_equal(m_bad.observed, m_clean.observed)
    assert np.all(np.isfinite(m_bad.wall_evidence))
    hm = m_bad.height_max_m
    assert np.all(np.isnan(hm) | np.isfinite(hm))


@settings(max_examples=20, deadline=None)
@given(
    x=st.floats(-3.0, 3.0),
    y=st.floats(-3.0, 3.0),
    yaw=st.floats(-math.pi, math.pi),
)
def test_frontiers_always_border_unknown(x: float, y: float, yaw: float) -> None:
    m = OccupancyMap(CFG, initial_size_m=6.0)
    m.integrate(_room_obs(x, y, yaw))
    m.integrate(_room_obs(x + 0.5, y, yaw + 0.7))
    unknown = ~np.pad(m.observed, 1, constant_values=False)
    rows, cols = np.nonzero(m.frontier)
    assert np.all(m.traversable[rows, cols])
    for r, c in zip(rows, cols, strict=True):
        assert unknown[r : r + 3, c : c + 3].any()
    # the robot's own footprint is known free
    r, c = world_to_cell([[x + 0.5, y]], m.spec)[0]
    assert m.free[r, c]


def test_frontier_clusters_cover_frontier_cells_outside_exclusion() -> None:
    m = OccupancyMap(CFG)
    m.integrate(_room_obs())
    clusters = m.frontier_clusters(min_cells=1, exclude_xy=(0.0, 0.0), exclude_radius_m=0.945)
    cells = np.concatenate([c.cells for c in clusters]) if clusters else np.zeros((0, 2), int)
    pts = cell_to_world(np.argwhere(m.frontier), m.spec)
    far = np.hypot(pts[:, 0], pts[:, 1]) > 0.945
    assert len(cells) == int(far.sum())
    assert len({tuple(c) for c in cells}) == len(cells)
    sizes = [c.size for c in clusters]
    assert sizes == sorted(sizes, reverse=True)


def test_pixel_stride_two_on_a_full_frame_keeps_wall_evidence() -> None:
    cam = CameraIntrinsics.from_hfov(width=640, height=480, hfov_rad=math.radians(79.0))
    depth = analytic_room_depth(cam)
    m = OccupancyMap(MapConfig(pixel_stride=2))
    m.integrate(_obs(depth, Pose3D.camera_from_base(0.0, 0.0, 0.0), cam))
    assert m.wall_evidence[_cell(m, 4.02, -1.0)] > 0.9
    assert m.traversable[_cell(m, 3.0, -1.0)]
