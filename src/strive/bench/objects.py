"""``strive bench objects``: integrate one 640×480 frame with 20 detections into 500 objects.

The scene is synthetic (no simulator): 20 box-shaped objects in front of a wall, their masks
bleeding 3 px onto the wall. 25 copies of that scene are placed 20 m apart and integrated
from 25 poses to fill the layer with 500 nodes; the timed call integrates the first pose's
frame again, so all 20 detections merge into existing nodes (the common case in an episode).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from strive.bench._timing import measure
from strive.core.camera import CameraIntrinsics
from strive.core.observation import Observation
from strive.core.pose import Pose3D
from strive.protocols import Detection

__all__ = ["run", "synthetic_frame"]

WIDTH, HEIGHT = 640, 480


def synthetic_frame(
    x: float, y: float, yaw_rad: float, *, step: int = 0, n_detections: int = 20
) -> tuple[Observation, list[Detection]]:
    """A frame seeing ``n_detections`` boxes (1.5–3.4 m away) in front of a wall at 4.5 m.

    The camera is 2.5 m high so that every box lies above the floor.

    Parameters
    ----------
    x, y, yaw_rad : float
        Base pose of the camera (0.88 m high, level).
    step : int
        Frame step.
    n_detections : int
        Number of boxes, laid out on a 5-column grid in the image (at most 20).

    Returns
    -------
    observation : Observation
    detections : list of Detection
    """
    cam = CameraIntrinsics.from_hfov(width=WIDTH, height=HEIGHT, hfov_rad=math.radians(79.0))
    depth = np.full((HEIGHT, WIDTH), 4.5, dtype=np.float32)
    dets: list[Detection] = []
    labels = ("chair", "table", "sofa", "bed", "plant")
    for k in range(n_detections):
        r, c = divmod(k, 5)
        v0, u0 = 20 + r * 115, 15 + c * 125
        v1, u1 = v0 + 90, u0 + 100
        depth[v0:v1, u0:u1] = 1.5 + 0.1 * k
        mask = np.zeros((HEIGHT, WIDTH), dtype=bool)
        mask[max(v0 - 3, 0) : v1 + 3, max(u0 - 3, 0) : u1 + 3] = True
        dets.append(Detection(mask=mask, label=labels[k % 5], confidence=0.6 + 0.015 * k))
    obs = Observation(
        rgb=np.zeros((HEIGHT, WIDTH, 3), dtype=np.uint8),
        depth=depth,
        camera2world=Pose3D.camera_from_base(x, y, yaw_rad, height_m=2.5),
        intrinsics=cam,
        step=step,
    )
    return obs, dets


def run(*, quick: bool = False) -> dict[str, Any]:
    """Median and p95 ms of one ``ObjectLayer.integrate`` call (20 detections, 500 objects)."""
    from strive.layers.objects import ObjectLayer

    layer = ObjectLayer()
    frames = [synthetic_frame(20.0 * (k % 5), 20.0 * (k // 5), 0.3 * k, step=k) for k in range(25)]
    for obs, dets in frames:
        layer.integrate(obs, dets)
    n_objects = len(layer)
    obs, dets = frames[0]
    repeat = 10 if quick else 60
    timing = measure(lambda: layer.integrate(obs, dets), repeat=repeat, warmup=2)
    # CPU time of the same call: on a shared machine wall time includes waiting for a core.
    cpu = np.empty(repeat)
    for i in range(repeat):
        t0 = time.process_time()
        layer.integrate(obs, dets)
        cpu[i] = (time.process_time() - t0) * 1e3
    return {
        **timing,
        "cpu_median_ms": float(np.median(cpu)),
        "objects": n_objects,
        "detections": len(dets),
        "frame": f"{WIDTH}x{HEIGHT}",
        "points_per_object_max": layer.config.max_points_per_object,
    }
