"""``strive bench episode``: wall time of a full 500-step STRIVE episode with the offline reasoner.

The episode runs in a 10-room procedural house with a target that the house does not contain,
so the agent explores until the step budget is spent (or nothing is left to explore) — the
worst case for time. It reports the seconds of the episode and the milliseconds per step, and
the share of time spent in each part (rendering, detection, map, objects, layer refresh).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from strive.policy import Navigator, PolicyConfig
from strive.sim.detector import SIM_VOCABULARY, SimDetector
from strive.sim.procedural import generate_house
from strive.sim.robot import SimRobot
from strive.sim.world import ground_truth_map
from strive.vlm import OfflineReasoner

__all__ = ["run"]


class _Timed:
    """Wraps a callable attribute and accumulates its wall time."""

    def __init__(self, fn: Any) -> None:
        self.fn = fn
        self.seconds = 0.0

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - t0


def run(*, quick: bool = False) -> dict[str, Any]:
    """Seconds of one episode (500 steps, or 60 with ``quick``) and the per-part split."""
    max_steps = 60 if quick else 500
    house = generate_house(n_rooms=10, rng=np.random.default_rng(2024))
    gt = ground_truth_map(house)
    cells = np.argwhere(gt.traversable)
    start = cells[len(cells) // 2]
    spec = gt.spec
    xy = (
        spec.origin_xy[0] + (start[1] + 0.5) * spec.resolution_m,
        spec.origin_xy[1] + (start[0] + 0.5) * spec.resolution_m,
    )
    robot = SimRobot(house, start_xy=xy, start_yaw_rad=0.0, gt_map=gt)
    detector = SimDetector(house, profile="realistic", rng=np.random.default_rng(0))
    nav = Navigator(
        robot,
        detector,
        OfflineReasoner(),
        target="unicorn",
        config=PolicyConfig(max_steps=max_steps),
        vocabulary=SIM_VOCABULARY,
    )
    parts = {
        "render": (robot, "observe"),
        "detect": (detector, "detect"),
        "map": (nav.builder.map, "integrate"),
        "objects": (nav.builder.objects, "integrate"),
        "refresh": (nav.builder, "refresh_full"),
    }
    timers: dict[str, _Timed] = {}
    for name, (obj, attr) in parts.items():
        timers[name] = _Timed(getattr(obj, attr))
        setattr(obj, attr, timers[name])
    t0 = time.perf_counter()
    result = nav.run()
    seconds = time.perf_counter() - t0
    steps = max(result.steps, 1)
    return {
        "median_ms": 1e3 * seconds / steps,
        "p95_ms": 1e3 * seconds / steps,
        "unit": "ms per step (one episode)",
        "seconds_per_episode": round(seconds, 3),
        "steps": result.steps,
        "max_steps": max_steps,
        "end_reason": result.end_reason,
        "rooms": len(house.rooms),
        "vlm_calls": result.vlm_calls,
        "share": {k: round(t.seconds / seconds, 3) for k, t in timers.items()},
    }
