"""Contract over the whole geometry family: inputs are never modified, results are new arrays.

Every function is called once with writable inputs (compared with copies afterwards) and once
with read-only inputs (any write would raise).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.typing import NDArray

import strive.geometry as geometry
from strive.core import CameraIntrinsics, GridSpec, InputError, Pose3D
from strive.geometry import (
    camera_rays,
    cast_rays,
    cell_to_world,
    cells_in_bounds,
    depth_to_points,
    intrinsics_matrix,
    line_cells,
    line_of_sight,
    lines_of_sight,
    mask_to_polygons,
    normalised_coords,
    pixel_rays,
    pixels_to_points,
    polygon_to_mask,
    project_camera_points,
    project_points,
    resample_to_grid,
    split_heading,
    valid_depth_mask,
    visible_box,
    world_to_cell,
    wrap_angle,
)

CAM = CameraIntrinsics.from_hfov(width=8, height=6)
POSE = Pose3D.camera_from_base(0.2, 0.1, 0.4, pitch_rad=0.2)
SPEC = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.5, shape=(6, 6))


def _depth() -> NDArray[np.float32]:
    d = np.linspace(0.0, 6.0, 48, dtype=np.float32).reshape(6, 8)
    d[0, 0], d[1, 1], d[2, 2] = np.nan, np.inf, -np.inf
    return d


def _free() -> NDArray[np.bool_]:
    f = np.ones((6, 6), dtype=bool)
    f[2, 3] = False
    return f


def _mask() -> NDArray[np.bool_]:
    m = np.zeros((6, 6), dtype=bool)
    m[1:4, 1:5] = True
    return m


# name -> (function, positional array arguments, keyword arguments)
CASES: dict[str, tuple[Callable[..., Any], Callable[[], list[Any]], dict[str, Any]]] = {
    "valid_depth_mask": (valid_depth_mask, lambda: [_depth()], {}),
    "depth_to_points": (depth_to_points, lambda: [_depth(), CAM, POSE], {"stride": 2}),
    "depth_to_points_float32": (
        depth_to_points,
        lambda: [_depth(), CAM, POSE],
        {"stride": 2, "dtype": np.float32},
    ),
    "intrinsics_matrix": (intrinsics_matrix, lambda: [CAM], {}),
    "pixel_rays": (pixel_rays, lambda: [CAM], {"stride": 2, "dtype": np.float32}),
    "camera_rays": (camera_rays, lambda: [CAM], {"dtype": np.float32}),
    "normalised_coords": (normalised_coords, lambda: [np.array([1, 5]), np.array([0, 7]), CAM], {}),
    "project_camera_points": (
        project_camera_points,
        lambda: [np.array([[1.0, 2.0, 0.5], [3.0, 0.0, 1.0]]), CAM],
        {},
    ),
    "visible_box": (
        visible_box,
        lambda: [np.array([[2.0, 0.0, 0.4]] * 6), CAM, POSE],
        {"min_points": 1},
    ),
    "pixels_to_points": (
        pixels_to_points,
        lambda: [_depth(), CAM, POSE, np.array([3, 4]), np.array([5, 6])],
        {},
    ),
    "project_points": (
        project_points,
        lambda: [np.array([[1.0, 2.0, 0.5], [3.0, 0.0, 1.0]]), CAM, POSE],
        {},
    ),
    "split_heading": (split_heading, lambda: [POSE.rotation], {}),
    "world_to_cell": (world_to_cell, lambda: [np.array([[0.3, 1.7], [-1.0, 9.0]]), SPEC], {}),
    "cell_to_world": (cell_to_world, lambda: [np.array([[1, 2], [5, 5]]), SPEC], {}),
    "cells_in_bounds": (cells_in_bounds, lambda: [np.array([[1, 2], [9, 5]]), SPEC], {}),
    "resample_to_grid": (
        resample_to_grid,
        lambda: [
            np.arange(36).reshape(6, 6),
            SPEC,
            GridSpec(origin_xy=(-0.5, 0.0), resolution_m=0.5, shape=(6, 8)),
        ],
        {},
    ),
    "line_cells": (line_cells, lambda: [np.array([0, 0]), np.array([5, 3])], {}),
    "line_of_sight": (line_of_sight, lambda: [_free(), np.array([0, 0]), np.array([5, 5])], {}),
    "lines_of_sight": (
        lines_of_sight,
        lambda: [_free(), np.array([[0, 0], [1, 1]]), np.array([[5, 5], [1, 4]])],
        {},
    ),
    "cast_rays": (cast_rays, lambda: [_free(), np.array([1.0, 1.0])], {"max_range_cells": 4.0}),
    "mask_to_polygons": (mask_to_polygons, lambda: [_mask(), SPEC], {}),
    "polygon_to_mask": (polygon_to_mask, lambda: [mask_to_polygons(_mask(), SPEC)[0], SPEC], {}),
    "wrap_angle": (wrap_angle, lambda: [np.array([0.5, 4.0, -7.0])], {}),
}


def test_every_public_geometry_function_is_covered() -> None:
    functions = {n for n in geometry.__all__ if callable(getattr(geometry, n))}
    assert functions == {n.removesuffix("_float32") for n in CASES}


def _arrays(args: list[Any]) -> list[NDArray[Any]]:
    return [a for a in args if isinstance(a, np.ndarray)]


def _outputs(result: Any) -> list[NDArray[Any]]:
    if isinstance(result, np.ndarray):
        return [result]
    if isinstance(result, tuple):
        return [r for r in result if isinstance(r, np.ndarray)]
    return []


@pytest.mark.parametrize("name", sorted(CASES))
def test_inputs_not_modified(name: str) -> None:
    fn, make, kwargs = CASES[name]
    args = make()
    copies = [a.copy() for a in _arrays(args)]
    result = fn(*args, **kwargs)
    for before, after in zip(copies, _arrays(args), strict=True):
        np.testing.assert_array_equal(after, before)
    for out in _outputs(result):
        assert not any(np.shares_memory(out, a) for a in _arrays(args))


@pytest.mark.parametrize("name", sorted(CASES))
def test_read_only_inputs_accepted(name: str) -> None:
    fn, make, kwargs = CASES[name]
    args = make()
    for a in _arrays(args):
        a.setflags(write=False)
    fn(*args, **kwargs)


@given(
    hnp.arrays(
        np.float32,
        (6, 8),
        elements=st.one_of(
            st.floats(0.0, 8.0, width=32), st.sampled_from([math.nan, math.inf, -math.inf])
        ),
    )
)
def test_depth_functions_never_modify_depth(depth: NDArray[np.float32]) -> None:
    before = depth.copy()
    valid_depth_mask(depth)
    depth_to_points(depth, CAM, POSE)
    with np.errstate(invalid="ignore"):  # documented: no validity filtering here
        pixels_to_points(depth, CAM, POSE, [0, 5], [0, 7])
    np.testing.assert_array_equal(depth, before)


@given(
    hnp.arrays(np.float32, (6, 8), elements=st.floats(0.5, 5.0, width=32)),
)
def test_float32_back_projection_matches_float64(depth: NDArray[np.float32]) -> None:
    fast = depth_to_points(depth, CAM, POSE, dtype=np.float32)
    exact = depth_to_points(depth, CAM, POSE)
    assert fast.dtype == np.float32
    assert exact.dtype == np.float64
    np.testing.assert_allclose(fast, exact, atol=1e-5)  # 10 µm over the 5 m depth range


def test_float_dtype_is_checked() -> None:
    with pytest.raises(InputError, match="dtype must be float32 or float64; got int64"):
        depth_to_points(_depth(), CAM, POSE, dtype=np.int64)
