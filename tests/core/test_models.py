"""GridSpec, the node models and Observation: validation, immutability and round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from strive.core import (
    CameraIntrinsics,
    GridSpec,
    InputError,
    InputTypeError,
    ObjectNode,
    Observation,
    Pose3D,
    RoomNode,
    ViewpointNode,
)
from strive.core.errors import ConfigurationError


# GridSpec ----------------------------------------------------------------------------------
def test_grid_spec_extent_and_area() -> None:
    spec = GridSpec(origin_xy=(-1.0, 2.0), resolution_m=0.05, shape=(40, 100))
    assert spec.extent_xy == pytest.approx((-1.0, 2.0, 4.0, 4.0))
    assert spec.cell_area_m2 == pytest.approx(0.0025)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"resolution_m": 0.0}, "resolution_m"),
        ({"resolution_m": -0.1}, "resolution_m"),
        ({"shape": (0, 10)}, r"shape must be positive; got \(0, 10\)"),
        ({"shape": (10,)}, "shape"),
        ({"origin_xy": (math.nan, 0.0)}, "origin_xy must be finite"),
        ({"cells": 3}, "Extra inputs are not permitted"),
    ],
)
def test_grid_spec_rejects(kwargs: dict[str, object], pattern: str) -> None:
    base: dict[str, object] = {"origin_xy": (0.0, 0.0), "resolution_m": 0.1, "shape": (10, 10)}
    with pytest.raises(ConfigurationError, match=pattern):
        GridSpec(**{**base, **kwargs})  # type: ignore[arg-type]


def test_grid_spec_is_frozen_and_hashable() -> None:
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(10, 10))
    with pytest.raises(ValidationError, match="frozen"):
        spec.resolution_m = 0.2  # type: ignore[misc]
    assert hash(spec) == hash(GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(10, 10)))


# nodes -------------------------------------------------------------------------------------
def test_nodes_update_by_copy() -> None:
    vp = ViewpointNode(id=0, position=(1.0, 2.0, 0.0))
    vp2 = vp.model_copy(update={"visited": True})
    assert (vp.visited, vp2.visited) == (False, True)
    with pytest.raises(ValidationError, match="frozen"):
        vp.visited = True  # type: ignore[misc]


@pytest.mark.parametrize(
    ("factory", "pattern"),
    [
        (lambda: ObjectNode(id=-1, label="a", confidence=0.5, position=(0, 0, 0)), "id"),
        (lambda: ObjectNode(id=0, label="a", confidence=1.5, position=(0, 0, 0)), "confidence"),
        (
            lambda: ObjectNode(id=0, label="a", confidence=0.5, position=(0, math.inf, 0)),
            "position must be finite",
        ),
        (
            lambda: ObjectNode(
                id=0, label="a", confidence=0.5, position=(0, 0, 0), size=(math.nan, 0, 0)
            ),
            "size must be finite",
        ),
        (
            lambda: ObjectNode(id=0, label="a", confidence=0.5, position=(0, 0, 0), n_points=-1),
            "n_points",
        ),
        (lambda: ViewpointNode(id=0, position=(math.nan, 0, 0)), "position must be finite"),
        (lambda: ViewpointNode(id=0, position=(0, 0, 0), frontier_cells=-2), "frontier_cells"),
        (
            lambda: ViewpointNode(id=0, position=(0, 0, 0), owner="me"),
            "Extra inputs are not permitted",
        ),
        (lambda: RoomNode(id=0, area_m2=-1.0), "area_m2"),
    ],
)
def test_node_validation(factory: object, pattern: str) -> None:
    with pytest.raises(ConfigurationError, match=pattern):
        factory()  # type: ignore[operator]


def test_node_json_round_trip() -> None:
    node = ObjectNode(
        id=3,
        label='chair "quoted" </s>',
        confidence=0.25,
        position=(1.0, 2.0, 0.5),
        label_votes={"chair": 0.3, "sofa": 0.1},
        n_points=40,
    )
    assert ObjectNode.model_validate_json(node.model_dump_json()) == node


# Observation -------------------------------------------------------------------------------
CAM = CameraIntrinsics.from_hfov(width=8, height=6)


def _obs(**kw: object) -> Observation:
    args: dict[str, object] = {
        "rgb": np.zeros((6, 8, 3), dtype=np.uint8),
        "depth": np.ones((6, 8), dtype=np.float32),
        "camera2world": Pose3D.camera_from_base(0.0, 0.0, 0.0),
        "intrinsics": CAM,
    }
    args.update(kw)
    return Observation(**args)  # type: ignore[arg-type]


def test_observation_accepts_float64_depth_as_float32() -> None:
    depth = np.full((6, 8), 2.0)
    obs = _obs(depth=depth, step=4)
    assert obs.depth.dtype == np.float32
    assert obs.shape == (6, 8)
    assert obs.step == 4
    assert depth.dtype == np.float64  # caller's array untouched


def test_observation_keeps_nan_depth_as_data() -> None:
    depth = np.ones((6, 8), dtype=np.float32)
    depth[0, 0] = np.nan
    assert np.isnan(_obs(depth=depth).depth[0, 0])


@pytest.mark.parametrize(
    ("kw", "exc", "pattern"),
    [
        (
            {"rgb": np.zeros((6, 8, 3), dtype=np.float32)},
            InputTypeError,
            r"^rgb must have dtype uint8; got float32$",
        ),
        ({"rgb": np.zeros((6, 8), dtype=np.uint8)}, InputError, r"^rgb must have 3 dimensions"),
        (
            {"rgb": np.zeros((5, 8, 3), dtype=np.uint8)},
            InputError,
            r"^rgb must have shape \(6, 8, 3\) to match intrinsics; got \(5, 8, 3\)$",
        ),
        (
            {"depth": np.ones((6, 8), dtype=np.uint16)},
            InputTypeError,
            r"^depth must be a float array in metres; got dtype uint16$",
        ),
        (
            {"depth": np.ones((8, 6), dtype=np.float32)},
            InputError,
            r"^depth must have shape \(6, 8\) to match intrinsics; got \(8, 6\)$",
        ),
        (
            {"camera2world": np.eye(4)},
            InputTypeError,
            r"^camera2world must be a Pose3D; got ndarray$",
        ),
    ],
)
def test_observation_rejects(kw: dict[str, object], exc: type[Exception], pattern: str) -> None:
    with pytest.raises(exc, match=pattern):
        _obs(**kw)


def test_observation_is_frozen() -> None:
    obs = _obs()
    with pytest.raises(AttributeError, match="cannot assign"):
        obs.step = 2  # type: ignore[misc]
