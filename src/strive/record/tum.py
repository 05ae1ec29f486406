"""TUM RGB-D folders: ``rgb.txt``, ``depth.txt``, ``groundtruth.txt`` and the images beside them.

Format (https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats): each list file has
``timestamp filename`` lines (``#`` comments); the trajectory has ``timestamp tx ty tz qx qy qz
qw`` lines, the pose of the colour camera's optical centre in the world frame. Depth PNGs are
16-bit, ``5000`` units per metre; 0 means no measurement. Colour and depth are associated by
nearest timestamp within ``max_dt_s`` (0.02 s); poses are interpolated at the colour stamp
(slerp) when samples lie within ``max_pose_dt_s`` (0.1 s); other frames are skipped and counted.

Intrinsics: ``camera_file`` (ROS ``camera_info`` YAML), else a ``camera.yaml`` in the folder,
else the TUM ROS defaults (fx = fy = 525, cx = 319.5, cy = 239.5 at 640×480, scaled to the
image size).

strive's recorder (:func:`write_tum`) adds ``camera.yaml`` and ``strive.json`` (keyframes).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.core.camera import CameraIntrinsics
from strive.core.errors import FileFormatError
from strive.record.frames import (
    RecordedFrame,
    Recording,
    _FrameRef,
    associate_stamps,
    check_depth_scale,
    depth_from_raw,
    depth_to_raw,
    interpolate_pose,
    load_camera_file,
    no_frames_error,
    scaled_vga_intrinsics,
)

__all__ = ["TUM_DEFAULT_INTRINSICS", "camera_yaml", "is_tum_folder", "read_tum", "write_tum"]

#: fx, fy, cx, cy of the TUM "ROS default" calibration at 640×480.
TUM_DEFAULT_INTRINSICS = (525.0, 525.0, 319.5, 239.5)
TRAJECTORY_NAMES = ("groundtruth.txt", "trajectory.txt", "poses.txt")


def is_tum_folder(path: str | os.PathLike[str]) -> bool:
    """True for a folder with ``rgb.txt`` and ``depth.txt``."""
    p = Path(path)
    return p.is_dir() and (p / "rgb.txt").is_file() and (p / "depth.txt").is_file()


def _read_list(path: Path) -> tuple[NDArray[np.float64], list[str]]:
    stamps: list[float] = []
    names: list[str] = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split()
        try:
            stamps.append(float(parts[0]))
            names.append(parts[1])
        except (ValueError, IndexError):
            raise FileFormatError(
                f"{path}:{n}: expected 'timestamp filename'; got {line!r}"
            ) from None
    return np.array(stamps, dtype=np.float64), names


def _read_trajectory(
    path: Path,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    rows: list[list[float]] = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.replace(",", " ").split()
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            raise FileFormatError(f"{path}:{n}: expected 8 numbers; got {line!r}") from None
        if len(vals) != 8:
            raise FileFormatError(
                f"{path}:{n}: expected 'timestamp tx ty tz qx qy qz qw' (8 numbers); got {len(vals)}"
            )
        rows.append(vals)
    if not rows:
        raise FileFormatError(f"{path}: no poses")
    a = np.array(rows, dtype=np.float64)
    a = a[np.argsort(a[:, 0], kind="stable")]
    quat_wxyz = a[:, [7, 4, 5, 6]]
    norms = np.linalg.norm(quat_wxyz, axis=1)
    if not np.all(np.isfinite(a)) or np.any(norms < 1e-9):
        raise FileFormatError(f"{path}: poses must be finite with non-zero quaternions")
    return a[:, 0], a[:, 1:4], quat_wxyz / norms[:, None]


def _imread(path: Path, flags: int) -> NDArray[Any]:
    import cv2

    img = cv2.imread(str(path), flags)
    if img is None:
        raise FileFormatError(f"{path}: image missing or unreadable")
    return np.asarray(img)


def _rgb(path: Path) -> NDArray[np.uint8]:
    import cv2

    img = _imread(path, cv2.IMREAD_COLOR)
    return np.ascontiguousarray(img[..., ::-1]).astype(np.uint8, copy=False)


def read_tum(
    folder: str | os.PathLike[str],
    *,
    poses: str | os.PathLike[str] | None = None,
    camera_file: str | os.PathLike[str] | None = None,
    depth_scale: float = 5000.0,
    max_dt_s: float = 0.02,
    max_pose_dt_s: float = 0.1,
) -> Recording:
    """Open a TUM RGB-D folder (see the module docstring).

    Parameters
    ----------
    folder : path
        The folder with ``rgb.txt`` and ``depth.txt``.
    poses : path, optional
        Trajectory file (TUM format); default ``groundtruth.txt`` (or ``trajectory.txt``,
        ``poses.txt``) in the folder.
    camera_file : path, optional
        Intrinsics (ROS ``camera_info`` YAML or ``width/height/fx/fy/cx/cy``).
    depth_scale : float
        Depth PNG units per metre.
    max_dt_s : float
        Colour-depth association tolerance.
    max_pose_dt_s : float
        A frame needs trajectory samples this close to its colour stamp.

    Returns
    -------
    Recording
        Every colour image with a depth image within ``max_dt_s`` and a pose within
        ``max_pose_dt_s``; ``skipped`` counts the others (``no_depth``, ``no_pose``).
    """
    root = Path(folder)
    if not is_tum_folder(root):
        raise FileFormatError(f"{root}: not a TUM RGB-D folder (needs rgb.txt and depth.txt)")
    scale = check_depth_scale(depth_scale)
    rgb_t, rgb_names = _read_list(root / "rgb.txt")
    dep_t, dep_names = _read_list(root / "depth.txt")
    if poses is not None:
        traj = Path(poses)
        if not traj.is_file():
            raise FileFormatError(f"--poses {traj}: no such file")
    else:
        found = [root / n for n in TRAJECTORY_NAMES if (root / n).is_file()]
        if not found:
            raise FileFormatError(
                f"{root}: no trajectory ({', '.join(TRAJECTORY_NAMES)}); give one with --poses"
            )
        traj = found[0]
    pt, pp, pq = _read_trajectory(traj)
    order = np.argsort(dep_t, kind="stable")
    dep_sorted = dep_t[order]
    match = associate_stamps(rgb_t, dep_sorted, max_dt_s=max_dt_s)
    refs: list[_FrameRef] = []
    skipped = {"no_depth": 0, "no_pose": 0}
    for i, (t, name) in enumerate(zip(rgb_t.tolist(), rgb_names, strict=True)):
        if match[i] < 0:
            skipped["no_depth"] += 1
            continue
        pose = interpolate_pose(pt, pp, pq, t, max_gap_s=max_pose_dt_s)
        if pose is None:
            skipped["no_pose"] += 1
            continue
        depth_name = dep_names[int(order[match[i]])]
        refs.append(_FrameRef(i, float(t), pose, (root / name, root / depth_name)))
    if not refs:
        raise no_frames_error(str(root), skipped)
    if camera_file is not None:
        cam = load_camera_file(camera_file)
    elif (root / "camera.yaml").is_file():
        cam = load_camera_file(root / "camera.yaml")
    else:
        import cv2

        first = _imread(refs[0].payload[0], cv2.IMREAD_UNCHANGED)
        h, w = first.shape[:2]
        cam = scaled_vga_intrinsics(TUM_DEFAULT_INTRINSICS, width=w, height=h)
    keyframes = None
    meta = root / "strive.json"
    if meta.is_file():
        try:
            doc = json.loads(meta.read_text(encoding="utf-8"))
            keyframes = tuple(int(k) for k in doc.get("keyframes", []))
        except (json.JSONDecodeError, TypeError, ValueError, AttributeError):
            raise FileFormatError(f"{meta}: not a strive recording sidecar") from None

    def decode(ref: _FrameRef) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        import cv2

        rgb_path, depth_path = ref.payload
        raw = _imread(depth_path, cv2.IMREAD_UNCHANGED)
        return _rgb(rgb_path), depth_from_raw(raw, units_per_m=scale)

    return Recording(
        source=str(root),
        kind="tum",
        intrinsics=cam,
        refs=refs,
        decode=decode,
        skipped=skipped,
        keyframes=keyframes,
        info={"trajectory": str(traj), "depth_scale": scale},
    )


def camera_yaml(cam: CameraIntrinsics) -> str:
    """A ROS ``camera_info`` YAML for ``cam`` (no distortion)."""
    k = [cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0]
    p = [cam.fx, 0.0, cam.cx, 0.0, 0.0, cam.fy, cam.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    fmt = ", ".join
    return (
        f"image_width: {cam.width}\nimage_height: {cam.height}\ncamera_name: strive\n"
        f"camera_matrix:\n  rows: 3\n  cols: 3\n  data: [{fmt(repr(float(v)) for v in k)}]\n"
        "distortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n"
        "  data: [0.0, 0.0, 0.0, 0.0, 0.0]\n"
        f"projection_matrix:\n  rows: 3\n  cols: 4\n  data: [{fmt(repr(float(v)) for v in p)}]\n"
    )


def write_tum(
    folder: str | os.PathLike[str],
    frames: Iterable[RecordedFrame],
    *,
    intrinsics: CameraIntrinsics,
    depth_scale: float = 5000.0,
    keyframes: Iterable[int] | None = None,
) -> Path:
    """Write frames as a TUM RGB-D folder (PNG colour, 16-bit PNG depth, ``groundtruth.txt``).

    Depth beyond 65534 / ``depth_scale`` metres (13.1 m at 5000) or invalid is written as 0.
    Adds ``camera.yaml`` (the intrinsics) and, with ``keyframes``, ``strive.json``.
    """
    import cv2

    root = Path(folder)
    (root / "rgb").mkdir(parents=True, exist_ok=True)
    (root / "depth").mkdir(parents=True, exist_ok=True)
    scale = check_depth_scale(depth_scale)
    rgb_lines = ["# color images", "# timestamp filename"]
    depth_lines = ["# depth maps", "# timestamp filename"]
    traj = ["# ground truth trajectory", "# timestamp tx ty tz qx qy qz qw"]
    for f in frames:
        stamp = f"{f.stamp_s:.6f}"
        rgb_name, depth_name = f"rgb/{stamp}.png", f"depth/{stamp}.png"
        if not cv2.imwrite(str(root / rgb_name), np.ascontiguousarray(f.rgb[..., ::-1])):
            raise FileFormatError(f"{root / rgb_name}: cannot write")
        if not cv2.imwrite(str(root / depth_name), depth_to_raw(f.depth, units_per_m=scale)):
            raise FileFormatError(f"{root / depth_name}: cannot write")
        rgb_lines.append(f"{stamp} {rgb_name}")
        depth_lines.append(f"{stamp} {depth_name}")
        p = f.camera2world.position
        w, x, y, z = f.camera2world.quaternion
        traj.append(f"{stamp} {p[0]:.9f} {p[1]:.9f} {p[2]:.9f} {x:.12f} {y:.12f} {z:.12f} {w:.12f}")
    (root / "rgb.txt").write_text("\n".join(rgb_lines) + "\n", encoding="utf-8")
    (root / "depth.txt").write_text("\n".join(depth_lines) + "\n", encoding="utf-8")
    (root / "groundtruth.txt").write_text("\n".join(traj) + "\n", encoding="utf-8")
    (root / "camera.yaml").write_text(camera_yaml(intrinsics), encoding="utf-8")
    if keyframes is not None:
        doc = {"format": "strive.recording", "version": 1, "keyframes": sorted(set(keyframes))}
        (root / "strive.json").write_text(json.dumps(doc) + "\n", encoding="utf-8")
    return root
