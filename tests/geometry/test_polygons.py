"""Mask <-> polygon conversion in world metres."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.typing import NDArray

from strive.core import GridSpec, InputError, InputTypeError
from strive.geometry import mask_to_polygons, polygon_to_mask

SPEC = GridSpec(origin_xy=(-1.0, 2.0), resolution_m=0.1, shape=(12, 12))


def test_rectangle_inline() -> None:
    m = np.zeros(SPEC.shape, dtype=bool)
    m[2:6, 3:8] = True  # rows 2..5 (y), cols 3..7 (x)
    (poly,) = mask_to_polygons(m, SPEC)
    assert poly.area == pytest.approx(20 * 0.01)
    assert poly.bounds == pytest.approx((-0.7, 2.2, -0.2, 2.6))
    np.testing.assert_array_equal(polygon_to_mask(poly, SPEC), m)


def test_hole_and_order() -> None:
    m = np.zeros(SPEC.shape, dtype=bool)
    m[1:10, 1:10] = True
    m[4:6, 4:6] = False  # a hole of 4 cells
    m[11, 11] = True  # a small second component
    polys = mask_to_polygons(m, SPEC)
    assert [round(p.area / SPEC.cell_area_m2) for p in polys] == [77, 1]
    assert len(polys[0].interiors) == 1
    np.testing.assert_array_equal(polygon_to_mask(polys[0], SPEC), m & ~_single(11, 11))
    assert [round(p.area, 6) for p in mask_to_polygons(m, SPEC, min_area_m2=0.05)] == [0.77]


def _single(r: int, c: int) -> NDArray[np.bool_]:
    out = np.zeros(SPEC.shape, dtype=bool)
    out[r, c] = True
    return out


def test_empty_mask_gives_empty_list() -> None:
    assert mask_to_polygons(np.zeros(SPEC.shape, dtype=bool), SPEC) == []


def test_simplify_keeps_rectangles() -> None:
    m = np.zeros(SPEC.shape, dtype=bool)
    m[2:9, 2:9] = True
    (poly,) = mask_to_polygons(m, SPEC, simplify_m=0.05)
    assert len(poly.exterior.coords) == 5
    assert poly.area == pytest.approx(0.49)


masks = hnp.arrays(np.bool_, (8, 8), elements=st.booleans())


@given(masks)
def test_total_area_equals_cell_count(m: NDArray[np.bool_]) -> None:
    spec = GridSpec(origin_xy=(3.0, -4.0), resolution_m=0.05, shape=(8, 8))
    polys = mask_to_polygons(m, spec)
    assert sum(p.area for p in polys) == pytest.approx(m.sum() * spec.cell_area_m2)
    assert all(p.is_valid for p in polys)


@given(masks)
def test_mask_polygon_mask_round_trip(m: NDArray[np.bool_]) -> None:
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.25, shape=(8, 8))
    out = np.zeros(spec.shape, dtype=bool)
    for p in mask_to_polygons(m, spec):
        out |= polygon_to_mask(p, spec)
    np.testing.assert_array_equal(out, m)


def test_mask_errors() -> None:
    with pytest.raises(InputTypeError, match=r"^mask must be a boolean array"):
        mask_to_polygons(np.ones((3, 3)), SPEC)
    with pytest.raises(InputError, match=r"^mask must have 2 dimensions"):
        mask_to_polygons(np.ones(3, dtype=bool), SPEC)


def test_many_holes_stay_with_their_own_outline() -> None:
    # Three rooms with 3, 5 and 7 one-cell speckle holes, and an island inside the first room's
    # big hole: every hole is traced (exact areas) and lands in the polygon that encloses it.
    spec = GridSpec(origin_xy=(0.5, -0.5), resolution_m=0.05, shape=(40, 60))
    m = np.zeros(spec.shape, dtype=bool)
    m[1:20, 1:28] = True
    m[5:15, 5:15] = False  # the big hole
    m[8:11, 8:11] = True  # an island inside it
    m[22:39, 1:28] = True
    m[1:39, 31:59] = True
    holes = {0: [(2, 20), (17, 22), (3, 25)], 1: [(24, 3 + 4 * k) for k in range(5)]}
    holes[2] = [(3 + 5 * k, 40) for k in range(7)]
    for cells in holes.values():
        for r, c in cells:
            m[r, c] = False
    polys = mask_to_polygons(m, spec)
    cell = spec.cell_area_m2
    by_cells = {round(p.area / cell): len(p.interiors) for p in polys}
    big = 38 * 28 - 7
    assert by_cells == {big: 7, 19 * 27 - 100 - 3: 4, 17 * 27 - 5: 5, 9: 0}
    out = np.zeros(spec.shape, dtype=bool)
    for p in polys:
        out |= polygon_to_mask(p, spec)
    np.testing.assert_array_equal(out, m)
