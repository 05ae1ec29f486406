"""``strive bench render``: milliseconds per 640×480 RGB-D + instance-id frame, 10-room house.

The house is procedural (10 rooms, fixed seed) so the benchmark needs no data files. Frames are
rendered from traversable poses spread over the house with random headings (level camera).
Besides the wall-clock ``median_ms`` / ``p95_ms`` the entry has ``cpu_median_ms``, the
process CPU time per frame, which moves less when other jobs share the machine.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = ["run"]


def run(*, quick: bool = False) -> dict[str, Any]:
    """Render ``repeat`` frames and return the timing entry."""
    from strive.bench._timing import measure
    from strive.core.pose import Pose3D
    from strive.geometry.grid import cell_to_world
    from strive.sim.procedural import generate_house
    from strive.sim.render import Renderer
    from strive.sim.world import ground_truth_map

    rng = np.random.default_rng(20240601)
    house = generate_house(n_rooms=10, rng=rng)
    renderer = Renderer(house)
    gt = ground_truth_map(house)
    cells = np.argwhere(gt.traversable)
    n_poses = 16 if quick else 64
    picks = cells[rng.choice(len(cells), size=n_poses, replace=False)]
    poses = [
        Pose3D.camera_from_base(float(x), float(y), float(rng.uniform(-np.pi, np.pi)))
        for x, y in cell_to_world(picks, gt.spec)
    ]
    state = {"i": 0}

    def frame() -> None:
        renderer.render(poses[state["i"] % n_poses])
        state["i"] += 1

    entry: dict[str, Any] = measure(frame, repeat=20 if quick else 200, warmup=2)
    # Process CPU time per frame (all threads): less sensitive to other jobs on the machine.
    cpu = np.empty(10 if quick else 50)
    for i in range(cpu.size):
        t0 = time.process_time()
        frame()
        cpu[i] = (time.process_time() - t0) * 1e3
    entry["cpu_median_ms"] = float(np.median(cpu))
    if not quick:
        entry.update(_procthor_entry(rng))
    entry.update(
        {
            "frame": f"{renderer.intrinsics.width}x{renderer.intrinsics.height}",
            "rooms": len(house.rooms),
            "objects": len(house.objects),
            "wall_pieces": int(len(renderer._w_p0)),
            "boxes": int(len(renderer._b_id)),
            "outputs": "rgb uint8 + depth float32 + instance_ids int32",
        }
    )
    return entry


def _procthor_entry(rng: np.random.Generator) -> dict[str, Any]:
    """Timing in the 10-room ProcTHOR house ``procthor-multiroom.jsonl.gz#26`` when the shared
    data is present (``$STRIVE_SHARED`` or ``<repo>/../shared``); else nothing."""
    import os
    from pathlib import Path

    from strive.bench._timing import measure
    from strive.core.pose import Pose3D
    from strive.geometry.grid import cell_to_world
    from strive.sim.procthor import load_procthor_houses
    from strive.sim.render import Renderer
    from strive.sim.world import ground_truth_map

    shared = os.environ.get("STRIVE_SHARED")
    root = Path(shared) if shared else Path(__file__).resolve().parents[3] / ".." / "shared"
    path = root / "data" / "procthor" / "houses" / "procthor-multiroom.jsonl.gz"
    if not path.is_file():
        return {}
    house = load_procthor_houses(path, indices=[26])[0]
    renderer = Renderer(house)
    gt = ground_truth_map(house)
    cells = np.argwhere(gt.traversable)
    picks = cells[rng.choice(len(cells), size=64, replace=False)]
    poses = [
        Pose3D.camera_from_base(float(x), float(y), float(rng.uniform(-np.pi, np.pi)))
        for x, y in cell_to_world(picks, gt.spec)
    ]
    state = {"i": 0}

    def frame() -> None:
        renderer.render(poses[state["i"] % len(poses)])
        state["i"] += 1

    m = measure(frame, repeat=100, warmup=2)
    return {
        "procthor_house": house.house_id,
        "procthor_rooms": len(house.rooms),
        "procthor_objects": len(house.objects),
        "procthor_median_ms": m["median_ms"],
        "procthor_p95_ms": m["p95_ms"],
    }
