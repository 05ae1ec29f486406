"""The one pinhole model: back-projection and projection (optical frame x right, y down, z fwd).

Everything in strive that turns pixels into rays or points into pixels calls this module: the
map (:mod:`strive.mapping.occupancy`), the object layer, the renderer of the simulator and the
policy's re-verification. The primitives are :func:`pixel_rays` (normalised image coordinates
``x = (u − cx) / fx``, ``y = (v − cy) / fy`` of pixel columns and rows),
:func:`normalised_coords` (the same for chosen pixels), :func:`camera_rays` (the grid of
``(x, y, 1)`` rays) and :func:`project_camera_points` (optical-frame points to pixels); the
world-frame functions build on them. ``dtype=np.float32`` selects the fast path (half the
memory traffic; float32 keeps millimetre precision over the 5 m depth range).

>>> import math
>>> from strive.core import CameraIntrinsics, Pose3D
>>> cam = CameraIntrinsics.from_hfov(width=4, height=2, hfov_rad=math.pi / 2)
>>> depth = np.full((2, 4), 2.0, dtype=np.float32)
>>> pts = depth_to_points(depth, cam, Pose3D.camera_from_base(0.0, 0.0, 0.0, height_m=1.0))
>>> pts.shape, bool(np.allclose(pts[:, 0], 2.0))
((8, 3), True)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from strive.core.camera import CameraIntrinsics
from strive.core.checks import check_array, check_int, check_positive
from strive.core.defaults import DEPTH_MAX_M, DEPTH_MIN_M
from strive.core.errors import InputError
from strive.core.pose import Pose3D

__all__ = [
    "DEPTH_MAX_M",
    "DEPTH_MIN_M",
    "camera_rays",
    "depth_to_points",
    "intrinsics_matrix",
    "normalised_coords",
    "pixel_rays",
    "pixels_to_points",
    "project_camera_points",
    "project_points",
    "split_heading",
    "valid_depth_mask",
    "visible_box",
]


_FLOATS = (np.float32, np.float64)


def _float_dtype(dtype: Any) -> type[np.floating[Any]]:
    dt = np.dtype(dtype).type
    if dt not in _FLOATS:
        raise InputError(f"dtype must be float32 or float64; got {np.dtype(dtype).name}")
    return dt  # type: ignore[no-any-return]


def intrinsics_matrix(intrinsics: CameraIntrinsics) -> NDArray[np.float64]:
    """The 3×3 pinhole matrix ``K`` (pixels from normalised coordinates)."""
    k = intrinsics
    return np.array([[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])


def pixel_rays(
    intrinsics: CameraIntrinsics, *, stride: int = 1, dtype: Any = np.float64
) -> tuple[NDArray[np.floating[Any]], NDArray[np.floating[Any]]]:
    """Normalised image coordinates of every ``stride``-th pixel column and row.

    Returns
    -------
    x : ndarray, shape (ceil(W / stride),)
        ``(u − cx) / fx`` for ``u = 0, stride, …``.
    y : ndarray, shape (ceil(H / stride),)
        ``(v − cy) / fy`` for ``v = 0, stride, …``.

    >>> import math
    >>> from strive.core import CameraIntrinsics
    >>> x, y = pixel_rays(CameraIntrinsics.from_hfov(width=4, height=2, hfov_rad=math.pi / 2))
    >>> np.round(x, 3).tolist(), np.round(y, 3).tolist()
    ([-1.0, -0.5, 0.0, 0.5], [-0.5, 0.0])
    """
    s = check_int(stride, "stride", minimum=1)
    dt = _float_dtype(dtype)
    k = intrinsics
    x = ((np.arange(0, k.width, s, dtype=np.float64) - k.cx) / k.fx).astype(dt)
    y = ((np.arange(0, k.height, s, dtype=np.float64) - k.cy) / k.fy).astype(dt)
    return x, y


def normalised_coords(
    rows: ArrayLike, cols: ArrayLike, intrinsics: CameraIntrinsics, *, dtype: Any = np.float64
) -> tuple[NDArray[np.floating[Any]], NDArray[np.floating[Any]]]:
    """Normalised image coordinates ``((u − cx) / fx, (v − cy) / fy)`` of pixels
    ``(rows[i], cols[i])``, shape (N,) each (multiply by depth for optical-frame points)."""
    dt = _float_dtype(dtype)
    v = np.asarray(rows, dtype=np.float64)
    u = np.asarray(cols, dtype=np.float64)
    k = intrinsics
    return ((u - k.cx) / k.fx).astype(dt, copy=False), ((v - k.cy) / k.fy).astype(dt, copy=False)


def camera_rays(
    intrinsics: CameraIntrinsics, *, stride: int = 1, dtype: Any = np.float64
) -> NDArray[np.floating[Any]]:
    """Optical-frame rays ``(x, y, 1)`` of every ``stride``-th pixel, row-major, shape (3, N):
    a pixel's optical-frame point is its ray times its depth."""
    x, y = pixel_rays(intrinsics, stride=stride, dtype=dtype)
    xx, yy = np.meshgrid(x, y)
    return np.stack([xx.ravel(), yy.ravel(), np.ones(xx.size, dtype=x.dtype)])


def split_heading(rotation: ArrayLike) -> tuple[float, NDArray[np.float64]]:
    """Split a ``camera2world`` rotation into a heading about the world z axis and a tilt.

    ``rotation = Rz(heading_rad) @ tilt``, where ``heading_rad`` is the azimuth of the optical
    axis (0 when the camera looks straight up or down). The tilt is therefore the same for
    every heading of a camera on a planar base, so per-pixel quantities that depend only on
    it (ray elevation, horizontal extent, azimuth relative to the heading) can be computed
    once and reused while the robot turns and drives.

    Parameters
    ----------
    rotation : array_like, shape (3, 3)
        Rotation matrix, optical frame to world.

    Returns
    -------
    heading_rad : float
        In ``(−π, π]``.
    tilt : ndarray of float64, shape (3, 3)
        ``Rz(−heading_rad) @ rotation``; its optical axis lies in the x–z plane, x ≥ 0.

    >>> import math
    >>> from strive.core import Pose3D
    >>> r = Pose3D.camera_from_base(1.0, 2.0, 0.5, pitch_rad=0.2).rotation
    >>> heading, tilt = split_heading(r)
    >>> round(heading, 6)
    0.5
    >>> level = Pose3D.camera_from_base(0.0, 0.0, 0.0, pitch_rad=0.2).rotation
    >>> bool(np.allclose(tilt, level))
    True
    """
    r = check_array(rotation, "rotation", shape=(3, 3), dtype=np.float64, finite=True)
    ax, ay = float(r[0, 2]), float(r[1, 2])
    heading = math.atan2(ay, ax) if math.hypot(ax, ay) > 1e-9 else 0.0
    c, s = math.cos(heading), math.sin(heading)
    unyaw = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return heading, unyaw @ r


def project_camera_points(
    points_cam: ArrayLike, intrinsics: CameraIntrinsics
) -> NDArray[np.float64]:
    """Pixel coordinates ``(u, v)`` of optical-frame points, shape (N, 2); meaningless where
    ``z <= 0``."""
    p = check_array(points_cam, "points_cam", ndim=2, dtype=np.float64)
    if p.shape[1] != 3:
        raise InputError(f"points_cam must have shape (N, 3); got shape {p.shape}")
    k = intrinsics
    z = p[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = k.fx * p[:, 0] / z + k.cx
        v = k.fy * p[:, 1] / z + k.cy
    return np.stack([u, v], axis=1)


def valid_depth_mask(
    depth: ArrayLike, *, depth_min_m: float = DEPTH_MIN_M, depth_max_m: float = DEPTH_MAX_M
) -> NDArray[np.bool_]:
    """Pixels whose depth is finite and inside ``[depth_min_m, depth_max_m]`` (0 is invalid).

    Parameters
    ----------
    depth : array_like, shape (H, W)
        Depth in metres.
    depth_min_m, depth_max_m : float
        The valid range.

    Returns
    -------
    ndarray of bool, shape (H, W)
    """
    d = check_array(depth, "depth", ndim=2)
    lo = check_positive(depth_min_m, "depth_min_m")
    hi = check_positive(depth_max_m, "depth_max_m")
    if hi <= lo:
        raise InputError(f"depth_max_m must exceed depth_min_m; got {hi} <= {lo}")
    with np.errstate(invalid="ignore"):
        ok: NDArray[np.bool_] = np.isfinite(d) & (d >= lo) & (d <= hi)
    return ok


def pixels_to_points(
    depth: ArrayLike,
    intrinsics: CameraIntrinsics,
    camera2world: Pose3D,
    rows: ArrayLike,
    cols: ArrayLike,
    *,
    dtype: Any = np.float64,
) -> NDArray[np.floating[Any]]:
    """World points of pixels ``(rows[i], cols[i])`` using their depth (no validity filtering).

    Parameters
    ----------
    depth : array_like, shape (H, W)
        Depth in metres along the optical axis.
    intrinsics : CameraIntrinsics
        Pinhole model matching ``depth``.
    camera2world : Pose3D
        Optical frame to world.
    rows, cols : array_like of int, shape (N,)
        Pixel coordinates.
    dtype : {float64, float32}
        Precision of the arithmetic and the result (float32: the fast path).

    Returns
    -------
    ndarray, shape (N, 3)
    """
    d = check_array(depth, "depth", ndim=2)
    v = check_array(rows, "rows", ndim=1, dtype=np.int64)
    u = check_array(cols, "cols", ndim=1, dtype=np.int64)
    if v.shape != u.shape:
        raise InputError(f"rows and cols must have the same length; got {v.shape} and {u.shape}")
    dt = _float_dtype(dtype)
    z = d[v, u].astype(dt)
    xn, yn = normalised_coords(v, u, intrinsics, dtype=dt)
    x = xn * z
    y = yn * z
    r = camera2world.rotation.astype(dt)
    t = np.asarray(camera2world.position, dtype=dt)
    out = np.empty((z.shape[0], 3), dtype=dt)
    for k in range(3):
        out[:, k] = r[k, 0] * x + r[k, 1] * y + r[k, 2] * z + t[k]
    return out


def depth_to_points(
    depth: ArrayLike,
    intrinsics: CameraIntrinsics,
    camera2world: Pose3D,
    *,
    depth_min_m: float = DEPTH_MIN_M,
    depth_max_m: float = DEPTH_MAX_M,
    stride: int = 1,
    dtype: Any = np.float64,
) -> NDArray[np.floating[Any]]:
    """Back-project every valid depth pixel to world coordinates.

    Invalid depth (NaN, inf, 0 or outside the valid range) is dropped, never propagated.

    Parameters
    ----------
    depth : array_like, shape (H, W)
        Depth in metres along the optical axis.
    intrinsics : CameraIntrinsics
        Pinhole model; its size must match ``depth``.
    camera2world : Pose3D
        Optical frame to world.
    depth_min_m, depth_max_m : float
        Valid depth range.
    stride : int
        Use every ``stride``-th row and column.
    dtype : {float64, float32}
        Precision of the arithmetic and the result (float32: the fast path; it agrees with
        float64 to well under a millimetre over the depth range).

    Returns
    -------
    ndarray, shape (N, 3)
        World points of the valid pixels, row-major order.
    """
    d = check_array(depth, "depth", ndim=2)
    if d.shape != (intrinsics.height, intrinsics.width):
        raise InputError(
            f"depth must have shape ({intrinsics.height}, {intrinsics.width}) to match "
            f"intrinsics; got {d.shape}"
        )
    s = check_int(stride, "stride", minimum=1)
    ok = valid_depth_mask(d[::s, ::s], depth_min_m=depth_min_m, depth_max_m=depth_max_m)
    v, u = np.nonzero(ok)
    if s > 1:
        v *= s
        u *= s
    return pixels_to_points(d, intrinsics, camera2world, v, u, dtype=dtype)


def project_points(
    points: ArrayLike, intrinsics: CameraIntrinsics, camera2world: Pose3D
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Project world points into the image.

    Parameters
    ----------
    points : array_like, shape (N, 3)
        World points in metres.
    intrinsics : CameraIntrinsics
        Pinhole model.
    camera2world : Pose3D
        Optical frame to world.

    Returns
    -------
    uv : ndarray of float64, shape (N, 2)
        Pixel coordinates ``(u, v)``; meaningless where ``z <= 0``.
    z : ndarray of float64, shape (N,)
        Depth along the optical axis (negative behind the camera).
    """
    p = check_array(points, "points", ndim=2, dtype=np.float64)
    if p.shape[1] != 3:
        raise InputError(f"points must have shape (N, 3); got shape {p.shape}")
    cam = camera2world.inverse().transform_points(p)
    return project_camera_points(cam, intrinsics), cam[:, 2]


def visible_box(
    points: ArrayLike,
    intrinsics: CameraIntrinsics,
    camera2world: Pose3D,
    *,
    min_depth_m: float = 0.3,
    min_points: int = 5,
) -> tuple[int, int, int, int] | None:
    """The pixel box ``(u_min, v_min, u_max, v_max)`` (exclusive maxima) of the world points
    that project inside the image at least ``min_depth_m`` in front of the camera; ``None``
    when fewer than ``min_points`` do (occlusion is not checked).

    >>> import math
    >>> from strive.core import CameraIntrinsics, Pose3D
    >>> cam = CameraIntrinsics.from_hfov(width=64, height=48, hfov_rad=math.pi / 2)
    >>> pose = Pose3D.camera_from_base(0.0, 0.0, 0.0, height_m=1.0)
    >>> pts = np.array([[2.0, y, z] for y in (-0.1, 0.1) for z in (0.9, 1.1)] * 3)
    >>> visible_box(pts, cam, pose)
    (30, 22, 34, 26)
    """
    uv, z = project_points(points, intrinsics, camera2world)
    ok = (
        (z > min_depth_m)
        & (uv[:, 0] >= 0)
        & (uv[:, 0] < intrinsics.width)
        & (uv[:, 1] >= 0)
        & (uv[:, 1] < intrinsics.height)
    )
    if int(ok.sum()) < min_points:
        return None
    u, v = uv[ok, 0], uv[ok, 1]
    return (int(u.min()), int(v.min()), int(u.max()) + 1, int(v.max()) + 1)
