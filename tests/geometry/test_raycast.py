"""Line of sight and ray casting on boolean grids, cross-checked against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.typing import NDArray

from strive.core import InputError, InputTypeError
from strive.geometry import cast_rays, line_cells, line_of_sight, lines_of_sight

grids = hnp.arrays(
    np.bool_,
    st.tuples(st.integers(1, 12), st.integers(1, 12)),
    elements=st.sampled_from([True, True, True, False]),
)


def test_inline_line_of_sight() -> None:
    free = np.ones((5, 5), dtype=bool)
    free[2, 2] = False
    assert line_of_sight(free, (0, 0), (4, 4)) is False
    assert line_of_sight(free, (0, 0), (0, 4)) is True
    assert line_of_sight(free, (2, 0), (2, 1)) is True
    assert line_of_sight(free, (2, 2), (2, 2)) is False  # a blocked start is never clear
    assert line_of_sight(free, (0, 0), (0, 5)) is False  # leaving the grid is not clear


def test_line_cells_inline() -> None:
    assert line_cells((0, 0), (1, 5)).tolist() == [[0, 0], [0, 1], [0, 2], [1, 3], [1, 4], [1, 5]]
    assert line_cells((3, 3), (3, 3)).tolist() == [[3, 3]]
    assert line_cells((2, 0), (0, 0)).tolist() == [[2, 0], [1, 0], [0, 0]]


def _brute_force_clear(
    free: NDArray[np.bool_], a: NDArray[np.float64], b: NDArray[np.float64]
) -> bool:
    """A slow, obviously correct reference: sample densely, round to the nearest cell."""
    n = int(math.ceil(np.hypot(*(b - a)) * 2)) + 1
    h, w = free.shape
    for t in np.linspace(0.0, 1.0, n + 1):
        p = a + (b - a) * t
        r, c = int(np.rint(p[0])), int(np.rint(p[1]))
        if not (0 <= r < h and 0 <= c < w and free[r, c]):
            return False
    return True


@given(grids, st.data())
def test_line_of_sight_matches_brute_force(free: NDArray[np.bool_], data: st.DataObject) -> None:
    h, w = free.shape
    cell = st.tuples(st.integers(0, h - 1), st.integers(0, w - 1))
    pairs = data.draw(st.lists(st.tuples(cell, cell), min_size=1, max_size=10))
    for a, b in pairs:
        want = _brute_force_clear(free, np.array(a, dtype=float), np.array(b, dtype=float))
        assert line_of_sight(free, a, b) is want
        assert lines_of_sight(free, [a], [b]).tolist() == [want]


def test_batch_answer_does_not_depend_on_other_segments() -> None:
    free = np.array([[0, 0], [0, 0], [1, 0], [1, 0], [0, 1], [0, 1]], dtype=bool)
    alone = line_of_sight(free, (2, 0), (5, 1))
    batched = lines_of_sight(free, [[0, 0], [2, 0]], [[4, 0], [5, 1]])[1]
    assert bool(batched) is alone


@given(grids, st.data())
def test_clear_line_is_at_least_as_strict_as_bresenham(
    free: NDArray[np.bool_], data: st.DataObject
) -> None:
    h, w = free.shape
    a = data.draw(st.tuples(st.integers(0, h - 1), st.integers(0, w - 1)))
    b = data.draw(st.tuples(st.integers(0, h - 1), st.integers(0, w - 1)))
    if line_of_sight(free, a, b):
        cells = line_cells(a, b)
        assert free[cells[:, 0], cells[:, 1]].all()


@given(st.integers(1, 15), st.integers(1, 15), st.data())
def test_everything_visible_on_free_grid(h: int, w: int, data: st.DataObject) -> None:
    free = np.ones((h, w), dtype=bool)
    cell = st.tuples(st.integers(0, h - 1), st.integers(0, w - 1))
    a, b = data.draw(cell), data.draw(cell)
    assert line_of_sight(free, a, b)


def test_lines_of_sight_empty_and_many() -> None:
    free = np.ones((4, 4), dtype=bool)
    assert lines_of_sight(free, np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)
    rng = np.random.default_rng(0)
    starts = rng.integers(0, 4, size=(5000, 2))  # more than one internal chunk
    assert lines_of_sight(free, starts, starts[::-1]).all()


def test_cast_rays_inline() -> None:
    free = np.ones((11, 11), dtype=bool)
    free[:, 6] = False  # a wall along column 6
    angles, ranges = cast_rays(free, (5, 2), n_rays=4, max_range_cells=4.0)
    np.testing.assert_allclose(angles, [0.0, math.pi / 2, math.pi, 3 * math.pi / 2])
    # +x: columns 2.5 .. 5 are free, rint(5.5) = 6 hits the wall
    # +y (rows up): four cells of free space, the full range
    # -x: column -0.5 rounds to 0 (inside), column -1 leaves the grid
    # -y: rows 5 -> 1 are free, the full range
    assert ranges.tolist() == [3.0, 4.0, 2.5, 4.0]


def test_cast_rays_blocked_origin_and_full_range() -> None:
    free = np.ones((21, 21), dtype=bool)
    _, ranges = cast_rays(free, (10, 10), n_rays=72, max_range_cells=8.0)
    assert ranges.shape == (72,)
    assert np.all(ranges == 8.0)
    free[10, 10] = False
    _, ranges = cast_rays(free, (10, 10), n_rays=8, max_range_cells=8.0)
    assert np.all(ranges == 0.0)


@given(grids, st.data(), st.integers(1, 36), st.floats(0.5, 10.0))
def test_cast_rays_ranges_stay_in_free_space(
    free: NDArray[np.bool_], data: st.DataObject, n_rays: int, max_range: float
) -> None:
    h, w = free.shape
    origin = np.array(
        [data.draw(st.floats(0, h - 1)), data.draw(st.floats(0, w - 1))], dtype=np.float64
    )
    angles, ranges = cast_rays(free, origin, n_rays=n_rays, max_range_cells=max_range)
    assert angles.shape == ranges.shape == (n_rays,)
    assert np.all((ranges >= 0) & (ranges <= max_range + 1e-9))
    for ang, rng_ in zip(angles, ranges, strict=True):
        if rng_ == 0:
            continue  # blocked at once (or the origin itself is blocked)
        # every sample up to the range is a free cell
        for s in np.arange(0.0, rng_ + 1e-9, 0.5):
            r = int(np.rint(origin[0] + math.sin(ang) * s))
            c = int(np.rint(origin[1] + math.cos(ang) * s))
            assert 0 <= r < h
            assert 0 <= c < w
            assert free[r, c]


@pytest.mark.parametrize(
    ("call", "exc", "pattern"),
    [
        (
            lambda f: line_of_sight(f.astype(int), (0, 0), (1, 1)),
            InputTypeError,
            r"^free must be a boolean array",
        ),
        (
            lambda f: line_of_sight(f[0], (0, 0), (1, 1)),
            InputError,
            r"^free must have 2 dimensions",
        ),
        (
            lambda f: lines_of_sight(f, [[0, 0]], [[1, 1], [2, 2]]),
            InputError,
            r"^starts and ends must both have shape \(N, 2\)",
        ),
        (
            lambda f: lines_of_sight(f, [[0, 0, 0]], [[1, 1, 1]]),
            InputError,
            r"^starts and ends must both have shape \(N, 2\)",
        ),
        (
            lambda f: lines_of_sight(f, [[0, 0]], [[1, 1]], step_cells=0),
            InputError,
            r"^step_cells must be > 0; got 0\.0$",
        ),
        (lambda f: line_cells((0, 0, 0), (1, 1)), InputError, r"^start must have shape \(2\)"),
        (
            lambda f: cast_rays(f, (0, 0, 0), max_range_cells=2.0),
            InputError,
            r"^origin must have shape \(2\)",
        ),
        (
            lambda f: cast_rays(f, (0, 0), n_rays=0, max_range_cells=2.0),
            InputError,
            r"^n_rays must be >= 1; got 0$",
        ),
        (
            lambda f: cast_rays(f, (0, 0), max_range_cells=math.nan),
            InputError,
            r"^max_range_cells must be finite; got nan$",
        ),
    ],
)
def test_raycast_errors(call: object, exc: type[Exception], pattern: str) -> None:
    free = np.ones((4, 4), dtype=bool)
    with pytest.raises(exc, match=pattern):
        call(free)  # type: ignore[operator]
