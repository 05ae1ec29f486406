"""Pinhole camera intrinsics.

>>> cam = CameraIntrinsics.from_hfov(width=640, height=480, hfov_rad=math.radians(79.0))
>>> round(cam.fx, 3), cam.cx, cam.cy
(388.191, 320.0, 240.0)
"""

from __future__ import annotations

import math

from pydantic import Field

from strive.core._model import FrozenModel

__all__ = ["DEFAULT_HFOV_RAD", "CameraIntrinsics"]

DEFAULT_HFOV_RAD = math.radians(79.0)


class CameraIntrinsics(FrozenModel):
    """Pinhole intrinsics of an undistorted camera in the optical frame (x right, y down, z forward).

    Attributes
    ----------
    width, height : int
        Image size in pixels.
    fx, fy : float
        Focal lengths in pixels.
    cx, cy : float
        Principal point in pixels (pixel centres at integer + 0.5 offsets are not used: pixel
        ``(v, u)`` looks along ``((u - cx) / fx, (v - cy) / fy, 1)``).
    """

    width: int = Field(gt=0)
    height: int = Field(gt=0)
    fx: float = Field(gt=0)
    fy: float = Field(gt=0)
    cx: float
    cy: float

    @classmethod
    def from_hfov(
        cls, *, width: int = 640, height: int = 480, hfov_rad: float = DEFAULT_HFOV_RAD
    ) -> CameraIntrinsics:
        """Square-pixel intrinsics with ``f = (W / 2) / tan(hfov / 2)`` (DESIGN.md §3)."""
        from strive.core.checks import check_in_range, check_int

        width = check_int(width, "width", minimum=1)
        height = check_int(height, "height", minimum=1)
        hfov_rad = check_in_range(hfov_rad, "hfov_rad", 1e-3, math.pi - 1e-3)
        f = (width / 2.0) / math.tan(hfov_rad / 2.0)
        return cls(width=width, height=height, fx=f, fy=f, cx=width / 2.0, cy=height / 2.0)

    @property
    def hfov_rad(self) -> float:
        """Horizontal field of view in radians."""
        return 2.0 * math.atan(self.width / (2.0 * self.fx))

    @property
    def vfov_rad(self) -> float:
        """Vertical field of view in radians."""
        return 2.0 * math.atan(self.height / (2.0 * self.fy))
