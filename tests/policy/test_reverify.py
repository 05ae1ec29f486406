"""Viewpoint-optimised re-verification (appendix rule)."""

from __future__ import annotations

import math

import numpy as np

from strive.core import CameraIntrinsics, GridSpec
from strive.policy import reverification_viewpoint
from strive.policy.reverify import resample_path, view_of_object

CAM = CameraIntrinsics.from_hfov(width=640, height=480, hfov_rad=math.radians(79.0))
SPEC = GridSpec(origin_xy=(-1.0, -3.0), resolution_m=0.05, shape=(120, 240))


def _box_points(cx: float, cy: float, size: float = 0.5, height: float = 0.5) -> np.ndarray:
    g = np.linspace(-size / 2, size / 2, 8)
    z = np.linspace(0.0, height, 6)
    xx, yy, zz = np.meshgrid(g, g, z)
    return np.stack([xx.ravel() + cx, yy.ravel() + cy, zz.ravel()], axis=1)


def test_resample_path_every_quarter_metre() -> None:
    pts = resample_path(np.array([[0.0, 0.0], [1.0, 0.0]]), step_m=0.25)
    np.testing.assert_allclose(pts[:, 0], [0.0, 0.25, 0.5, 0.75, 1.0])


def test_far_detection_gets_a_closer_view_that_satisfies_the_rule() -> None:
    obj = _box_points(8.0, 0.0)
    free = np.ones(SPEC.shape, dtype=bool)
    # the original view from 7 m away, far: a small box
    far = view_of_object(
        (1.0, 0.0), obj, intrinsics=CAM, camera_height_m=0.88, see_through=free, spec=SPEC
    )
    u0 = 320 - far.box_wh[0] / 2
    v0 = 240
    box = (int(u0), int(v0), int(u0 + far.box_wh[0]), int(v0 + far.box_wh[1]))
    path = np.stack([np.linspace(1.0, 7.0, 25), np.zeros(25)], axis=1)
    view = reverification_viewpoint(
        path, obj, box, intrinsics=CAM, camera_height_m=0.88, see_through=free, spec=SPEC
    )
    assert view is not None
    assert view.visible_share > 0.95
    assert view.area_px > far.area_px
    # it is the first acceptable sample walking back from the object
    assert view.xy[0] < 7.0
    nearer = view_of_object(
        (view.xy[0] + 0.25, 0.0),
        obj,
        intrinsics=CAM,
        camera_height_m=0.88,
        see_through=free,
        spec=SPEC,
    )
    assert nearer.visible_share <= 0.95 or view.xy[0] + 0.25 > 7.0


def test_occluded_candidates_are_rejected() -> None:
    obj = _box_points(8.0, 0.0)
    see = np.ones(SPEC.shape, dtype=bool)
    see[:, 150:152] = False  # a wall at x = 6.5 between every candidate and the object
    path = np.stack([np.linspace(1.0, 6.0, 21), np.zeros(21)], axis=1)
    view = reverification_viewpoint(
        path,
        obj,
        (300, 240, 310, 250),
        intrinsics=CAM,
        camera_height_m=0.88,
        see_through=see,
        spec=SPEC,
    )
    assert view is None
