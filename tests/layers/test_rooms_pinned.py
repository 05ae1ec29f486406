"""Pinned segmentations: the speed work must not change a single label.

Each case is a fixed synthetic map (``strive.bench.rooms.make_floor``: walls, doors, furniture,
speckle) run through one path of the segmentation; the digest covers the label image, the
adjacency and every room's area, centroid and mask window. The digests were taken before the
restructuring of the watershed buffers, the 16-bit component labelling and the run-based label
table, and checked after it (and on the 20 ROSE² maps and 30 ProcTHOR rasterisations,
outside the tests). A change that is *meant* to change labels must update them: regenerate
with ``python tests/layers/test_rooms_pinned.py`` and say so in the commit.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from typing import Any

import cv2
import numpy as np
import pytest

from strive.bench.rooms import make_floor
from strive.layers.rooms import (
    RoomParams,
    RoomSegmentation,
    _components,
    _label_table,
    segment_map_arrays,
    segment_occupancy,
    segment_rooms,
)


def digest(seg: RoomSegmentation) -> str:
    h = hashlib.sha1(np.ascontiguousarray(seg.labels, dtype="<i4").tobytes())
    h.update(repr(seg.adjacency).encode())
    rows = [
        (
            r.label,
            round(r.area_m2, 9),
            tuple(round(c, 9) for c in r.centroid_xy),
            r.mask_spec.origin_xy,
            r.mask.shape,
            int(r.mask.sum()),
        )
        for r in seg.rooms
    ]
    h.update(repr(rows).encode())
    return h.hexdigest()[:16]


def _floor(size: int, res: float, seed: int) -> Any:
    return make_floor(size=size, resolution_m=res, rng=np.random.default_rng(seed))


def _occ(size: int, res: float, seed: int, **kw: Any) -> RoomSegmentation:
    occ, free, spec, _ = _floor(size, res, seed)
    return segment_occupancy(occ, free, spec, params=RoomParams(**kw))


def _map(size: int, res: float, seed: int) -> RoomSegmentation:
    occ, free, spec, _ = _floor(size, res, seed)
    return segment_map_arrays(occ.astype(np.float32), occ | free, occ, free, spec)


def _walls(size: int, res: float, seed: int) -> RoomSegmentation:
    occ, free, spec, _ = _floor(size, res, seed)
    return segment_rooms(occ, occ | free, spec)


CASES: dict[str, tuple[Callable[[], RoomSegmentation], str]] = {
    "bench map (1000 x 1000, 0.05 m)": (lambda: _occ(1000, 0.05, 7), "a2e16cae122c9aa2"),
    "exact per-cell seeds": (
        lambda: _occ(500, 0.05, 3, seed_resolution_m=0.05),
        "29c960d71d1d5011",
    ),
    "0.02 m (5 x coarse grid)": (lambda: _occ(1200, 0.02, 5), "913b649b6963a8a2"),
    "0.1 m": (lambda: _occ(300, 0.1, 5), "8bbc09b33fb08ad9"),
    "furniture filter": (
        lambda: _occ(500, 0.05, 3, furniture_min_width_m=0.45),
        "ac1e478243bec383",
    ),
    "2.5-D map arrays": (lambda: _map(500, 0.05, 3), "b932955d036f45cf"),
    "wall and scene masks": (lambda: _walls(500, 0.05, 3), "032a9c90075e4f85"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_labels_are_pinned(name: str) -> None:
    run, expected = CASES[name]
    assert digest(run()) == expected


def test_label_table_matches_brute_force() -> None:
    rng = np.random.default_rng(0)
    for _ in range(40):
        h, w = (int(v) for v in rng.integers(1, 12, size=2))
        n = int(rng.integers(1, 6))
        lab = rng.integers(0, n + 1, size=(h, w)).astype(np.int32)
        # Blocky labels too: long runs, large regions.
        if rng.random() < 0.5:
            lab = np.repeat(np.repeat(lab[: -(-h // 3), : -(-w // 3)], 3, 0), 3, 1)[:h, :w]
        t = _label_table(np.ascontiguousarray(lab), n)
        pairs = set()
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            for r in range(h):
                for c in range(w):
                    r2, c2 = r + dr, c + dc
                    if 0 <= r2 < h and 0 <= c2 < w:
                        a, b = int(lab[r, c]), int(lab[r2, c2])
                        if a and b and a != b:
                            pairs.add((min(a, b), max(a, b)))
        assert sorted(pairs) == [(int(p) // (n + 1), int(p) % (n + 1)) for p in t.pairs]
        for i in range(1, n + 1):
            rr, cc = np.nonzero(lab == i)
            assert t.count[i] == rr.size
            if rr.size:
                assert (t.r0[i], t.r1[i], t.c0[i], t.c1[i]) == (
                    rr.min(),
                    rr.max() + 1,
                    cc.min(),
                    cc.max() + 1,
                )
                assert (t.sum_r[i], t.sum_c[i]) == (rr.sum(), cc.sum())


@pytest.mark.parametrize("connectivity", [4, 8])
def test_components_pick_16_bit_labels_only_when_they_fit(connectivity: int) -> None:
    rng = np.random.default_rng(1)
    blobs = rng.random((300, 400)) < 0.3
    # Isolated cells on every other row and column: 90 000 components, more than 16 bits hold.
    dots = np.zeros((600, 600), dtype=bool)
    dots[::2, ::2] = True
    for mask, bits in ((blobs, np.uint16), (dots, np.int32)):
        n, lab, stats = _components(mask, connectivity=connectivity)
        n32, lab32, stats32, _ = cv2.connectedComponentsWithStats(
            mask.view(np.uint8), connectivity=connectivity
        )
        assert lab.dtype == bits
        assert n == n32
        assert np.array_equal(lab.astype(np.int64), lab32)
        assert np.array_equal(stats, stats32)


if __name__ == "__main__":  # regenerate the digests
    for name, (run, _) in CASES.items():
        print(f"{name!r}: {digest(run())!r}")
