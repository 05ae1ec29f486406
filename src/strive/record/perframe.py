"""Per-frame folders as 7-Scenes, 3DMatch and TSDF-fusion tools write them.

``frame-XXXXXX.color.png`` (or ``.jpg``), ``frame-XXXXXX.depth.png`` (16-bit millimetres; 0 and
65535 mean no measurement), ``frame-XXXXXX.pose.txt`` (a 4×4 camera-to-world matrix in OpenCV
camera axes) and ``camera-intrinsics.txt`` (a 3×3 matrix; without it the 7-Scenes calibration
fx = fy = 585, cx = 320, cy = 240 is used, scaled to the image size). Colour of another size
than the depth (7-Scenes' colour is not registered to its depth) is resampled to the depth grid. Frames whose pose is
missing or not a rigid transform (3DMatch marks lost tracking with ``-inf``) are skipped and
counted. The frame number is the frame index of ``--detections``.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.core.camera import CameraIntrinsics
from strive.core.errors import FileFormatError, InputError
from strive.core.pose import Pose3D
from strive.record.frames import (
    RecordedFrame,
    Recording,
    _FrameRef,
    check_depth_scale,
    depth_from_raw,
    depth_to_raw,
    load_camera_file,
    no_frames_error,
    scaled_vga_intrinsics,
)

__all__ = ["SEVEN_SCENES_INTRINSICS", "is_frame_folder", "read_frame_folder", "write_frame_folder"]

#: fx, fy, cx, cy of 7-Scenes' depth camera at 640×480.
SEVEN_SCENES_INTRINSICS = (585.0, 585.0, 320.0, 240.0)
_COLOR = re.compile(r"^frame-(\d+)\.color\.(png|jpg|jpeg)$", re.IGNORECASE)


def _color_files(root: Path) -> dict[int, Path]:
    out: dict[int, Path] = {}
    for p in root.iterdir():
        m = _COLOR.match(p.name)
        if m:
            out.setdefault(int(m.group(1)), p)
    return out


def is_frame_folder(path: str | os.PathLike[str]) -> bool:
    """True for a folder holding ``frame-XXXXXX.color.*`` files."""
    p = Path(path)
    return p.is_dir() and any(_COLOR.match(q.name) for q in p.iterdir())


def _read_matrix(path: Path, shape: tuple[int, int]) -> NDArray[np.float64]:
    try:
        vals = [float(v) for v in path.read_text(encoding="utf-8").replace(",", " ").split()]
    except ValueError:
        raise FileFormatError(f"{path}: expected {shape[0]}x{shape[1]} numbers") from None
    if len(vals) != shape[0] * shape[1]:
        raise FileFormatError(
            f"{path}: expected {shape[0] * shape[1]} numbers ({shape[0]}x{shape[1]}); got {len(vals)}"
        )
    return np.array(vals, dtype=np.float64).reshape(shape)


def read_frame_folder(
    folder: str | os.PathLike[str],
    *,
    camera_file: str | os.PathLike[str] | None = None,
    depth_scale: float = 1000.0,
) -> Recording:
    """Open a 7-Scenes/3DMatch per-frame folder (see the module docstring).

    Parameters
    ----------
    folder : path
        The folder with the ``frame-XXXXXX.*`` files.
    camera_file : path, optional
        Intrinsics as a YAML/JSON camera file; overrides ``camera-intrinsics.txt``.
    depth_scale : float
        Depth PNG units per metre (1000: millimetres).

    Returns
    -------
    Recording
        Every frame with a depth image and a valid pose file; ``skipped`` counts the others
        (``no_depth``, ``no_pose``, ``bad_pose``).
    """
    import cv2

    root = Path(folder)
    if not is_frame_folder(root):
        raise FileFormatError(f"{root}: no frame-XXXXXX.color.png/jpg files")
    scale = check_depth_scale(depth_scale)
    colors = _color_files(root)
    refs: list[_FrameRef] = []
    skipped = {"no_depth": 0, "no_pose": 0, "bad_pose": 0}
    for idx in sorted(colors):
        stem = colors[idx].name.split(".")[0]
        depth = root / f"{stem}.depth.png"
        pose_file = root / f"{stem}.pose.txt"
        if not depth.is_file():
            skipped["no_depth"] += 1
            continue
        if not pose_file.is_file():
            skipped["no_pose"] += 1
            continue
        m = _read_matrix(pose_file, (4, 4))
        try:
            pose = Pose3D.from_matrix(m) if np.all(np.isfinite(m)) else None
        except InputError:
            pose = None
        if pose is None:
            skipped["bad_pose"] += 1
            continue
        refs.append(_FrameRef(idx, float(idx), pose, (colors[idx], depth)))
    if not refs:
        raise no_frames_error(str(root), skipped)
    first = cv2.imread(str(refs[0].payload[1]), cv2.IMREAD_UNCHANGED)
    if first is None:
        raise FileFormatError(f"{refs[0].payload[1]}: image unreadable")
    h, w = first.shape[:2]
    if camera_file is not None:
        cam = load_camera_file(camera_file)
    elif (root / "camera-intrinsics.txt").is_file():
        k = _read_matrix(root / "camera-intrinsics.txt", (3, 3))
        cam = CameraIntrinsics(
            width=w,
            height=h,
            fx=float(k[0, 0]),
            fy=float(k[1, 1]),
            cx=float(k[0, 2]),
            cy=float(k[1, 2]),
        )
    else:
        cam = scaled_vga_intrinsics(SEVEN_SCENES_INTRINSICS, width=w, height=h)

    def decode(ref: _FrameRef) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        color_path, depth_path = ref.payload
        img: Any = cv2.imread(str(color_path), cv2.IMREAD_COLOR)
        raw: Any = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
        if img is None or raw is None:
            raise FileFormatError(f"{root}: frame {ref.index} images unreadable")
        d = depth_from_raw(raw, units_per_m=scale)
        rgb = np.ascontiguousarray(img[..., ::-1])
        if rgb.shape[:2] != d.shape:
            # unregistered colour of another size (7-Scenes): resample to the depth grid; the
            # colour is only used for detection and display
            rgb = cv2.resize(rgb, (d.shape[1], d.shape[0]), interpolation=cv2.INTER_AREA)
        return rgb.astype(np.uint8, copy=False), d

    return Recording(
        source=str(root),
        kind="frames",
        intrinsics=cam,
        refs=refs,
        decode=decode,
        skipped=skipped,
        info={"depth_scale": scale},
    )


def write_frame_folder(
    folder: str | os.PathLike[str],
    frames: Iterable[RecordedFrame],
    *,
    intrinsics: CameraIntrinsics,
    depth_scale: float = 1000.0,
) -> Path:
    """Write frames in the 7-Scenes/3DMatch layout (PNG colour, 16-bit depth in mm, 4×4 poses)."""
    import cv2

    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    scale = check_depth_scale(depth_scale)
    k = np.array([[intrinsics.fx, 0, intrinsics.cx], [0, intrinsics.fy, intrinsics.cy], [0, 0, 1]])
    np.savetxt(root / "camera-intrinsics.txt", k, fmt="%.9f")
    for f in frames:
        stem = root / f"frame-{f.index:06d}"
        if not cv2.imwrite(f"{stem}.color.png", np.ascontiguousarray(f.rgb[..., ::-1])):
            raise FileFormatError(f"{stem}.color.png: cannot write")
        cv2.imwrite(f"{stem}.depth.png", depth_to_raw(f.depth, units_per_m=scale))
        np.savetxt(f"{stem}.pose.txt", f.camera2world.matrix, fmt="%.9f")
    return root
