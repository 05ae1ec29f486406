"""The one pair of world <-> cell converters (rows along +y, columns along +x)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from strive.core import GridSpec, InputError
from strive.geometry import cell_to_world, cells_in_bounds, world_to_cell


@st.composite
def specs(draw: st.DrawFn) -> GridSpec:
    return GridSpec(
        origin_xy=(draw(st.floats(-50, 50)), draw(st.floats(-50, 50))),
        resolution_m=draw(st.sampled_from([0.01, 0.025, 0.05, 0.1, 0.2, 0.25, 1.0])),
        shape=(draw(st.integers(1, 300)), draw(st.integers(1, 300))),
    )


def test_inline_values_rows_follow_y() -> None:
    spec = GridSpec(origin_xy=(-1.0, -2.0), resolution_m=0.5, shape=(8, 4))
    assert world_to_cell([0.1, 0.3], spec).tolist() == [4, 2]
    assert world_to_cell([[-1.0, -2.0], [-0.51, -1.49], [0.99, 1.99]], spec).tolist() == [
        [0, 0],
        [1, 0],
        [7, 3],
    ]
    # the lower-left corner of cell (0, 0) is the origin; its centre is half a cell in
    assert cell_to_world([0, 0], spec).tolist() == [-0.75, -1.75]
    assert cell_to_world([[7, 3]], spec).tolist() == [[0.75, 1.75]]


def test_points_outside_map_to_cells_outside() -> None:
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=1.0, shape=(3, 4))
    cells = world_to_cell([[-0.5, 0.5], [4.0, 0.5], [0.5, 3.0], [3.99, 2.99]], spec)
    assert cells.tolist() == [[0, -1], [0, 4], [3, 0], [2, 3]]
    assert cells_in_bounds(cells, spec).tolist() == [False, False, False, True]


def test_batch_shapes_preserved() -> None:
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(10, 10))
    xy = np.zeros((2, 5, 2))
    assert world_to_cell(xy, spec).shape == (2, 5, 2)
    assert world_to_cell(xy, spec).dtype == np.int64
    assert cell_to_world(np.zeros((3, 2), dtype=int), spec).dtype == np.float64
    assert cells_in_bounds(np.zeros((4, 1, 2), dtype=int), spec).shape == (4, 1)


@pytest.mark.parametrize("fn", [world_to_cell, cell_to_world, cells_in_bounds])
@pytest.mark.parametrize(
    ("value", "pattern"),
    [
        (np.zeros((3, 3)), r"must have shape \(\.\.\., 2\); got shape \(3, 3\)"),
        (5.0, r"must have shape \(\.\.\., 2\); got shape \(\)"),
    ],
)
def test_bad_shapes_name_the_parameter(fn: object, value: object, pattern: str) -> None:
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.1, shape=(10, 10))
    name = "xy" if fn is world_to_cell else "cells"
    with pytest.raises(InputError, match=f"^{name} {pattern}$"):
        fn(value, spec)  # type: ignore[operator]


@given(specs(), st.data())
def test_cell_world_cell_round_trip(spec: GridSpec, data: st.DataObject) -> None:
    cells = data.draw(
        hnp.arrays(
            np.int64,
            st.tuples(st.integers(1, 20), st.just(2)),
            elements=st.integers(-5, max(spec.shape) + 5),
        )
    )
    np.testing.assert_array_equal(world_to_cell(cell_to_world(cells, spec), spec), cells)


@given(
    specs(),
    st.lists(st.tuples(st.floats(-100, 100), st.floats(-100, 100)), min_size=1, max_size=20),
)
def test_world_cell_world_within_half_cell(spec: GridSpec, pts: list[tuple[float, float]]) -> None:
    xy = np.array(pts)
    back = cell_to_world(world_to_cell(xy, spec), spec)
    tol = spec.resolution_m / 2 + 1e-9 * (1 + np.abs(xy))
    assert np.all(np.abs(back - xy) <= tol)


@given(
    specs(),
    st.lists(st.tuples(st.floats(-100, 100), st.floats(-100, 100)), min_size=1, max_size=20),
)
def test_in_bounds_iff_inside_extent(spec: GridSpec, pts: list[tuple[float, float]]) -> None:
    xy = np.array(pts)
    x0, y0, x1, y1 = spec.extent_xy
    eps = 1e-9 * (1 + np.abs(xy).max())
    inside = cells_in_bounds(world_to_cell(xy, spec), spec)
    clearly_in = (
        (xy[:, 0] > x0 + eps)
        & (xy[:, 0] < x1 - eps)
        & (xy[:, 1] > y0 + eps)
        & (xy[:, 1] < y1 - eps)
    )
    clearly_out = (
        (xy[:, 0] < x0 - eps)
        | (xy[:, 0] > x1 + eps)
        | (xy[:, 1] < y0 - eps)
        | (xy[:, 1] > y1 + eps)
    )
    assert np.all(inside[clearly_in])
    assert not np.any(inside[clearly_out])


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast:RuntimeWarning")
@given(specs(), st.sampled_from([np.nan, np.inf, -np.inf, 1e30, -1e30]), st.floats(-10, 10))
def test_non_finite_or_huge_points_never_land_in_the_grid(
    spec: GridSpec, bad: float, good: float
) -> None:
    xy = np.array([[bad, good], [good, bad]])
    assert not cells_in_bounds(world_to_cell(xy, spec), spec).any()
