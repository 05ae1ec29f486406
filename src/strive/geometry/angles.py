"""Angles.

>>> import math
>>> round(wrap_angle(3 * math.pi / 2), 6) == round(-math.pi / 2, 6)
True
>>> wrap_angle(np.array([0.0, 2 * math.pi])).round(6).tolist()
[0.0, 0.0]
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import NDArray

__all__ = ["wrap_angle"]


@overload
def wrap_angle(angle_rad: float) -> float: ...
@overload
def wrap_angle(angle_rad: NDArray[np.floating]) -> NDArray[np.float64]: ...


def wrap_angle(angle_rad: float | NDArray[np.floating]) -> float | NDArray[np.float64]:
    """``angle_rad`` (radians, scalar or array) wrapped into ``[-π, π)``; a new value."""
    if isinstance(angle_rad, np.ndarray):
        out: NDArray[np.float64] = (
            np.mod(angle_rad.astype(np.float64) + math.pi, 2.0 * math.pi) - math.pi
        )
        return out
    return (float(angle_rad) + math.pi) % (2.0 * math.pi) - math.pi
