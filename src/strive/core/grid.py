"""The geometry of a 2-D grid over the floor plane.

Cells are ``(row, col)``. Row ``r`` spans ``y`` in ``[origin_y + r * res, origin_y + (r + 1) * res)``
and column ``c`` spans ``x`` likewise, so rows grow along +y and columns along +x; display with
``origin="lower"`` to see the map unmirrored. The converters live in
:mod:`strive.geometry.grid` (``world_to_cell``, ``cell_to_world``).

>>> spec = GridSpec(origin_xy=(-5.0, -5.0), resolution_m=0.05, shape=(200, 200))
>>> spec.extent_xy
(-5.0, -5.0, 5.0, 5.0)
"""

from __future__ import annotations

import math

from pydantic import Field, field_validator

from strive.core._model import FrozenModel

__all__ = ["GridSpec"]


class GridSpec(FrozenModel):
    """Origin (world ``x, y`` of the lower-left corner of cell ``(0, 0)``), cell size and shape."""

    origin_xy: tuple[float, float]
    resolution_m: float = Field(gt=0)
    shape: tuple[int, int]

    @field_validator("shape")
    @classmethod
    def _positive_shape(cls, v: tuple[int, int]) -> tuple[int, int]:
        if v[0] <= 0 or v[1] <= 0:
            raise ValueError(f"shape must be positive; got {v}")
        return v

    @field_validator("origin_xy")
    @classmethod
    def _finite_origin(cls, v: tuple[float, float]) -> tuple[float, float]:
        if not all(math.isfinite(c) for c in v):
            raise ValueError(f"origin_xy must be finite; got {v}")
        return v

    @property
    def extent_xy(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` in metres."""
        x0, y0 = self.origin_xy
        return (
            x0,
            y0,
            x0 + self.shape[1] * self.resolution_m,
            y0 + self.shape[0] * self.resolution_m,
        )

    @property
    def cell_area_m2(self) -> float:
        """Area of one cell in square metres."""
        return self.resolution_m * self.resolution_m
