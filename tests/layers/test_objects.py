"""Tests of strive.layers.objects: instances, merging, votes, rejection, errors, edges.

Scenes are rendered exactly by ray casting axis-aligned boxes and the floor (``_render``), so
expected positions follow from the box geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from strive.core import (
    CameraIntrinsics,
    GridSpec,
    InputError,
    InputTypeError,
    ObjectNode,
    Observation,
    Pose3D,
    ViewpointNode,
)
from strive.core.errors import ConfigurationError
from strive.layers.objects import (
    ObjectConfig,
    ObjectLayer,
    ObjectUpdate,
    _Track,
    instance_points,
    object_viewpoint_edges,
    voxel_downsample,
)
from strive.protocols import Detection

CAM = CameraIntrinsics.from_hfov(width=160, height=120, hfov_rad=math.radians(79.0))

Box = tuple[tuple[float, float, float], tuple[float, float, float]]  # centre, size


def _render(
    boxes: list[Box], x: float, y: float, yaw_rad: float, *, step: int = 0
) -> tuple[Observation, NDArray[np.int64]]:
    """Depth of boxes and the floor seen from a base pose; ids per pixel (-1 floor/none)."""
    pose = Pose3D.camera_from_base(x, y, yaw_rad)
    vv, uu = np.mgrid[0 : CAM.height, 0 : CAM.width]
    d_cam = np.stack([(uu - CAM.cx) / CAM.fx, (vv - CAM.cy) / CAM.fy, np.ones(uu.shape)], axis=-1)
    d_w = d_cam @ pose.rotation.T
    o = np.asarray(pose.position)
    depth = np.full(uu.shape, np.inf)
    ids = np.full(uu.shape, -1, dtype=np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = np.where(d_w[..., 2] < 0, -o[2] / d_w[..., 2], np.inf)
        depth = np.minimum(depth, t_floor)
        for k, (c, s) in enumerate(boxes):
            lo = np.asarray(c) - np.asarray(s) / 2
            hi = np.asarray(c) + np.asarray(s) / 2
            t1 = (lo - o) / d_w
            t2 = (hi - o) / d_w
            t_near = np.nanmax(np.minimum(t1, t2), axis=-1)
            t_far = np.nanmin(np.maximum(t1, t2), axis=-1)
            hit = (t_near <= t_far) & (t_far > 0) & (t_near < depth)
            depth = np.where(hit, t_near, depth)
            ids = np.where(hit, k, ids)
    obs = Observation(
        rgb=np.zeros((CAM.height, CAM.width, 3), dtype=np.uint8),
        depth=depth.astype(np.float32),
        camera2world=pose,
        intrinsics=CAM,
        step=step,
    )
    return obs, ids


def _world_points(obs: Observation) -> NDArray[np.float64]:
    vv, uu = np.mgrid[0 : CAM.height, 0 : CAM.width]
    z = obs.depth.astype(np.float64)
    cam = np.stack([(uu - CAM.cx) / CAM.fx * z, (vv - CAM.cy) / CAM.fy * z, z], axis=-1)
    out: NDArray[np.float64] = cam @ obs.camera2world.rotation.T + np.asarray(
        obs.camera2world.position
    )
    return out


BOX: Box = ((3.0, 0.0, 0.3), (1.0, 1.0, 0.6))
WALL: Box = ((4.55, 0.0, 1.0), (0.1, 8.0, 2.0))


@dataclass
class DuckDetection:
    """A detection-like object that bypasses ``Detection.__post_init__``."""

    mask: object
    label: object
    confidence: object


# --- instance points ---------------------------------------------------------------------


def test_instance_points_of_a_box_lie_on_its_visible_faces() -> None:
    obs, ids = _render([BOX, WALL], 0.0, 0.0, 0.0)
    pts = instance_points(obs, Detection(mask=ids == 0, label="box", confidence=0.9))
    assert pts.shape[1] == 3
    assert pts.shape[0] > 50
    # front face x = 2.5 and top z = 0.6, within the box
    assert pts[:, 0].min() == pytest.approx(2.5, abs=0.03)
    assert pts[:, 2].max() == pytest.approx(0.6, abs=0.03)
    assert np.all(np.abs(pts[:, 1]) <= 0.5 + 0.03)


def test_mask_bleeding_onto_the_wall_is_dropped_by_the_main_cluster() -> None:
    import cv2

    obs, ids = _render([BOX, WALL], 0.0, 0.0, 0.0)
    mask = cv2.dilate((ids == 0).astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
    bleed = mask & (ids == 1)
    assert bleed.sum() > 20  # the dilated mask does reach the wall
    for cluster in ("depth_gap", "grid"):
        cfg = ObjectConfig(cluster=cluster, erode_px=0)
        pts = instance_points(obs, Detection(mask=mask, label="box", confidence=0.9), config=cfg)
        assert pts[:, 0].max() < 3.6, cluster  # no point on the wall at x = 4.5


def test_instance_points_are_voxel_downsampled() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    cfg = ObjectConfig(voxel_m=0.1)
    pts = instance_points(obs, Detection(mask=ids == 0, label="box", confidence=0.9), config=cfg)
    keys = np.floor(pts / 0.1).astype(np.int64)
    assert np.unique(keys, axis=0).shape[0] == pts.shape[0]


def test_invalid_depth_is_dropped_and_inputs_are_not_mutated() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    depth = obs.depth.copy()
    depth[ids == 0] = np.where(np.arange((ids == 0).sum()) % 2 == 0, np.nan, 0.0)[...]
    depth[(ids == 0) & (np.arange(CAM.width)[None, :] < 80)] = 3.0  # valid pixels, left half
    obs2 = Observation(rgb=obs.rgb, depth=depth, camera2world=obs.camera2world, intrinsics=CAM)
    mask = ids == 0
    before_mask, before_depth = mask.copy(), depth.copy()
    pts = instance_points(obs2, Detection(mask=mask, label="box", confidence=0.9))
    assert np.all(np.isfinite(pts))
    assert pts.shape[0] > 0
    np.testing.assert_array_equal(mask, before_mask)
    np.testing.assert_array_equal(np.isnan(obs2.depth), np.isnan(before_depth))
    np.testing.assert_array_equal(np.nan_to_num(obs2.depth), np.nan_to_num(before_depth))


def test_instance_points_without_valid_depth_is_empty() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    mask = np.zeros(ids.shape, dtype=bool)
    mask[:5, :5] = True  # sky above the horizon: depth inf
    assert instance_points(obs, Detection(mask=mask, label="x", confidence=0.5)).shape == (0, 3)


def test_large_masks_are_sampled_but_keep_the_extent() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    det = Detection(mask=ids == 0, label="box", confidence=0.9)
    full = instance_points(obs, det, config=ObjectConfig(max_pixels_per_detection=100_000))
    few = instance_points(obs, det, config=ObjectConfig(max_pixels_per_detection=300))
    assert 0 < few.shape[0] <= full.shape[0]
    np.testing.assert_allclose(few.min(axis=0), full.min(axis=0), atol=0.08)
    np.testing.assert_allclose(few.max(axis=0), full.max(axis=0), atol=0.08)


@settings(max_examples=25, deadline=None)
@given(
    x=st.floats(-20, 20),
    y=st.floats(-20, 20),
    yaw=st.floats(-math.pi, math.pi),
    d=st.floats(0.8, 4.5),
)
def test_points_of_a_fronto_parallel_plane_stay_at_its_depth(
    x: float, y: float, yaw: float, d: float
) -> None:
    pose = Pose3D.camera_from_base(x, y, yaw)
    depth = np.full((CAM.height, CAM.width), d, dtype=np.float32)
    obs = Observation(
        rgb=np.zeros((CAM.height, CAM.width, 3), np.uint8),
        depth=depth,
        camera2world=pose,
        intrinsics=CAM,
    )
    mask = np.zeros(depth.shape, dtype=bool)
    mask[40:80, 60:100] = True
    pts = instance_points(obs, Detection(mask=mask, label="p", confidence=1.0))
    cam = pose.inverse().transform_points(pts)
    # voxel centroids of points on the plane z = d lie on it
    np.testing.assert_allclose(cam[:, 2], d, atol=1e-6)
    assert pts.shape[0] >= 1


# --- voxel downsample --------------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(
    pts=st.lists(st.tuples(*[st.floats(-3, 3, allow_nan=False)] * 3), min_size=1, max_size=60),
    voxel=st.floats(0.02, 0.5),
)
def test_voxel_centroids_stay_in_their_voxel_and_are_order_free(
    pts: list[tuple[float, float, float]], voxel: float
) -> None:
    p = np.asarray(pts, dtype=np.float64)
    before = p.copy()
    c, n = voxel_downsample(p, voxel_m=voxel)
    np.testing.assert_array_equal(p, before)
    assert c.shape[0] <= p.shape[0]
    assert n.sum() == pytest.approx(p.shape[0])
    keys_in = {tuple(k) for k in np.floor(p / voxel).astype(np.int64)}
    assert c.shape[0] == len(keys_in)
    c2, _ = voxel_downsample(p[::-1], voxel_m=voxel)
    np.testing.assert_allclose(np.sort(c, axis=0), np.sort(c2, axis=0), atol=1e-9)
    # centroid of a convex cell lies in it (up to rounding at the boundary)
    k = np.floor(c / voxel + 1e-9)
    assert np.all((c >= k * voxel - 1e-9) & (c <= (k + 1) * voxel + 1e-9))


def test_voxel_downsample_rejects_bad_shapes() -> None:
    with pytest.raises(InputError, match=r"points must have shape \(N, 3\)"):
        voxel_downsample(np.zeros((4, 2)), voxel_m=0.05)
    with pytest.raises(InputError, match="voxel_m must be > 0"):
        voxel_downsample(np.zeros((4, 3)), voxel_m=0.0)


# --- merging -----------------------------------------------------------------------------


def test_two_half_views_of_one_box_make_one_node() -> None:
    layer = ObjectLayer()
    # from the front-left and the front-right: each sees the front, the top and one side
    obs_a, ids_a = _render([BOX, WALL], 1.5, 2.0, -0.927, step=0)
    obs_b, ids_b = _render([BOX, WALL], 1.5, -2.0, 0.927, step=5)
    with np.errstate(invalid="ignore"):
        ya = _world_points(obs_a)[..., 1]
        yb = _world_points(obs_b)[..., 1]
    half_a = (ids_a == 0) & (ya > -0.3)  # the left part of the box (+y is left)
    half_b = (ids_b == 0) & (yb < 0.3)  # the right part
    up_a = layer.integrate(obs_a, [Detection(mask=half_a, label="box", confidence=0.8)])
    up_b = layer.integrate(obs_b, [Detection(mask=half_b, label="box", confidence=0.7)])
    assert up_a.created == (0,)
    assert up_b.created == ()
    assert up_b.updated == (0,)
    assert up_b.assignments == (0,)
    assert len(layer) == 1
    node = layer.node(0)
    assert node.n_observations == 2
    assert (node.first_seen_step, node.last_seen_step) == (0, 5)
    np.testing.assert_allclose(node.position, (3.0, 0.0, 0.3), atol=0.06)
    np.testing.assert_allclose(node.size, (1.0, 1.0, 0.6), atol=0.08)


@pytest.mark.parametrize("same_frame", [True, False])
def test_two_chairs_half_a_metre_apart_stay_two(same_frame: bool) -> None:
    chair_a: Box = ((2.5, 0.25, 0.45), (0.4, 0.4, 0.9))
    chair_b: Box = ((2.5, -0.25, 0.45), (0.4, 0.4, 0.9))
    layer = ObjectLayer()
    obs, ids = _render([chair_a, chair_b], 0.0, 0.0, 0.0)
    dets = [
        Detection(mask=ids == 0, label="chair", confidence=0.9),
        Detection(mask=ids == 1, label="chair", confidence=0.9),
    ]
    if same_frame:
        up = layer.integrate(obs, dets)
        assert up.created == (0, 1)
    else:
        layer.integrate(obs, dets[:1])
        layer.integrate(obs, dets[1:])
    obs2, ids2 = _render([chair_a, chair_b], 1.0, -0.4, 0.1)
    up2 = layer.integrate(
        obs2,
        [
            Detection(mask=ids2 == 0, label="chair", confidence=0.9),
            Detection(mask=ids2 == 1, label="chair", confidence=0.9),
        ],
    )
    assert len(layer) == 2
    assert up2.assignments == (0, 1)
    centres = np.array([n.position[:2] for n in layer.nodes])
    # only front faces are visible (the chairs are taller than the camera): x is the face's
    np.testing.assert_allclose(centres[:, 1], [0.25, -0.25], atol=0.06)
    assert np.all((centres[:, 0] > 2.25) & (centres[:, 0] < 2.75))
    assert layer.candidates("chair") == [0, 1]


def test_label_votes_weigh_confidence_squared_times_points() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    layer = ObjectLayer()
    n = instance_points(obs, Detection(mask=ids == 0, label="box", confidence=1.0)).shape[0]
    for label, conf in [("table", 0.9), ("table", 0.4), ("lamp", 0.95)]:
        layer.integrate(obs, [Detection(mask=ids == 0, label=label, confidence=conf)])
    node = layer.node(0)
    assert node.label_votes == pytest.approx({"table": (0.81 + 0.16) * n, "lamp": 0.9025 * n})
    assert node.label == "table"
    assert node.confidence == pytest.approx(0.65)  # mean confidence of the winning label
    layer.integrate(obs, [Detection(mask=ids == 0, label="lamp", confidence=0.3)])
    assert layer.node(0).label == "lamp"  # 0.9025 + 0.09 > 0.97
    assert layer.candidates("lamp") == [0]
    assert layer.candidates("table") == []


def test_later_views_merge_nodes_that_turn_out_to_be_one_object() -> None:
    obs, ids = _render([BOX, WALL], 0.0, 0.0, 0.0)
    with np.errstate(invalid="ignore"):
        y = _world_points(obs)[..., 1]
    left = (ids == 0) & (y > 0.2)
    right = (ids == 0) & (y < -0.2)
    layer = ObjectLayer()
    up = layer.integrate(
        obs,
        [
            Detection(mask=left, label="box", confidence=0.9),
            Detection(mask=right, label="box", confidence=0.9),
        ],
    )
    assert up.created == (0, 1)  # 0.4 m apart: two nodes so far
    full = layer.integrate(obs, [Detection(mask=ids == 0, label="box", confidence=0.9)])
    assert len(layer) == 1
    assert full.merged == ((0, 1),)
    assert full.assignments == (0,)
    assert layer.resolve(1) == 0
    assert layer.node(0).n_observations == 3
    with pytest.raises(InputError, match=r"node_id 1 does not exist.*merged into 0"):
        layer.node(1)


def test_rejected_targets_stay_rejected_even_after_merging() -> None:
    obs, ids = _render([BOX, WALL], 0.0, 0.0, 0.0)
    with np.errstate(invalid="ignore"):
        y = _world_points(obs)[..., 1]
    layer = ObjectLayer()
    layer.integrate(
        obs,
        [
            Detection(mask=(ids == 0) & (y > 0.2), label="bed", confidence=0.9),
            Detection(mask=(ids == 0) & (y < -0.2), label="bed", confidence=0.9),
        ],
    )
    assert layer.candidates("bed") == [0, 1]
    assert layer.reject(1).rejected
    assert layer.candidates("bed") == [0]
    # new detections of the rejected node keep it rejected
    layer.integrate(obs, [Detection(mask=(ids == 0) & (y < -0.2), label="bed", confidence=1.0)])
    assert layer.node(1).rejected
    # the full view merges both; the survivor inherits the rejection
    up = layer.integrate(obs, [Detection(mask=ids == 0, label="bed", confidence=1.0)])
    assert up.merged == ((0, 1),)
    assert layer.node(0).rejected
    assert layer.candidates("bed") == []
    assert layer.reject(1).id == 0  # an absorbed id resolves to its survivor


def test_points_per_object_are_capped() -> None:
    cfg = ObjectConfig(max_points_per_object=40)
    layer = ObjectLayer(cfg)
    for k, (x, y, yaw) in enumerate([(0.0, 0.0, 0.0), (0.0, 1.0, -0.3), (0.0, -1.0, 0.3)]):
        obs, ids = _render([BOX], x, y, yaw, step=k)
        layer.integrate(obs, [Detection(mask=ids == 0, label="box", confidence=0.9)])
    assert len(layer) == 1
    assert 0 < layer.node(0).n_points <= 40
    assert layer.points(0).shape == (layer.node(0).n_points, 3)


def test_points_returns_a_copy() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    layer = ObjectLayer()
    layer.integrate(obs, [Detection(mask=ids == 0, label="box", confidence=0.9)])
    p = layer.points(0)
    p[:] = 0.0
    assert layer.points(0).max() > 0.5


def test_detection_index_maps_detections_to_nodes() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    layer = ObjectLayer()
    sky = np.zeros(ids.shape, dtype=bool)
    sky[:3, :3] = True
    up = layer.integrate(
        obs,
        [
            Detection(mask=sky, label="lamp", confidence=0.5),
            Detection(mask=ids == 0, label="box", confidence=0.9),
        ],
    )
    assert up == ObjectUpdate(
        created=(0,), updated=(), merged=(), skipped_no_depth=1, assignments=(None, 0)
    )
    assert layer.detection_index == (None, 0)
    assert layer.last_update is up


def test_detections_without_valid_depth_are_skipped_and_counted() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    nan_depth = obs.depth.copy()
    nan_depth[ids == 0] = np.nan
    obs_nan = Observation(
        rgb=obs.rgb, depth=nan_depth, camera2world=obs.camera2world, intrinsics=CAM
    )
    layer = ObjectLayer()
    up = layer.integrate(obs_nan, [Detection(mask=ids == 0, label="box", confidence=0.9)] * 3)
    assert up.skipped_no_depth == 3
    assert up.assignments == (None, None, None)
    assert len(layer) == 0
    assert layer.nodes == ()


def test_tiny_instances_are_skipped_and_counted() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    one = np.zeros(ids.shape, dtype=bool)
    one[np.argwhere(ids == 0)[0][0], np.argwhere(ids == 0)[0][1]] = True
    up = ObjectLayer(ObjectConfig(min_points=2)).integrate(
        obs, [Detection(mask=one, label="box", confidence=0.9)]
    )
    assert (up.skipped_few_points, up.skipped_no_depth, up.assignments) == (1, 0, (None,))


def test_nodes_are_object_nodes_and_round_trip() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0, step=7)
    layer = ObjectLayer()
    layer.integrate(obs, [Detection(mask=ids == 0, label="box", confidence=0.9)])
    (node,) = layer.nodes
    assert isinstance(node, ObjectNode)
    assert ObjectNode.model_validate(node.model_dump(mode="json")) == node
    assert (node.first_seen_step, node.last_seen_step) == (7, 7)


# --- errors ------------------------------------------------------------------------------


def test_detection_itself_rejects_empty_masks_and_nan_confidence() -> None:
    with pytest.raises(InputError, match="mask must contain at least one pixel"):
        Detection(mask=np.zeros((4, 4), dtype=bool), label="x", confidence=0.5)
    with pytest.raises(InputError, match="confidence must be a finite number"):
        Detection(mask=np.ones((4, 4), dtype=bool), label="x", confidence=float("nan"))
    # with a box: empty is empty, a pixel outside the box still counts, the box is kept
    with pytest.raises(InputError, match="mask must contain at least one pixel"):
        Detection(
            mask=np.zeros((4, 4), dtype=bool), label="x", confidence=0.5, box_xyxy=(0, 0, 2, 2)
        )
    mask = np.zeros((4, 4), dtype=bool)
    mask[3, 3] = True
    d = Detection(mask=mask, label="x", confidence=0.5, box_xyxy=(0, 0, 2, 2))
    assert d.box_xyxy == (0, 0, 2, 2)
    assert Detection(mask=mask, label="x", confidence=0.5).box_xyxy == (3, 3, 4, 4)


def test_masks_of_the_wrong_shape_name_the_detection() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    layer = ObjectLayer()
    good = Detection(mask=ids == 0, label="box", confidence=0.9)
    bad = Detection(mask=np.ones((60, 80), dtype=bool), label="box", confidence=0.9)
    with pytest.raises(InputError, match=r"detections\[1\]\.mask must have shape \(120, 160\)"):
        layer.integrate(obs, [good, bad])
    assert len(layer) == 0  # nothing was integrated
    with pytest.raises(InputError, match=r"detection\.mask must have shape \(120, 160\)"):
        instance_points(obs, bad)


@pytest.mark.parametrize(
    ("det", "exc", "pattern"),
    [
        (
            DuckDetection(np.zeros((120, 160), bool), "x", 0.5),
            InputError,
            r"detections\[0\]\.mask must contain at least one pixel",
        ),
        (
            DuckDetection(np.ones((120, 160), np.uint8), "x", 0.5),
            InputTypeError,
            r"detections\[0\]\.mask must be a boolean ndarray",
        ),
        (
            DuckDetection(np.ones((120, 160), bool), "x", float("nan")),
            InputError,
            r"detections\[0\]\.confidence must be a finite number in \[0, 1\]",
        ),
        (
            DuckDetection(np.ones((120, 160), bool), "x", 1.5),
            InputError,
            r"detections\[0\]\.confidence must be a finite number",
        ),
        (
            DuckDetection(np.ones((120, 160), bool), "x", "high"),
            InputTypeError,
            r"detections\[0\]\.confidence must be a real number",
        ),
        (
            DuckDetection(np.ones((120, 160), bool), "", 0.5),
            InputError,
            r"detections\[0\]\.label must be a non-empty string",
        ),
        (object(), InputTypeError, r"detections\[0\] must be a Detection"),
    ],
)
def test_malformed_detections_raise_naming_the_field(
    det: object, exc: type[Exception], pattern: str
) -> None:
    obs, _ = _render([BOX], 0.0, 0.0, 0.0)
    with pytest.raises(exc, match=pattern):
        ObjectLayer().integrate(obs, [det])


def test_bad_arguments_to_the_layer() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    with pytest.raises(InputTypeError, match="observation must be an Observation"):
        ObjectLayer().integrate("frame", [])  # type: ignore[arg-type]
    with pytest.raises(InputTypeError, match="detections must be a sequence"):
        ObjectLayer().integrate(obs, Detection(ids == 0, "box", 0.9))  # type: ignore[arg-type]
    with pytest.raises(InputTypeError, match="config must be an ObjectConfig"):
        ObjectLayer({"voxel_m": 0.1})  # type: ignore[arg-type]
    with pytest.raises(InputError, match="node_id 3 does not exist"):
        ObjectLayer().node(3)
    with pytest.raises(InputError, match="node_id 3 does not exist"):
        ObjectLayer().resolve(3)


def test_config_validation() -> None:
    with pytest.raises(ConfigurationError, match="depth_max_m must exceed depth_min_m"):
        ObjectConfig(depth_min_m=3.0, depth_max_m=2.0)
    with pytest.raises(ConfigurationError, match="merge_overlap"):
        ObjectConfig(merge_overlap=1.5)
    with pytest.raises(ConfigurationError, match="cluster"):
        ObjectConfig(cluster="dbscan")  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="voxel: Extra inputs are not permitted"):
        ObjectConfig(voxel=0.1)  # type: ignore[call-arg]


# --- object-viewpoint edges --------------------------------------------------------------

SPEC = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(40, 60))


def _obj(i: int, x: float, y: float, size: float = 0.4) -> ObjectNode:
    return ObjectNode(
        id=i, label="chair", confidence=0.9, position=(x, y, 0.4), size=(size, size, 0.8)
    )


def _vp(i: int, x: float, y: float) -> ViewpointNode:
    return ViewpointNode(id=i, position=(x, y, 0.0))


def _pairs(edges: tuple[object, ...]) -> list[tuple[int, int]]:
    return [(e.object_id, e.viewpoint_id) for e in edges]  # type: ignore[attr-defined]


def test_edges_need_cover_range_and_line_of_sight() -> None:
    grid = np.ones(SPEC.shape, dtype=bool)
    grid[:, 30] = False  # a wall at x = 3.0
    objects = [_obj(0, 1.5, 2.0), _obj(1, 4.0, 2.0)]
    vps = [_vp(0, 0.5, 2.0), _vp(1, 2.5, 2.0), _vp(2, 5.5, 2.0)]
    edges = object_viewpoint_edges(objects, vps, grid, SPEC, cover_radius_m=2.5)
    # object 0: vp 0 (0.8 m) and vp 1 (0.8 m); vp 2 behind the wall
    # object 1: vp 2 (1.3 m); vp 1 behind the wall
    assert _pairs(edges) == [(0, 0), (0, 1), (1, 2)]


def test_the_objects_own_cells_do_not_block_its_edge() -> None:
    grid = np.ones(SPEC.shape, dtype=bool)
    obj = _obj(0, 3.0, 2.0, size=1.0)
    grid[15:25, 25:35] = False  # the object's own footprint is an obstacle in the map
    vps = [_vp(0, 1.0, 2.0), _vp(1, 3.0, 0.5)]
    assert _pairs(object_viewpoint_edges([obj], vps, grid, SPEC)) == [(0, 0), (0, 1)]


def test_cover_radius_is_measured_to_the_footprint() -> None:
    grid = np.ones(SPEC.shape, dtype=bool)
    obj = _obj(0, 4.0, 2.0, size=2.0)  # footprint x in [3, 5]
    vps = [_vp(0, 0.7, 2.0), _vp(1, 1.5, 2.0)]  # 2.3 m and 1.5 m from the footprint
    edges = object_viewpoint_edges([obj], vps, grid, SPEC, cover_radius_m=2.0)
    assert _pairs(edges) == [(0, 1)]


def test_uncovered_objects_fall_back_to_the_closest_visible_viewpoint() -> None:
    grid = np.ones(SPEC.shape, dtype=bool)
    grid[0:25, 20] = False  # a wall at x = 2.0 with a door for y >= 2.5
    obj = _obj(0, 0.5, 1.0)
    vps = [_vp(0, 3.0, 1.0), _vp(1, 2.5, 3.8)]  # vp 0: closer but behind the wall
    far = object_viewpoint_edges([obj], vps, grid, SPEC, cover_radius_m=1.0)
    assert _pairs(far) == [(0, 1)]
    none = object_viewpoint_edges([obj], vps, grid, SPEC, cover_radius_m=1.0, fallback="none")
    assert none == ()
    grid[:, 20] = False  # close the door: nothing is visible
    strict = object_viewpoint_edges(
        [obj], vps, grid, SPEC, cover_radius_m=1.0, fallback="closest_visible"
    )
    assert strict == ()
    loose = object_viewpoint_edges([obj], vps, grid, SPEC, cover_radius_m=1.0)
    assert _pairs(loose) == [(0, 0)]


def test_edges_with_no_objects_or_viewpoints_are_empty_and_inputs_untouched() -> None:
    grid = np.ones(SPEC.shape, dtype=bool)
    before = grid.copy()
    assert object_viewpoint_edges([], [_vp(0, 1.0, 1.0)], grid, SPEC) == ()
    assert object_viewpoint_edges([_obj(0, 1.0, 1.0)], [], grid, SPEC) == ()
    object_viewpoint_edges([_obj(0, 1.0, 1.0)], [_vp(0, 2.0, 2.0)], grid, SPEC)
    np.testing.assert_array_equal(grid, before)


def test_edge_argument_errors() -> None:
    grid = np.ones(SPEC.shape, dtype=bool)
    objs, vps = [_obj(0, 1.0, 1.0)], [_vp(0, 2.0, 2.0)]
    with pytest.raises(InputError, match=r"see_through must have shape \(40, 60\)"):
        object_viewpoint_edges(objs, vps, np.ones((5, 5), bool), SPEC)
    with pytest.raises(InputTypeError, match="see_through must be a boolean array"):
        object_viewpoint_edges(objs, vps, grid.astype(np.uint8), SPEC)
    with pytest.raises(InputError, match="fallback must be one of"):
        object_viewpoint_edges(objs, vps, grid, SPEC, fallback="any")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="cover_radius_m must be > 0"):
        object_viewpoint_edges(objs, vps, grid, SPEC, cover_radius_m=0.0)
    with pytest.raises(InputTypeError, match=r"objects\[0\] must be an ObjectNode"):
        object_viewpoint_edges([(1.0, 1.0)], vps, grid, SPEC)  # type: ignore[list-item]


@settings(max_examples=30, deadline=None)
@given(
    ox=st.floats(0.5, 5.5),
    oy=st.floats(0.5, 3.5),
    vx=st.floats(0.2, 5.8),
    vy=st.floats(0.2, 3.8),
)
def test_edges_on_an_open_grid_follow_distance_alone(
    ox: float, oy: float, vx: float, vy: float
) -> None:
    grid = np.ones(SPEC.shape, dtype=bool)
    obj = _obj(0, ox, oy)
    d = math.hypot(max(abs(vx - ox) - 0.2, 0.0), max(abs(vy - oy) - 0.2, 0.0))
    edges = object_viewpoint_edges([obj], [_vp(0, vx, vy)], grid, SPEC, fallback="none")
    if d < 2.45:
        assert _pairs(edges) == [(0, 0)]
    elif d > 2.55:
        assert edges == ()
    # with the default fallback the single viewpoint is always linked
    assert _pairs(object_viewpoint_edges([obj], [_vp(0, vx, vy)], grid, SPEC)) == [(0, 0)]


@pytest.mark.parametrize("label_guard", [True, False])
def test_small_objects_on_furniture_are_not_absorbed(label_guard: bool) -> None:
    table: Box = ((3.0, 0.0, 0.25), (1.2, 1.2, 0.5))
    vase: Box = ((2.7, 0.0, 0.575), (0.3, 0.3, 0.15))
    obs, ids = _render([table, vase], 0.0, 0.0, 0.0)
    layer = ObjectLayer(ObjectConfig(label_guard=label_guard, erode_px=0))
    up = layer.integrate(
        obs,
        [
            Detection(mask=ids == 0, label="table", confidence=0.9),
            Detection(mask=ids == 1, label="vase", confidence=0.9),
        ],
    )
    if label_guard:
        assert up.assignments == (0, 1)
        assert [n.label for n in layer.nodes] == ["table", "vase"]
    else:  # the plain overlap rule lets the table swallow the vase
        assert up.assignments == (0, 0)


@pytest.mark.parametrize("contain_share", [0.9, 2.0])
def test_a_sliver_inside_a_nodes_box_merges_into_it(contain_share: float) -> None:
    layer = ObjectLayer(ObjectConfig(contain_share=contain_share))
    # from the front-left: the node's box spans the whole box (front and +y side faces)
    obs, ids = _render([BOX, WALL], 1.5, 2.0, -0.927, step=0)
    layer.integrate(obs, [Detection(mask=ids == 0, label="box", confidence=0.9)])
    # a sliver of the -y side face, far from every point seen so far
    side, ids2 = _render([BOX], 3.25, -2.5, math.pi / 2, step=1)
    with np.errstate(invalid="ignore"):
        p = _world_points(side)
    sliver = (ids2 == 0) & (p[..., 0] > 3.1) & (p[..., 0] < 3.4) & (p[..., 2] < 0.4)
    up = layer.integrate(side, [Detection(mask=sliver, label="box", confidence=0.9)])
    if contain_share <= 1.0:
        assert up.merged == ((0, 1),)
        assert len(layer) == 1
        assert up.assignments == (0,)
    else:  # containment disabled: the sliver overlaps no point of the node
        assert up.created == (1,)
        assert len(layer) == 2


def test_floor_bleed_is_dropped() -> None:
    import cv2

    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    mask = cv2.dilate((ids == 0).astype(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)
    det = Detection(mask=mask, label="box", confidence=0.9)
    kept = instance_points(obs, det, config=ObjectConfig(erode_px=0))
    assert kept[:, 2].min() >= 0.02
    raw = instance_points(obs, det, config=ObjectConfig(erode_px=0, min_height_m=None))
    assert raw[:, 2].min() < 0.01  # the floor around the base is in the mask


@pytest.mark.parametrize("support_ratio", [0.6, 0.0])
def test_bleed_that_later_views_do_not_confirm_is_pruned(support_ratio: float) -> None:
    import cv2

    table: Box = ((3.0, 0.0, 0.25), (1.2, 1.2, 0.5))
    vase: Box = ((2.8, 0.0, 0.6), (0.3, 0.3, 0.2))
    layer = ObjectLayer(ObjectConfig(support_ratio=support_ratio, erode_px=0))
    for step, (x, y, yaw) in enumerate([(0.8, 0.0, 0.0), (0.8, 0.3, -0.1), (0.8, -0.3, 0.1)]):
        obs, ids = _render([table, vase], x, y, yaw, step=step)
        mask = ids == 1
        if step == 0:  # the first mask bleeds 3 px onto the table top around the vase
            mask = cv2.dilate(mask.astype(np.uint8), np.ones((7, 7), np.uint8)).astype(bool)
        layer.integrate(obs, [Detection(mask=mask, label="vase", confidence=0.9)])
    (node,) = [n for n in layer.nodes if n.label == "vase"]
    pts = layer.points(node.id)
    outside = np.any((pts < np.array([2.65, -0.15, 0.5]) - 0.03) | (pts > 2.95 + 0.03), axis=1)
    if support_ratio > 0:
        assert not outside.any()
        assert 2.65 <= node.position[0] <= 2.95
        assert abs(node.position[1]) < 0.03
    else:
        assert outside.any()  # without the support test the bleed stays


def test_frames_whose_width_is_not_a_multiple_of_eight() -> None:
    cam = CameraIntrinsics.from_hfov(width=101, height=77)
    depth = np.full((77, 101), 2.0, dtype=np.float32)
    obs = Observation(
        rgb=np.zeros((77, 101, 3), np.uint8),
        depth=depth,
        camera2world=Pose3D.camera_from_base(0.0, 0.0, 0.0),
        intrinsics=cam,
    )
    mask = np.zeros((77, 101), dtype=bool)
    mask[30:50, 40:60] = True
    pts = instance_points(obs, Detection(mask=mask, label="x", confidence=0.5))
    np.testing.assert_allclose(pts[:, 0], 2.0, atol=1e-6)
    assert instance_points(
        obs, Detection(mask=mask[:, ::-1].copy(), label="x", confidence=0.5)
    ).size


@pytest.mark.parametrize("seed", range(4))
def test_edges_match_a_pair_by_pair_brute_force(seed: int) -> None:
    from strive.geometry import line_cells, line_of_sight, world_to_cell

    rng = np.random.default_rng(seed)
    grid = rng.random(SPEC.shape) > 0.04  # scattered obstacles
    objs = [_obj(i, *rng.uniform([0.3, 0.3], [5.7, 3.7]), size=0.3) for i in range(6)]
    vps = [_vp(i, *rng.uniform([0.1, 0.1], [5.9, 3.9])) for i in range(5)]
    got = set(_pairs(object_viewpoint_edges(objs, vps, grid, SPEC, fallback="none")))
    checked = 0
    for o in objs:
        c = np.asarray(o.position[:2])
        for v in vps:
            p = np.asarray(v.position[:2])
            near = np.clip(p, c - 0.15, c + 0.15)
            d = float(np.hypot(*(p - near)))
            if d > 2.5:
                expected = False
            elif d <= 0.05:
                expected = True
            else:
                end = near + (p - near) / d * 0.05
                a, b = world_to_cell(np.stack([p, end]), SPEC)
                sampled = line_of_sight(grid, a, b)
                cells = line_cells(a, b)
                bresenham = bool(grid[cells[:, 0], cells[:, 1]].all())
                if sampled != bresenham:
                    continue  # the line grazes a diagonal gap: the discrete answer is ambiguous
                expected = sampled
            checked += 1
            assert ((o.id, v.id) in got) == expected, (o.id, v.id)
    assert checked >= 25


@settings(max_examples=60, deadline=None)
@given(
    data=st.lists(
        st.tuples(st.integers(0, 3), st.floats(0.5, 5.0, allow_nan=False)), min_size=1, max_size=40
    ),
    gap=st.floats(0.05, 1.0),
)
def test_batched_depth_gap_equals_the_one_mask_reference(
    data: list[tuple[int, float]], gap: float
) -> None:
    from strive.layers.objects import _depth_gap_keep, _depth_gap_mask

    det = np.array([d for d, _ in data], dtype=np.int64)
    z = np.array([v for _, v in data])
    got = _depth_gap_keep(z, det, gap)
    for i in np.unique(det):
        sel = det == i
        np.testing.assert_array_equal(got[sel], _depth_gap_mask(z[sel], gap))


def test_batched_instances_equal_one_at_a_time() -> None:
    chair_a: Box = ((2.5, 0.25, 0.45), (0.4, 0.4, 0.9))
    chair_b: Box = ((3.5, -0.6, 0.45), (0.4, 0.4, 0.9))
    obs, ids = _render([chair_a, chair_b, BOX, WALL], 0.0, 0.0, 0.0)
    dets = [
        Detection(mask=ids == k, label="x", confidence=0.9) for k in range(3) if (ids == k).any()
    ]
    layer = ObjectLayer()
    layer.integrate(obs, dets)
    for node, det in zip(layer.nodes, dets, strict=True):
        alone = instance_points(obs, det)
        np.testing.assert_allclose(np.sort(layer.points(node.id), axis=0), np.sort(alone, axis=0))


def test_masks_mostly_beyond_the_depth_range_are_skipped() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    depth = obs.depth.copy()
    mask = ids == 0
    rows = np.flatnonzero(mask.any(axis=1))
    depth[rows[0] : rows[0] + (rows[-1] - rows[0]) * 4 // 5] = 0.0  # 80 % of the box invalid
    far = Observation(rgb=obs.rgb, depth=depth, camera2world=obs.camera2world, intrinsics=CAM)
    det = Detection(mask=mask, label="box", confidence=0.9)
    assert ObjectLayer().integrate(far, [det]).skipped_no_depth == 1
    lenient = ObjectLayer(ObjectConfig(min_valid_share=0.0)).integrate(far, [det])
    assert (lenient.skipped_no_depth, lenient.assignments) == (0, (0,))


def test_labels_are_canonical_when_they_enter_the_layer() -> None:
    obs, ids = _render([BOX], 0.0, 0.0, 0.0)
    layer = ObjectLayer()
    for label in ("Potted Plant", "plants", "a houseplant"):
        layer.integrate(obs, [Detection(mask=ids == 0, label=label, confidence=0.9)])
    node = layer.node(0)
    assert len(layer) == 1  # one node: the label guard compares canonical labels
    assert node.label == "plant"
    assert set(node.label_votes) == {"plant"}
    assert layer.candidates("Plant") == layer.candidates("potted plants") == [0]
    assert layer.candidates("chair") == []


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), radius=st.floats(0.01, 0.6))
def test_box_pruned_distances_equal_the_plain_kd_tree_query(seed: int, radius: float) -> None:
    from scipy.spatial import cKDTree

    from strive.layers.objects import _near_distances

    rng = np.random.default_rng(seed)
    other = rng.uniform(0.0, 1.0, (int(rng.integers(1, 61)), 3))
    pts = rng.uniform(0.0, 1.0, (int(rng.integers(1, 81)), 3))
    pts[:, 0] += rng.uniform(-1.5, 1.5)  # from overlapping the set to far beside it
    # points exactly on the grown box face are included in the query
    pts[0] = other.max(axis=0) + np.array([radius, 0.0, 0.0])
    plain, _ = cKDTree(other).query(pts, k=1, distance_upper_bound=radius)
    pruned = _near_distances(
        pts, other.min(axis=0), other.max(axis=0), radius, lambda: cKDTree(other)
    )
    np.testing.assert_array_equal(pruned, plain)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    radius=st.floats(0.01, 0.6),
    at_least=st.floats(0.0, 1.0),
)
def test_distances_are_skipped_only_when_the_share_cannot_reach_at_least(
    seed: int, radius: float, at_least: float
) -> None:
    from scipy.spatial import cKDTree

    from strive.layers.objects import _near_distances

    rng = np.random.default_rng(seed)
    other = rng.uniform(0.0, 1.0, (int(rng.integers(1, 61)), 3))
    pts = rng.uniform(0.0, 1.0, (int(rng.integers(1, 81)), 3))
    pts[:, 0] += rng.uniform(-1.5, 1.5)
    plain, _ = cKDTree(other).query(pts, k=1, distance_upper_bound=radius)
    share = np.count_nonzero(np.isfinite(plain)) / pts.shape[0]
    got = _near_distances(
        pts,
        other.min(axis=0),
        other.max(axis=0),
        radius,
        lambda: cKDTree(other),
        at_least=at_least,
    )
    if got is None:
        assert share < at_least
    else:
        np.testing.assert_array_equal(got, plain)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 300))
def test_bounds_and_all3_equal_the_numpy_reductions(seed: int, n: int) -> None:
    from strive.layers.objects import _all3, _bounds

    rng = np.random.default_rng(seed)
    p = rng.normal(0.0, 3.0, (n, 3))
    lo, hi = _bounds(p)
    np.testing.assert_array_equal(lo, p.min(axis=0))
    np.testing.assert_array_equal(hi, p.max(axis=0))
    b = p > rng.normal(0.0, 1.0, 3)
    np.testing.assert_array_equal(_all3(b), b.all(axis=1))


class _UncachedLayer(ObjectLayer):
    """The reference: node overlaps recomputed every time they are asked."""

    def _node_overlaps(self, a: _Track, b: _Track) -> bool:
        return self._reaches(a.points, self._lo[b.id], self._hi[b.id], b.kdtree)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_cached_node_overlaps_give_the_same_layer_as_recomputing(seed: int) -> None:
    rng = np.random.default_rng(seed)
    # a cluster of touching and nearby boxes, seen from several poses with mixed labels
    boxes: list[Box] = []
    for _ in range(int(rng.integers(2, 5))):
        c = (float(rng.uniform(2.0, 3.0)), float(rng.uniform(-0.6, 0.6)), 0.0)
        sx, sy, sz = (float(v) for v in rng.uniform(0.2, 0.7, 3))
        boxes.append(((c[0], c[1], sz / 2.0), (sx, sy, sz)))
    labels = ["box", "chair", "table"]
    fast, plain = ObjectLayer(), _UncachedLayer()
    for step in range(8):
        x, y = float(rng.uniform(0.0, 1.0)), float(rng.uniform(-1.0, 1.0))
        obs, ids = _render(boxes, x, y, float(rng.uniform(-0.4, 0.4)), step=step)
        dets = [
            Detection(
                mask=ids == k,
                label=labels[int(rng.integers(3))],
                confidence=float(rng.uniform(0.3, 1)),
            )
            for k in range(len(boxes))
            if np.count_nonzero(ids == k) >= 20
        ]
        assert fast.integrate(obs, dets) == plain.integrate(obs, dets)
    assert fast.nodes == plain.nodes
    for n in fast.nodes:
        np.testing.assert_array_equal(fast.points(n.id), plain.points(n.id))


def test_unreject_makes_a_rejected_node_a_candidate_again() -> None:
    obs, ids = _render([BOX, WALL], 0.0, 0.0, 0.0)
    layer = ObjectLayer()
    layer.integrate(obs, [Detection(mask=ids == 0, label="bed", confidence=0.6)])
    assert layer.reject(0).rejected
    assert layer.candidates("bed") == []
    node = layer.unreject(0)
    assert not node.rejected
    assert node.id == 0
    assert layer.candidates("bed") == [0]
    assert not layer.unreject(0).rejected  # clearing twice changes nothing
