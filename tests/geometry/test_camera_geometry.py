"""Back-projection and projection: rendered planes are recovered, invalid depth never leaks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.typing import NDArray

from strive.core import CameraIntrinsics, InputError, InputTypeError, Pose3D
from strive.geometry import (
    DEPTH_MAX_M,
    DEPTH_MIN_M,
    depth_to_points,
    pixels_to_points,
    project_points,
    split_heading,
    valid_depth_mask,
)

CAM = CameraIntrinsics.from_hfov(width=64, height=48)


def render_plane(
    cam: CameraIntrinsics, camera2world: Pose3D, normal: NDArray[np.float64], offset_m: float
) -> NDArray[np.float32]:
    """Depth image (along the optical axis) of the plane ``normal · p = offset_m``; NaN = no hit."""
    v, u = np.mgrid[0 : cam.height, 0 : cam.width].astype(np.float64)
    rays = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u)], axis=-1)
    rays_w = rays @ camera2world.rotation.T
    c = np.asarray(camera2world.position)
    denom = rays_w @ normal
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (offset_m - normal @ c) / denom
    t[~np.isfinite(t) | (t <= 0)] = np.nan
    return t.astype(np.float32)


@st.composite
def camera_and_plane(draw: st.DrawFn) -> tuple[Pose3D, NDArray[np.float64], float]:
    pose = Pose3D.camera_from_base(
        draw(st.floats(-10, 10)),
        draw(st.floats(-10, 10)),
        draw(st.floats(-math.pi, math.pi)),
        height_m=draw(st.floats(0.3, 2.0)),
        pitch_rad=draw(st.floats(-0.6, 0.9)),
    )
    n = np.array([draw(st.floats(-1, 1)) for _ in range(3)])
    assume(np.linalg.norm(n) > 0.2)
    n = n / np.linalg.norm(n)
    # place the plane 0.6-4 m in front of the camera along a random view direction
    d = draw(st.floats(0.6, 4.0))
    ahead = np.asarray(pose.position) + d * (pose.rotation @ np.array([0.0, 0.0, 1.0]))
    return pose, n, float(n @ ahead)


@given(camera_and_plane())
def test_back_projected_plane_is_recovered_within_1cm(
    case: tuple[Pose3D, NDArray[np.float64], float],
) -> None:
    pose, normal, offset = case
    depth = render_plane(CAM, pose, normal, offset)
    ok = valid_depth_mask(depth)
    assume(ok.sum() >= 10)
    pts = depth_to_points(depth, CAM, pose)
    assert pts.shape == (int(ok.sum()), 3)
    assert np.all(np.isfinite(pts))
    residual = np.abs(pts @ normal - offset)
    assert residual.max() < 0.01
    # and every point is where its pixel looks: projecting it back lands on the pixel
    v, u = np.nonzero(ok)
    uv, z = project_points(pts, CAM, pose)
    np.testing.assert_allclose(uv, np.stack([u, v], axis=1), atol=1e-3)
    np.testing.assert_allclose(z, depth[ok], rtol=1e-5)


def test_floor_seen_by_default_camera() -> None:
    # camera 0.88 m up, pitched 30° down, floor z = 0: every valid point lies on the floor
    pose = Pose3D.camera_from_base(1.0, 2.0, 0.4, height_m=0.88, pitch_rad=math.radians(30))
    cam = CameraIntrinsics.from_hfov(width=160, height=120)
    depth = render_plane(cam, pose, np.array([0.0, 0.0, 1.0]), 0.0)
    pts = depth_to_points(depth, cam, pose)
    assert len(pts) > 1000
    np.testing.assert_allclose(pts[:, 2], 0.0, atol=1e-5)


def test_centre_pixel_inline_values() -> None:
    cam = CameraIntrinsics.from_hfov(width=4, height=2, hfov_rad=math.pi / 2)  # f = 2
    pose = Pose3D.camera_from_base(1.0, 0.0, math.pi / 2, height_m=1.0)  # looking along +y
    depth = np.full((2, 4), 2.0, dtype=np.float32)
    pts = pixels_to_points(depth, cam, pose, [1, 0], [2, 0])
    # pixel (v=1, u=2) is the principal point: 2 m straight ahead
    np.testing.assert_allclose(pts[0], [1.0, 2.0, 1.0])
    # pixel (v=0, u=0): x_opt = (0-2)*2/2 = -2 (left, i.e. world -x when facing +y), y_opt = -1 (up)
    np.testing.assert_allclose(pts[1], [1.0 - 2.0, 2.0, 2.0], atol=1e-12)


# float32-representable values (hypothesis rejects elements the array dtype would round)
INVALID = [float(np.float32(v)) for v in (np.nan, np.inf, -np.inf, 0.0, -1.0, 0.49, 5.01, 1e9)]


SMALL = CameraIntrinsics.from_hfov(width=8, height=6)


@given(
    hnp.arrays(
        np.float32,
        (SMALL.height, SMALL.width),
        elements=st.one_of(st.floats(DEPTH_MIN_M, DEPTH_MAX_M, width=32), st.sampled_from(INVALID)),
    ),
    st.integers(1, 3),
)
def test_invalid_depth_is_masked_never_propagated(depth: NDArray[np.float32], stride: int) -> None:
    pose = Pose3D.camera_from_base(0.5, -0.5, 1.0)
    before = depth.copy()
    pts = depth_to_points(depth, SMALL, pose, stride=stride)
    np.testing.assert_array_equal(depth, before)
    sub = depth[::stride, ::stride]
    expected = np.isfinite(sub) & (sub >= DEPTH_MIN_M) & (sub <= DEPTH_MAX_M)
    assert pts.shape == (int(expected.sum()), 3)
    assert np.all(np.isfinite(pts))
    # every point is within the valid range of the camera
    dist = np.linalg.norm(pts - np.asarray(pose.position), axis=1)
    assert np.all(dist >= DEPTH_MIN_M - 1e-4)


def test_valid_depth_mask_inline() -> None:
    depth = np.array([[np.nan, np.inf, 0.0, 0.5], [2.0, 5.0, 5.5, -np.inf]], dtype=np.float32)
    assert valid_depth_mask(depth).tolist() == [
        [False, False, False, True],
        [True, True, False, False],
    ]
    assert valid_depth_mask(depth, depth_min_m=1.0, depth_max_m=6.0).tolist() == [
        [False, False, False, False],
        [True, True, True, False],
    ]


def test_custom_range_and_stride() -> None:
    depth = np.full((CAM.height, CAM.width), 6.0, dtype=np.float32)
    pose = Pose3D()
    assert depth_to_points(depth, CAM, pose).shape == (0, 3)  # empty result, not None
    assert depth_to_points(depth, CAM, pose, depth_max_m=8.0).shape == (CAM.width * CAM.height, 3)
    assert depth_to_points(depth, CAM, pose, depth_max_m=8.0, stride=4).shape == (12 * 16, 3)


@pytest.mark.parametrize(
    ("call", "exc", "pattern"),
    [
        (
            lambda d: valid_depth_mask(d, depth_min_m=2.0, depth_max_m=1.0),
            InputError,
            r"^depth_max_m must exceed depth_min_m; got 1\.0 <= 2\.0$",
        ),
        (
            lambda d: valid_depth_mask(d, depth_min_m=0.0),
            InputError,
            r"^depth_min_m must be > 0; got 0\.0$",
        ),
        (
            lambda d: valid_depth_mask(d[0]),
            InputError,
            r"^depth must have 2 dimensions; got array of shape \(64,\)",
        ),
        (
            lambda d: depth_to_points(d, CAM, Pose3D(), stride=0),
            InputError,
            r"^stride must be >= 1; got 0$",
        ),
        (
            lambda d: depth_to_points(d.T, CAM, Pose3D()),
            InputError,
            r"^depth must have shape \(48, 64\) to match intrinsics; got \(64, 48\)$",
        ),
        (
            lambda d: pixels_to_points(d, CAM, Pose3D(), [0, 1], [0]),
            InputError,
            r"^rows and cols must have the same length; got \(2,\) and \(1,\)$",
        ),
        (
            lambda d: pixels_to_points(d, CAM, Pose3D(), [[0]], [0]),
            InputError,
            r"^rows must have 1 dimensions",
        ),
        (
            lambda d: project_points(np.zeros((3, 2)), CAM, Pose3D()),
            InputError,
            r"^points must have shape \(N, 3\); got shape \(3, 2\)$",
        ),
        (
            lambda d: split_heading(np.eye(2)),
            InputError,
            r"^rotation must have shape \(3, 3\)",
        ),
        (
            lambda d: project_points("abc", CAM, Pose3D()),
            (InputError, InputTypeError),
            r"^points must ",
        ),
    ],
)
def test_camera_errors(call: object, exc: type[Exception], pattern: str) -> None:
    depth = np.ones((CAM.height, CAM.width), dtype=np.float32)
    with pytest.raises(exc, match=pattern):
        call(depth)  # type: ignore[operator]


def test_points_behind_camera_have_negative_depth() -> None:
    pose = Pose3D.camera_from_base(0.0, 0.0, 0.0, height_m=1.0)
    uv, z = project_points([[2.0, 0.0, 1.0], [-2.0, 0.0, 1.0]], CAM, pose)
    assert z.tolist() == pytest.approx([2.0, -2.0])
    np.testing.assert_allclose(uv[0], [CAM.cx, CAM.cy])


@given(
    st.floats(-math.pi, math.pi),
    st.floats(-1.2, 1.2),
    st.floats(-3.0, 3.0),
)
def test_split_heading_recomposes_and_ignores_the_heading(
    yaw: float, pitch: float, other_yaw: float
) -> None:
    rot = Pose3D.camera_from_base(0.0, 0.0, yaw, pitch_rad=pitch).rotation
    heading, tilt = split_heading(rot)
    c, s = math.cos(heading), math.sin(heading)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(rz @ tilt, rot, atol=1e-12)
    # the optical axis of the tilt points along +x (no sideways component)
    assert abs(tilt[1, 2]) < 1e-12
    assert tilt[0, 2] >= 0.0
    # another heading, same tilt
    _, tilt2 = split_heading(Pose3D.camera_from_base(1.0, 2.0, other_yaw, pitch_rad=pitch).rotation)
    np.testing.assert_allclose(tilt2, tilt, atol=1e-12)


def test_split_heading_of_a_camera_looking_straight_down() -> None:
    rot = Pose3D.camera_from_base(0.0, 0.0, 0.7, pitch_rad=math.pi / 2).rotation
    heading, tilt = split_heading(rot)
    assert heading == 0.0
    np.testing.assert_allclose(tilt, rot)
