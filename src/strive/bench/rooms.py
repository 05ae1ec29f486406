"""``strive bench rooms``: room segmentation of a 1000 × 1000 occupancy map (50 m at 0.05 m).

The map is a synthetic office floor: the plan is split recursively into rooms by 0.1 m walls
with 0.9 m doors, with unknown space outside, a few furniture blocks and sensor speckle. The
timed call is :func:`strive.layers.rooms.segment_occupancy` (speckle and dropouts, seeds,
watershed, merges, areas, centroids and adjacency; polygons are computed on first access,
outside the timing). The reference, timed in the same run on the same map, is the plain
morphological pass (:func:`strive.bench.rooms_eval.reference_labels`: one erosion,
connected components as seeds, watershed of the distance transform), the plainest fast way to
split a map into rooms. ``cpu_median_ms`` is the process CPU time of the timed call: on a
shared, loaded machine the wall time mostly measures the wait for a core.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.bench._timing import measure, with_reference
from strive.core.grid import GridSpec

__all__ = ["make_floor", "run"]


def make_floor(
    *, size: int = 1000, resolution_m: float = 0.05, rng: np.random.Generator
) -> tuple[NDArray[np.bool_], NDArray[np.bool_], GridSpec, int]:
    """A synthetic floor plan: ``(occupied, free, spec, n_rooms)``."""
    occ = np.zeros((size, size), dtype=bool)
    margin = 20
    lo, hi = margin, size - margin
    wall = max(int(round(0.1 / resolution_m)), 1)
    door = int(round(0.9 / resolution_m))
    min_side = int(round(3.0 / resolution_m))
    rooms: list[tuple[int, int, int, int]] = []

    def split(r0: int, r1: int, c0: int, c1: int, depth: int) -> None:
        h, w = r1 - r0, c1 - c0
        if (
            depth > 6
            or (h <= 2 * min_side and w <= 2 * min_side)
            or (depth > 2 and rng.random() < 0.2)
        ):
            rooms.append((r0, r1, c0, c1))
            return
        if h >= w:
            cut = int(rng.integers(r0 + min_side, r1 - min_side))
            occ[cut : cut + wall, c0:c1] = True
            d = int(rng.integers(c0 + wall, c1 - door - wall))
            occ[cut : cut + wall, d : d + door] = False
            split(r0, cut, c0, c1, depth + 1)
            split(cut + wall, r1, c0, c1, depth + 1)
        else:
            cut = int(rng.integers(c0 + min_side, c1 - min_side))
            occ[r0:r1, cut : cut + wall] = True
            d = int(rng.integers(r0 + wall, r1 - door - wall))
            occ[d : d + door, cut : cut + wall] = False
            split(r0, r1, c0, cut, depth + 1)
            split(r0, r1, cut + wall, c1, depth + 1)

    split(lo, hi, lo, hi, 0)
    occ[lo - wall : lo, lo - wall : hi + wall] = True
    occ[hi : hi + wall, lo - wall : hi + wall] = True
    occ[lo - wall : hi + wall, lo - wall : lo] = True
    occ[lo - wall : hi + wall, hi : hi + wall] = True
    inside = np.zeros_like(occ)
    inside[lo:hi, lo:hi] = True
    for r0, r1, c0, c1 in rooms:  # one furniture block against a wall per room
        bh, bw = int(rng.integers(8, 16)), int(rng.integers(12, 30))
        if r1 - r0 > bh + 4 and c1 - c0 > bw + 4:
            c = int(rng.integers(c0, c1 - bw))
            occ[r0 : r0 + bh, c : c + bw] = True
    speckle = (rng.random(occ.shape) < 0.0005) & inside
    occ |= speckle
    free = inside & ~occ
    spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=resolution_m, shape=(size, size))
    return occ, free, spec, len(rooms)


def run(*, quick: bool = False) -> dict[str, Any]:
    """Median/p95 ms of one segmentation of the 1000 × 1000 floor, against the reference."""
    from strive.bench.rooms_eval import reference_labels
    from strive.layers.rooms import segment_occupancy

    occ, free, spec, n_rooms = make_floor(rng=np.random.default_rng(7))
    result: dict[str, Any] = {}

    def once() -> None:
        result["seg"] = segment_occupancy(occ, free, spec)

    entry: dict[str, Any] = measure(once, repeat=3 if quick else 15, warmup=1 if quick else 2)
    ref = measure(lambda: reference_labels(occ, free, spec), repeat=3 if quick else 15, warmup=1)
    entry = with_reference(entry, ref)
    # Process CPU time as well: on a shared, loaded machine the wall time mostly measures the
    # wait for a core.
    cpu = []
    for _ in range(3 if quick else 9):
        c0 = time.process_time()
        once()
        cpu.append((time.process_time() - c0) * 1e3)
    entry["cpu_median_ms"] = float(np.median(cpu))
    entry["map_shape"] = list(spec.shape)
    entry["resolution_m"] = spec.resolution_m
    entry["rooms"] = len(result["seg"].rooms)
    entry["rooms_drawn"] = n_rooms
    return entry
