"""The common model of a recording: posed RGB-D frames read lazily from disk.

Every reader (:mod:`~strive.record.tum`, :mod:`~strive.record.perframe`,
:mod:`~strive.record.rosbag`) returns a :class:`Recording`: the frames that have colour, depth
and a pose, their camera intrinsics, counts of what was skipped and why, and (for recordings
that strive wrote itself) the keyframes at which the recording agent refreshed its scene graph.

Poses are ``camera2world`` in the OpenCV optical frame (x right, y down, z forward) in the
recording's own world frame, which need not be gravity-aligned; see :mod:`strive.record.level`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.core.camera import CameraIntrinsics
from strive.core.errors import FileFormatError, InputError
from strive.core.pose import Pose3D

__all__ = [
    "DEPTH_INVALID_RAW",
    "RecordedFrame",
    "Recording",
    "associate_stamps",
    "check_depth_scale",
    "depth_from_raw",
    "depth_to_raw",
    "interpolate_pose",
    "load_camera_file",
    "no_frames_error",
    "scaled_vga_intrinsics",
]

#: Raw 16-bit depth values that mean "no measurement" (besides 0).
DEPTH_INVALID_RAW = 65535


@dataclass(frozen=True, eq=False)
class RecordedFrame:
    """One frame of a recording.

    Attributes
    ----------
    index : int
        The recording's own frame index (see :mod:`strive.record.detections`).
    stamp_s : float
        Timestamp of the colour image, seconds.
    rgb : ndarray of uint8, shape (H, W, 3)
    depth : ndarray of float32, shape (H, W)
        Metres; NaN where the sensor had no measurement.
    camera2world : Pose3D
        Optical frame to the recording's world frame.
    """

    index: int
    stamp_s: float
    rgb: NDArray[np.uint8]
    depth: NDArray[np.float32]
    camera2world: Pose3D


@dataclass(frozen=True)
class _FrameRef:
    index: int
    stamp_s: float
    camera2world: Pose3D
    payload: Any  # what the reader needs to decode the images


@dataclass
class Recording:
    """Posed RGB-D frames of one recording, decoded on iteration.

    Attributes
    ----------
    source : str
        The file or folder read.
    kind : str
        ``"tum"``, ``"frames"`` (7-Scenes/3DMatch) or ``"rosbag"``.
    intrinsics : CameraIntrinsics
        Camera model of every frame.
    skipped : dict of str to int
        Frames left out, by reason (``"no_pose"``, ``"no_depth"``, ``"bad_pose"`` ...).
    keyframes : tuple of int, optional
        Frame indices at which the recording agent refreshed its scene graph (written by
        strive's recorder); ``None`` when the recording does not say.
    info : dict
        Reader facts (topics, depth encoding ...), for the summary and for errors.
    refs, decode, iterate
        The reader's plumbing: one entry per usable frame (index, stamp, pose, where its
        images are), a function decoding one entry, and for sequential sources (bags) a
        function making one pass that decodes the frames whose indices it is given (all
        when ``None``).
    """

    source: str
    kind: str
    intrinsics: CameraIntrinsics
    refs: list[_FrameRef]
    decode: Callable[[_FrameRef], tuple[NDArray[np.uint8], NDArray[np.float32]]]
    skipped: dict[str, int] = field(default_factory=dict)
    keyframes: tuple[int, ...] | None = None
    info: dict[str, Any] = field(default_factory=dict)
    iterate: Callable[..., Iterator[RecordedFrame]] | None = None

    def __post_init__(self) -> None:
        if not self.refs and self.iterate is None:
            raise no_frames_error(self.source, self.skipped)

    def __len__(self) -> int:
        return len(self.refs)

    @property
    def stamps_s(self) -> NDArray[np.float64]:
        """Timestamps of the usable frames."""
        return np.array([r.stamp_s for r in self.refs], dtype=np.float64)

    @property
    def poses(self) -> list[Pose3D]:
        """``camera2world`` of the usable frames (no image is decoded)."""
        return [r.camera2world for r in self.refs]

    def frame(self, k: int) -> RecordedFrame:
        """Decode the ``k``-th usable frame."""
        ref = self.refs[k]
        rgb, depth = self.decode(ref)
        self._check(rgb, depth, ref)
        return RecordedFrame(ref.index, ref.stamp_s, rgb, depth, ref.camera2world)

    def frames_at(self, positions: Iterable[int]) -> list[RecordedFrame]:
        """Decode the usable frames at ``positions`` (0-based, in order), in one pass."""
        ks = sorted(set(int(k) for k in positions))
        if self.iterate is None:
            return [self.frame(k) for k in ks]
        wanted = {self.refs[k].index for k in ks}
        out = []
        for f in self.iterate(wanted):
            self._check(f.rgb, f.depth, f)
            if f.index in wanted:
                out.append(f)
        return out

    def __iter__(self) -> Iterator[RecordedFrame]:
        if self.iterate is not None:
            for f in self.iterate():
                self._check(f.rgb, f.depth, f)
                yield f
            return
        for k in range(len(self.refs)):
            yield self.frame(k)

    def _check(self, rgb: NDArray[Any], depth: NDArray[Any], ref: Any) -> None:
        h, w = self.intrinsics.height, self.intrinsics.width
        if rgb.shape[:2] != (h, w) or depth.shape != (h, w):
            raise FileFormatError(
                f"{self.source}: frame {ref.index} has colour {rgb.shape[1]}x{rgb.shape[0]} and "
                f"depth {depth.shape[1]}x{depth.shape[0]}; the camera is {w}x{h} "
                "(unregistered colour must be registered to depth first)"
            )


def no_frames_error(source: str, skipped: Mapping[str, int]) -> FileFormatError:
    """The error for a recording none of whose frames has colour, depth and a pose."""
    reasons = ", ".join(f"{k} {v}" for k, v in sorted(skipped.items()) if v)
    return FileFormatError(
        f"{source}: no usable frame (colour, depth and pose)"
        + (f"; skipped: {reasons}" if reasons else "")
    )


def associate_stamps(
    query_s: NDArray[np.float64], ref_s: NDArray[np.float64], *, max_dt_s: float
) -> NDArray[np.int64]:
    """For each query stamp, the index of the nearest reference stamp within ``max_dt_s``.

    Returns -1 where none is close enough. ``ref_s`` must be sorted.

    >>> associate_stamps(np.array([0.0, 1.01, 5.0]), np.array([0.0, 1.0, 2.0]), max_dt_s=0.02).tolist()
    [0, 1, -1]
    """
    q = np.asarray(query_s, dtype=np.float64)
    r = np.asarray(ref_s, dtype=np.float64)
    if r.size == 0:
        return np.full(q.shape, -1, dtype=np.int64)
    i = np.clip(np.searchsorted(r, q), 1, max(r.size - 1, 1))
    lo = np.clip(i - 1, 0, r.size - 1)
    hi = np.clip(i, 0, r.size - 1)
    pick = np.where(np.abs(r[lo] - q) <= np.abs(r[hi] - q), lo, hi)
    ok = np.abs(r[pick] - q) <= max_dt_s
    return np.where(ok, pick, -1).astype(np.int64)


def _slerp(q0: NDArray[np.float64], q1: NDArray[np.float64], t: float) -> NDArray[np.float64]:
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + t * (q1 - q0)
        return np.asarray(q / np.linalg.norm(q), dtype=np.float64)
    th = math.acos(d)
    s = math.sin(th)
    return np.asarray((math.sin((1 - t) * th) * q0 + math.sin(t * th) * q1) / s, dtype=np.float64)


def _pose(p: NDArray[np.float64], q: NDArray[np.float64]) -> Pose3D:
    return Pose3D(
        position=(float(p[0]), float(p[1]), float(p[2])),
        quaternion=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
    )


def interpolate_pose(
    stamps_s: NDArray[np.float64],
    positions: NDArray[np.float64],
    quaternions_wxyz: NDArray[np.float64],
    t_s: float,
    *,
    max_gap_s: float,
) -> Pose3D | None:
    """The pose at ``t_s`` interpolated between the two nearest samples (slerp).

    ``None`` when ``t_s`` lies outside the samples by more than ``max_gap_s`` or the two
    samples around it are more than ``max_gap_s`` from it. ``stamps_s`` must be sorted.
    """
    n = stamps_s.size
    if n == 0:
        return None
    i = int(np.searchsorted(stamps_s, t_s))
    if i < n and stamps_s[i] == t_s:
        return _pose(positions[i], quaternions_wxyz[i])
    if i == 0 or i == n:
        j = 0 if i == 0 else n - 1
        if abs(stamps_s[j] - t_s) > max_gap_s:
            return None
        return _pose(positions[j], quaternions_wxyz[j])
    t0, t1 = stamps_s[i - 1], stamps_s[i]
    if min(t_s - t0, t1 - t_s) > max_gap_s:
        return None
    a = (t_s - t0) / (t1 - t0) if t1 > t0 else 0.0
    p = (1 - a) * positions[i - 1] + a * positions[i]
    q = _slerp(quaternions_wxyz[i - 1], quaternions_wxyz[i], a)
    return _pose(p, q)


def _intrinsics_from_mapping(doc: Mapping[str, Any], source: str) -> CameraIntrinsics:
    try:
        if "camera_matrix" in doc or "K" in doc or "k" in doc:
            km = doc.get("camera_matrix", doc.get("K", doc.get("k")))
            data = km["data"] if isinstance(km, Mapping) else km
            k = [float(v) for v in np.asarray(data, dtype=np.float64).ravel()]
            w = int(doc.get("image_width", doc.get("width", 0)))
            h = int(doc.get("image_height", doc.get("height", 0)))
            return CameraIntrinsics(width=w, height=h, fx=k[0], fy=k[4], cx=k[2], cy=k[5])
        return CameraIntrinsics(
            width=int(doc["width"]),
            height=int(doc["height"]),
            fx=float(doc["fx"]),
            fy=float(doc["fy"]),
            cx=float(doc["cx"]),
            cy=float(doc["cy"]),
        )
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise FileFormatError(
            f"{source}: camera file needs image_width, image_height and camera_matrix (ROS "
            f"camera_info YAML) or width, height, fx, fy, cx, cy ({type(exc).__name__}: {exc})"
        ) from None


def _simple_camera_yaml(text: str) -> dict[str, Any]:
    """The keys a camera file needs, read without PyYAML (flat keys and ``data: [...]`` lists)."""
    import re

    doc: dict[str, Any] = {}
    for key in ("image_width", "image_height", "width", "height", "fx", "fy", "cx", "cy"):
        m = re.search(rf"^{key}\s*:\s*([-+0-9.eE]+)\s*$", text, re.MULTILINE)
        if m:
            doc[key] = float(m.group(1))
    m = re.search(
        r"^camera_matrix\s*:[^\[]*?data\s*:\s*\[([^\]]*)\]", text, re.MULTILINE | re.DOTALL
    )
    if m:
        doc["camera_matrix"] = {"data": [float(v) for v in m.group(1).split(",") if v.strip()]}
    return doc


def load_camera_file(path: str | os.PathLike[str]) -> CameraIntrinsics:
    """Intrinsics from a ROS ``camera_info`` YAML, or a YAML/JSON with width, height, fx, fy, cx, cy.

    Distortion coefficients are ignored (images are assumed rectified).
    """
    p = Path(path)
    if not p.is_file():
        raise FileFormatError(f"--camera {p}: no such file")
    text = p.read_text(encoding="utf-8")
    if p.suffix.lower() == ".json":
        import json

        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"{p}: not JSON ({exc.msg})") from None
    else:
        try:
            import yaml
        except ImportError:
            doc = _simple_camera_yaml(text)
        else:
            try:
                doc = yaml.safe_load(text)
            except yaml.YAMLError as exc:
                raise FileFormatError(f"{p}: not YAML ({exc})") from None
    if not isinstance(doc, Mapping):
        raise FileFormatError(f"{p}: camera file must hold a mapping")
    cam = _intrinsics_from_mapping(doc, str(p))
    return cam


def scaled_vga_intrinsics(
    fx_fy_cx_cy: tuple[float, float, float, float], *, width: int, height: int
) -> CameraIntrinsics:
    """Intrinsics published for 640 × 480 images, scaled to ``width`` × ``height`` pixels.

    >>> scaled_vga_intrinsics((525.0, 525.0, 319.5, 239.5), width=320, height=240).fx
    262.5
    """
    fx, fy, cx, cy = fx_fy_cx_cy
    sx, sy = width / 640.0, height / 480.0
    return CameraIntrinsics(
        width=width, height=height, fx=fx * sx, fy=fy * sy, cx=cx * sx, cy=cy * sy
    )


def check_depth_scale(value: float) -> float:
    """Depth units per metre; must be positive."""
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise InputError(
            f"--depth-scale must be a positive number of units per metre; got {value!r}"
        )
    return float(value)


def depth_from_raw(raw: NDArray[Any], *, units_per_m: float) -> NDArray[np.float32]:
    """Metres from a raw depth image: integers divided by ``units_per_m``, floats kept.

    0, 65535 (16-bit "no return"), negative and non-finite values become NaN.

    >>> depth_from_raw(np.array([[0, 5000, 65535]], dtype=np.uint16), units_per_m=5000).tolist()
    [[nan, 1.0, nan]]
    """
    a = np.asarray(raw)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[..., 0]
    if a.ndim != 2:
        raise InputError(f"depth image must have one channel; got shape {a.shape}")
    if a.dtype.kind in "ui":
        bad = (a <= 0) | (a == DEPTH_INVALID_RAW) if a.dtype == np.uint16 else a <= 0
        out = a.astype(np.float32) / np.float32(units_per_m)
        out[bad] = np.nan
        return out
    out = a.astype(np.float32, copy=True)
    with np.errstate(invalid="ignore"):
        out[~np.isfinite(out) | (out <= 0)] = np.nan
    return out


def depth_to_raw(depth_m: NDArray[Any], *, units_per_m: float) -> NDArray[np.uint16]:
    """A 16-bit raw depth image from metres: ``round(depth_m × units_per_m)``.

    The inverse of :func:`depth_from_raw`: NaN, non-positive and out-of-range depths (65535
    units or more) become 0, "no measurement".

    >>> depth_to_raw(np.array([[np.nan, 1.0, 20.0]]), units_per_m=5000).tolist()
    [[0, 5000, 0]]
    """
    d = np.asarray(depth_m, dtype=np.float64) * units_per_m
    with np.errstate(invalid="ignore"):
        raw = np.where(np.isfinite(d) & (d > 0) & (d < 65534.5), np.rint(d), 0)
    return raw.astype(np.uint16)
