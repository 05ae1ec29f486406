"""``strive bench render``: milliseconds per 640×480 RGB-D + instance-id frame, 10-room house.

The house is procedural (10 rooms, fixed seed) so the benchmark needs no data files. Frames are
rendered from traversable poses spread over the house with random headings.
"""

from __future__ import annotations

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
