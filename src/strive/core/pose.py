"""Rigid transforms (SE(3)) with 2-D helpers, in the world frame of DESIGN.md §3.

A :class:`Pose3D` named ``a2b`` maps coordinates in frame ``a`` to frame ``b``:
``p_b = R @ p_a + t``.

>>> p = Pose3D.from_xy_yaw(1.0, 2.0, math.pi / 2)
>>> np.round(p.transform_points(np.array([[1.0, 0.0, 0.0]])), 6).tolist()
[[1.0, 3.0, 0.0]]
>>> round(p.yaw_rad, 6)
1.570796
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import field_validator

from strive.core._model import FrozenModel
from strive.core.defaults import CAMERA_HEIGHT_M

__all__ = ["OPTICAL2BODY", "Pose3D"]

#: Rotation taking optical-frame vectors (x right, y down, z forward) to body-frame vectors
#: (x forward, y left, z up).
OPTICAL2BODY: NDArray[np.float64] = np.array(
    [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]], dtype=np.float64
)


def _quat_to_matrix(q: tuple[float, float, float, float]) -> NDArray[np.float64]:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ],
        dtype=np.float64,
    )


def _matrix_to_quat(r: NDArray[np.float64]) -> tuple[float, float, float, float]:
    m = r
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 0.5 / math.sqrt(trace + 1.0)
        w, x, y, z = (
            0.25 / s,
            (m[2, 1] - m[1, 2]) * s,
            (m[0, 2] - m[2, 0]) * s,
            (m[1, 0] - m[0, 1]) * s,
        )
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (
            (m[2, 1] - m[1, 2]) / s,
            0.25 * s,
            (m[0, 1] + m[1, 0]) / s,
            (m[0, 2] + m[2, 0]) / s,
        )
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (
            (m[0, 2] - m[2, 0]) / s,
            (m[0, 1] + m[1, 0]) / s,
            0.25 * s,
            (m[1, 2] + m[2, 1]) / s,
        )
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (
            (m[1, 0] - m[0, 1]) / s,
            (m[0, 2] + m[2, 0]) / s,
            (m[1, 2] + m[2, 1]) / s,
            0.25 * s,
        )
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if w < 0:
        n = -n
    return (float(w / n), float(x / n), float(y / n), float(z / n))


class Pose3D(FrozenModel):
    """A rigid transform: translation in metres and a unit quaternion ``(w, x, y, z)``."""

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    @field_validator("position")
    @classmethod
    def _finite_position(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        if not all(math.isfinite(c) for c in v):
            raise ValueError(f"position must be finite; got {v}")
        return v

    @field_validator("quaternion")
    @classmethod
    def _unit_quaternion(
        cls, v: tuple[float, float, float, float]
    ) -> tuple[float, float, float, float]:
        n = math.sqrt(sum(c * c for c in v))
        if not math.isfinite(n) or n < 1e-9:
            raise ValueError(f"quaternion must be finite and non-zero; got {v}")
        return (v[0] / n, v[1] / n, v[2] / n, v[3] / n)

    # construction -----------------------------------------------------------------------
    @classmethod
    def from_matrix(cls, matrix: ArrayLike) -> Pose3D:
        """Build from a 4x4 homogeneous matrix (the rotation block must be orthonormal)."""
        from strive.core.checks import check_array
        from strive.core.errors import InputError

        m = check_array(matrix, "matrix", shape=(4, 4), dtype=np.float64, finite=True)
        r = m[:3, :3]
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise InputError("matrix must have a proper rotation in its top-left 3x3 block")
        return cls(position=tuple(float(c) for c in m[:3, 3]), quaternion=_matrix_to_quat(r))

    @classmethod
    def from_rotation_translation(cls, rotation: ArrayLike, translation: ArrayLike) -> Pose3D:
        """Build from a 3x3 rotation matrix and a 3-vector."""
        m = np.eye(4)
        m[:3, :3] = np.asarray(rotation, dtype=np.float64)
        m[:3, 3] = np.asarray(translation, dtype=np.float64)
        return cls.from_matrix(m)

    @classmethod
    def from_xy_yaw(cls, x: float, y: float, yaw_rad: float, *, z: float = 0.0) -> Pose3D:
        """A planar body pose: position ``(x, y, z)`` and yaw about +z (counter-clockwise)."""
        h = 0.5 * yaw_rad
        return cls(
            position=(float(x), float(y), float(z)), quaternion=(math.cos(h), 0.0, 0.0, math.sin(h))
        )

    @classmethod
    def camera_from_base(
        cls,
        x: float,
        y: float,
        yaw_rad: float,
        *,
        height_m: float = CAMERA_HEIGHT_M,
        pitch_rad: float = 0.0,
    ) -> Pose3D:
        """The optical-frame ``camera2world`` pose of a camera on a planar base.

        ``pitch_rad`` > 0 tilts the camera down. The camera sits ``height_m`` above the floor at
        the base position and looks along the base heading.
        """
        cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
        cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
        yaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        pitch = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
        rot = yaw @ pitch @ OPTICAL2BODY  # a product of rotations: no orthonormality check
        return cls(position=(float(x), float(y), float(height_m)), quaternion=_matrix_to_quat(rot))

    # views --------------------------------------------------------------------------------
    @property
    def rotation(self) -> NDArray[np.float64]:
        """The 3x3 rotation matrix (a new array)."""
        return _quat_to_matrix(self.quaternion)

    @property
    def matrix(self) -> NDArray[np.float64]:
        """The 4x4 homogeneous matrix (a new array)."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.position
        return m

    @property
    def xy(self) -> tuple[float, float]:
        """The planar position ``(x, y)`` in metres."""
        return (self.position[0], self.position[1])

    @property
    def yaw_rad(self) -> float:
        """Heading in the floor plane of this frame's forward axis.

        The forward axis is body +x for body poses; for optical camera poses (whose +z looks
        forward) use :attr:`camera_yaw_rad`.
        """
        r = self.rotation
        return math.atan2(r[1, 0], r[0, 0])

    @property
    def camera_yaw_rad(self) -> float:
        """Heading in the floor plane of the optical axis (+z) of a ``camera2world`` pose."""
        r = self.rotation
        return math.atan2(r[1, 2], r[0, 2])

    # algebra ------------------------------------------------------------------------------
    def inverse(self) -> Pose3D:
        """The inverse transform (``b2a`` for an ``a2b`` pose)."""
        r = self.rotation
        t = np.asarray(self.position)
        return Pose3D.from_rotation_translation(r.T, -r.T @ t)

    def compose(self, other: Pose3D) -> Pose3D:
        """``self ∘ other``: apply ``other`` first, then ``self``."""
        return Pose3D.from_matrix(self.matrix @ other.matrix)

    def transform_points(self, points: ArrayLike) -> NDArray[np.float64]:
        """Apply the transform to ``(N, 3)`` points; returns a new ``(N, 3)`` array."""
        from strive.core.checks import check_array

        p = check_array(points, "points", ndim=2, dtype=np.float64)
        if p.shape[1] != 3:
            from strive.core.errors import InputError

            raise InputError(f"points must have shape (N, 3); got shape {p.shape}")
        out: NDArray[np.float64] = p @ self.rotation.T + np.asarray(self.position)
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return self.model_dump(mode="json")
