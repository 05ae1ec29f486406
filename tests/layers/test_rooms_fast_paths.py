"""The room segmentation's shortcuts give exactly what the plain steps give.

Each fast path of :mod:`strive.layers.rooms` is cross-checked against the slow computation it
replaces: the seeds' chains and split search against labelling every level, the distances at a
few cells against the whole transform, the regional maxima against a brute-force search.
"""

from __future__ import annotations

from unittest import mock

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from strive.bench.rooms import make_floor
from strive.core.grid import GridSpec
from strive.layers.rooms import (
    RoomParams,
    _l1_distance,
    _l1_distance_at,
    _regional_maxima,
    _relabel,
    _seeds,
)


def _blobs(seed: int, size: int) -> np.ndarray:
    """Free space of random overlapping rectangles with random obstacles: many peaks."""
    rng = np.random.default_rng(seed)
    space = np.zeros((size, size), dtype=bool)
    for _ in range(int(rng.integers(1, 8))):
        r, c = rng.integers(0, size - 4, 2)
        h, w = rng.integers(4, size // 2 + 5, 2)
        space[r : r + h, c : c + w] = True
    for _ in range(int(rng.integers(0, 12))):
        r, c = rng.integers(0, size, 2)
        k = int(rng.integers(1, 4))
        space[r : r + k, c : c + k] = False
    return space


def _brute_maxima(depth: np.ndarray) -> set[frozenset[tuple[int, int]]]:
    """Plateaus (8-connected, one value, > 0) without a higher 8-neighbour."""
    h, w = depth.shape
    seen = np.zeros(depth.shape, dtype=bool)
    out = set()
    for r0 in range(h):
        for c0 in range(w):
            if seen[r0, c0] or depth[r0, c0] <= 0:
                continue
            v = depth[r0, c0]
            stack, plateau, higher = [(r0, c0)], set(), False
            seen[r0, c0] = True
            while stack:
                r, c = stack.pop()
                plateau.add((r, c))
                for dr in (-1, 0, 1):
                    for dc in (-1, 0, 1):
                        rr, cc = r + dr, c + dc
                        if not (0 <= rr < h and 0 <= cc < w) or (dr == dc == 0):
                            continue
                        if depth[rr, cc] > v:
                            higher = True
                        elif depth[rr, cc] == v and not seen[rr, cc]:
                            seen[rr, cc] = True
                            stack.append((rr, cc))
            if not higher:
                out.add(frozenset(plateau))
    return out


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), size=st.integers(6, 30))
def test_regional_maxima_match_brute_force(seed: int, size: int) -> None:
    depth = np.minimum(_l1_distance(_blobs(seed, size)), 255).astype(np.uint8)
    rows, cols = _regional_maxima(depth)
    plateaus = _brute_maxima(depth)
    assert len(rows) == len(plateaus)
    # One cell of each maximum, each maximum hit once.
    hit = [next(p for p in plateaus if (r, c) in p) for r, c in zip(rows, cols, strict=True)]
    assert set(hit) == plateaus


def _plain_seeds(space: np.ndarray, dist: np.ndarray, spec: GridSpec, p: RoomParams) -> np.ndarray:
    """The seeds labelled level by level with OpenCV's statistics at every split."""
    with mock.patch("strive.layers.rooms._RUN_STATS_MIN_CELLS", 10**12):
        return _seeds(space, dist, spec, p, chains=False)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    size=st.integers(8, 60),
    lo_m2=st.sampled_from([0.0, 0.05, 0.2]),
    hi_m2=st.sampled_from([0.3, 1.0, 2.25]),
    iterations=st.sampled_from([3, 10, 100, 300]),
)
def test_seeds_chains_match_labelling_every_level(
    seed: int, size: int, lo_m2: float, hi_m2: float, iterations: int
) -> None:
    space = _blobs(seed, size)
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=space.shape)
    p = RoomParams(seed_min_area_m2=lo_m2, seed_max_area_m2=hi_m2, max_iterations=iterations)
    dist = _l1_distance(space)
    plain = _plain_seeds(space, dist, spec, p)
    np.testing.assert_array_equal(_seeds(space, dist, spec, p), plain)
    # The split search on every task, however many maxima it holds, and the run statistics
    # on every split level.
    with (
        mock.patch("strive.layers.rooms._MAX_SPLIT_SEARCH_PEAKS", 10**6),
        mock.patch("strive.layers.rooms._RUN_STATS_MIN_CELLS", 0),
    ):
        np.testing.assert_array_equal(_seeds(space, dist, spec, p), plain)


@pytest.mark.parametrize("seed", [7, 3])
def test_seeds_chains_on_the_bench_floor(seed: int) -> None:
    occ, free, _, _ = make_floor(size=400, rng=np.random.default_rng(seed))
    space = free & ~occ
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=0.05, shape=space.shape)
    p = RoomParams()
    dist = _l1_distance(space)
    plain = _plain_seeds(space, dist, spec, p)
    assert plain.max() > 10
    np.testing.assert_array_equal(_seeds(space, dist, spec, p), plain)
    with (
        mock.patch("strive.layers.rooms._MAX_SPLIT_SEARCH_PEAKS", 10**6),
        mock.patch("strive.layers.rooms._RUN_STATS_MIN_CELLS", 0),
    ):
        np.testing.assert_array_equal(_seeds(space, dist, spec, p), plain)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), size=st.integers(1, 40), steps=st.integers(0, 4))
def test_l1_distance_at_cells_matches_the_transform(seed: int, size: int, steps: int) -> None:
    space = _blobs(seed, max(size, 6))[:size, : max(size // 2, 1)]
    rng = np.random.default_rng(seed)
    cells = np.flatnonzero(space)
    cells = cells[rng.random(cells.size) < 0.5]
    full = _l1_distance(space).ravel()[cells]
    got = _l1_distance_at(space, cells, steps)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, full)


def test_l1_distance_at_beside_walls_needs_no_transform(monkeypatch: pytest.MonkeyPatch) -> None:
    space = np.ones((20, 30), dtype=bool)
    space[:, 15] = False
    cells = np.flatnonzero(cv2.dilate((~space).view(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    cells = cells[space.ravel()[cells]]
    expected = _l1_distance(space).ravel()[cells]

    def fail(_: np.ndarray) -> np.ndarray:
        raise AssertionError("the whole transform was computed")

    monkeypatch.setattr("strive.layers.rooms._l1_distance", fail)
    np.testing.assert_array_equal(_l1_distance_at(space, cells, 2), expected)


def test_params_schema_describes_every_field_with_its_docstring() -> None:
    docs_extraction = pytest.importorskip("pydantic._internal._docs_extraction")
    expected = docs_extraction.extract_docstrings_from_cls(RoomParams, use_inspect=True)
    props = RoomParams.model_json_schema()["properties"]
    assert set(expected) == set(RoomParams.model_fields) == set(props)
    for name, doc in expected.items():
        assert doc
        assert props[name]["description"] == doc
    assert props["max_iterations"]["description"] == "Background dilations (3×3 cross), at most."


@pytest.mark.parametrize("n", [1, 44, 255, 256, 3000])
def test_relabel_matches_a_table_lookup(n: int) -> None:
    rng = np.random.default_rng(n)
    labels = rng.integers(0, n + 1, size=(37, 53)).astype(np.int32)
    lut = np.zeros(n + 1, dtype=np.int32)
    lut[1:] = rng.permutation(n) + 1
    lut[rng.random(n + 1) < 0.2] = 0
    got = _relabel(labels, lut)
    assert got.dtype == np.int32
    np.testing.assert_array_equal(got, lut[labels])
