"""Levelling: bring a recording's world frame to REP-103 (z up, floor at z = 0).

Many recordings do not use a gravity-aligned world (TUM's motion-capture frame, KinectFusion's
first camera). :func:`estimate_levelling` samples frames, back-projects their depth into the
recording's world frame and finds the floor:

1. the up direction starts as the mean "up" of the cameras (optical -y), or ``up`` when given;
2. unless ``up`` is given, RANSAC (planes through points of the lowest third along that
   direction) looks for the largest plane whose normal lies within 30° of it and which has the
   cameras above it; its least-squares normal is the up axis;
3. the floor height is the densest 6 cm band of point heights along the up axis at least
   0.3 m below the median camera height, when it stands out (three times the median band).

The rotation is the smallest one taking the up axis to +z (the heading of the recording's x
axis is kept), then the floor is shifted to z = 0. Input that is already level is never
tilted: when the up axis lies within ``level_tolerance_rad`` (3°) of +z the rotation is the
identity, and a floor within 2 cm of z = 0 (or not in view) is not shifted.

>>> lev = Levelling.identity()
>>> lev.applied, lev.tilt_rad
(False, 0.0)
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from strive.core.errors import FileFormatError, InputError
from strive.core.pose import Pose3D
from strive.geometry.camera import depth_to_points
from strive.record.frames import RecordedFrame, Recording

__all__ = ["Levelling", "estimate_levelling", "parse_up", "rotation_between"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Levelling:
    """The transform from a recording's world frame to the level world frame.

    Attributes
    ----------
    world2level : Pose3D
        Applied to every ``camera2world`` (``level_pose = world2level ∘ camera2world``).
    up : (3,) tuple
        The up axis found (or given), in the recording's world frame.
    floor_m : float
        Height of the floor along ``up`` in the recording's frame.
    tilt_rad : float
        Angle between ``up`` and the recording's +z.
    method : str
        ``"level"`` (nothing to do), ``"estimated"`` or ``"given"``.
    """

    world2level: Pose3D
    up: tuple[float, float, float]
    floor_m: float
    tilt_rad: float
    method: str

    @classmethod
    def identity(cls) -> Levelling:
        """No change."""
        return cls(Pose3D(), (0.0, 0.0, 1.0), 0.0, 0.0, "level")

    @property
    def applied(self) -> bool:
        """Whether the transform changes anything."""
        return self.world2level != Pose3D()

    def apply(self, camera2world: Pose3D) -> Pose3D:
        """The levelled ``camera2world``."""
        if not self.applied:
            return camera2world
        return self.world2level.compose(camera2world)


_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def parse_up(text: str) -> tuple[float, float, float]:
    """Parse ``--up``: ``+z``, ``-y``, ``x`` or three numbers ``"0,0,1"``; a unit vector.

    >>> parse_up("-y"), parse_up("0, 0, 2")
    ((-0.0, -1.0, -0.0), (0.0, 0.0, 1.0))
    """
    t = text.strip().lower()
    sign = -1.0 if t.startswith("-") else 1.0
    key = t.lstrip("+-")
    if key in _AXES:
        v = np.array(_AXES[key]) * sign
    else:
        try:
            v = np.array([float(x) for x in t.replace(" ", "").split(",")], dtype=np.float64)
        except ValueError:
            v = np.zeros(0)
        if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) < 1e-9:
            raise InputError(f"--up must be +x, -x, +y, -y, +z, -z or 'ux,uy,uz'; got {text!r}")
        v = v / np.linalg.norm(v)
    return (float(v[0]), float(v[1]), float(v[2]))


def rotation_between(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """The smallest rotation taking unit vector ``a`` to unit vector ``b`` (3×3)."""
    u = np.asarray(a, dtype=np.float64)
    v = np.asarray(b, dtype=np.float64)
    u = u / np.linalg.norm(u)
    v = v / np.linalg.norm(v)
    c = float(np.dot(u, v))
    axis = np.cross(u, v)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        # opposite: rotate by pi about any axis perpendicular to u
        perp = np.cross(u, [1.0, 0.0, 0.0])
        if np.linalg.norm(perp) < 1e-6:
            perp = np.cross(u, [0.0, 1.0, 0.0])
        perp /= np.linalg.norm(perp)
        return 2.0 * np.outer(perp, perp) - np.eye(3)
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    out: NDArray[np.float64] = np.eye(3) + s * kx + (1 - c) * (kx @ kx)
    return out


def _sample(recording: Recording, n: int) -> list[RecordedFrame]:
    total = len(recording)
    picks = np.linspace(0, total - 1, min(n, total)).round().astype(int).tolist()
    return recording.frames_at(picks)


def _floor_height(h: NDArray[np.float64], cam_h: float) -> float | None:
    cand = h[h < cam_h - 0.3]
    if cand.size < 200:
        return None
    lo, hi = float(cand.min()), float(cand.max())
    bins = np.arange(lo, hi + 0.02, 0.02)
    if bins.size < 2:
        return float(np.median(cand))
    counts, edges = np.histogram(cand, bins=bins)
    window = np.convolve(counts, np.ones(3), mode="same")
    k = int(np.argmax(window))
    busy = window[window > 0]
    # a floor is a peak of heights; a wall seen from the front spreads over every height
    if window[k] < 0.05 * cand.size or window[k] < 3.0 * float(np.median(busy)):
        return None
    sel = cand[(cand >= edges[max(k - 1, 0)]) & (cand <= edges[min(k + 2, edges.size - 1)])]
    return float(np.median(sel))


def _ransac_normal(
    pts: NDArray[np.float64],
    prior: NDArray[np.float64],
    cams: NDArray[np.float64],
    rng: np.random.Generator,
    *,
    iterations: int = 400,
    threshold_m: float = 0.03,
    max_angle_rad: float = math.radians(30.0),
) -> NDArray[np.float64] | None:
    best: tuple[int, NDArray[np.bool_] | None] = (0, None)
    n = pts.shape[0]
    cos_max = math.cos(max_angle_rad)
    # the floor is the lowest surface: draw the plane samples from the lowest third of points
    h = pts @ prior
    low = pts[h <= np.percentile(h, 33)]
    if low.shape[0] < 3:
        return None
    for _ in range(iterations):
        i = rng.choice(low.shape[0], 3, replace=False)
        a, b, c = low[i]
        nrm = np.cross(b - a, c - a)
        ln = np.linalg.norm(nrm)
        if ln < 1e-9:
            continue
        nrm /= ln
        if np.dot(nrm, prior) < 0:
            nrm = -nrm
        if np.dot(nrm, prior) < cos_max:
            continue
        off = float(np.dot(nrm, a))
        if np.median(cams @ nrm - off) < 0.2:  # cameras must be above the plane
            continue
        inl = np.abs(pts @ nrm - off) < threshold_m
        cnt = int(inl.sum())
        if cnt > best[0]:
            best = (cnt, inl)
    if best[1] is None or best[0] < max(200, 0.05 * n):
        return None
    inl = best[1]
    nrm = prior
    for tol in (threshold_m, threshold_m / 2, threshold_m / 2):  # least squares, then tighten
        q = pts[inl]
        centre = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - centre, full_matrices=False)
        nrm = vt[-1] if np.dot(vt[-1], prior) >= 0 else -vt[-1]
        refit = np.abs((pts - centre) @ nrm) < tol
        if refit.sum() < 3:
            break
        inl = refit
    return np.asarray(nrm / np.linalg.norm(nrm), dtype=np.float64)


def estimate_levelling(
    recording: Recording,
    *,
    up: Sequence[float] | None = None,
    samples: int = 12,
    stride: int = 8,
    level_tolerance_rad: float = math.radians(3.0),
    seed: int = 0,
) -> Levelling:
    """Find the transform that levels ``recording`` (see the module docstring).

    Parameters
    ----------
    recording : Recording
        The frames to look at (``samples`` of them, evenly spread).
    up : (3,) sequence, optional
        The up axis in the recording's world frame; skips the plane search.
    samples, stride : int
        Frames sampled and the pixel stride of the back-projection.
    level_tolerance_rad : float
        An up axis this close to +z counts as level (no rotation).
    seed : int
        Seeds RANSAC.

    Returns
    -------
    Levelling
    """
    frames = _sample(recording, samples)
    cam = recording.intrinsics
    pts_list = [
        depth_to_points(
            f.depth, cam, f.camera2world, depth_min_m=0.3, depth_max_m=6.0, stride=stride
        )
        for f in frames
    ]
    pts = np.concatenate(pts_list) if pts_list else np.zeros((0, 3))
    cams = np.array([f.camera2world.position for f in frames], dtype=np.float64)
    cam_up = np.array([-f.camera2world.rotation[:, 1] for f in frames]).mean(axis=0)
    z = np.array([0.0, 0.0, 1.0])
    if up is not None:
        u = np.asarray(up, dtype=np.float64)
        u = u / np.linalg.norm(u)
        method = "given"
    else:
        prior = cam_up / max(np.linalg.norm(cam_up), 1e-9)
        rng = np.random.default_rng(seed)
        sub = np.asarray(
            pts[rng.choice(pts.shape[0], 20000, replace=False)] if pts.shape[0] > 20000 else pts,
            dtype=np.float64,
        )
        found = _ransac_normal(sub, prior, cams, rng) if sub.shape[0] >= 3 else None
        if found is None:
            if math.acos(float(np.clip(np.dot(prior, z), -1, 1))) < level_tolerance_rad:
                logger.warning(
                    "%s: no floor plane found; the cameras look level, kept as is", recording.source
                )
                return Levelling.identity()
            raise FileFormatError(
                f"{recording.source}: cannot find the floor in the depth to level the world frame; "
                "give the up axis with --up (e.g. --up +z)"
            )
        u = found
        method = "estimated"
    tilt = math.acos(float(np.clip(np.dot(u, z), -1.0, 1.0)))
    if tilt < level_tolerance_rad:
        rot = np.eye(3)
        axis = z
    else:
        rot = rotation_between(u, z)
        axis = u
    h = pts @ axis
    cam_h = float(np.median(cams @ axis))
    floor = _floor_height(h, cam_h)
    if floor is None and tilt < level_tolerance_rad:
        logger.warning(
            "%s: no floor in view; the world frame is level, kept as is", recording.source
        )
        return Levelling(Pose3D(), tuple(float(v) for v in u), 0.0, tilt, "level")  # type: ignore[arg-type]
    if floor is None:
        raise FileFormatError(
            f"{recording.source}: cannot find the floor 0.3 m or more below the cameras; "
            "is the floor in view?"
        )
    shift = 0.0 if (tilt < level_tolerance_rad and abs(floor) < 0.02) else -floor
    if tilt < level_tolerance_rad and shift == 0.0:
        return Levelling(Pose3D(), tuple(float(v) for v in u), floor, tilt, "level")  # type: ignore[arg-type]
    pose = Pose3D.from_rotation_translation(rot, (0.0, 0.0, shift))
    return Levelling(pose, tuple(float(v) for v in u), floor, tilt, method)  # type: ignore[arg-type]
