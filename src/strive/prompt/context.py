"""The agent's state as the prompt describes it: target, position, room and trajectory.

>>> ctx = PromptContext(target="bed", current_viewpoint_id=2, position=(1.0, 2.0, 0.0),
...                     current_room_id=0, trajectory=((0.0, 0.0, 0.0), (1.0, 2.0, 0.0)))
>>> ctx.target, ctx.steps_taken
('bed', 0)
>>> compact_trajectory([(0, 0, 0), (0.1, 0, 0), (1, 0, 0)], min_step_m=0.5, keep=10)
((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

from pydantic import Field, field_validator, model_validator

from strive.core._model import FrozenModel
from strive.core.checks import check_int, check_positive
from strive.core.errors import InputError

__all__ = [
    "TRAJECTORY_KEEP",
    "TRAJECTORY_MIN_STEP_M",
    "PromptContext",
    "compact_trajectory",
]

#: Positions of the trajectory kept in the prompt (the most recent ones).
TRAJECTORY_KEEP = 10
#: A trajectory point closer than this to the last kept point is dropped, metres.
TRAJECTORY_MIN_STEP_M = 0.5

Vec3 = tuple[float, float, float]

_TARGET = re.compile(r"^[A-Za-z0-9][A-Za-z0-9 _\-]{0,63}$")


def compact_trajectory(
    trajectory: Sequence[Sequence[float]],
    *,
    min_step_m: float = TRAJECTORY_MIN_STEP_M,
    keep: int = TRAJECTORY_KEEP,
) -> tuple[Vec3, ...]:
    """Thin a trajectory for the prompt.

    Walks the positions in order and keeps one when it lies at least ``min_step_m`` (in the
    x-y plane) from the last kept position; the final position is always kept. Of the result
    only the last ``keep`` positions remain.

    Parameters
    ----------
    trajectory : sequence of (x, y, z)
        Positions in metres, oldest first.
    min_step_m : float, optional
        Minimum spacing between kept positions, metres.
    keep : int, optional
        Number of most recent positions kept.

    Returns
    -------
    tuple of (x, y, z)
        The thinned positions, oldest first, as floats.
    """
    min_step_m = check_positive(min_step_m, "min_step_m", allow_zero=True)
    keep = check_int(keep, "keep", minimum=1)
    pts = [tuple(float(c) for c in p) for p in trajectory]
    out: list[Vec3] = []
    for i, p in enumerate(pts):
        if len(p) != 3 or not all(math.isfinite(c) for c in p):
            raise InputError(f"trajectory[{i}] must be a finite (x, y, z); got {p}")
        q: Vec3 = (p[0], p[1], p[2])
        if not out or math.hypot(q[0] - out[-1][0], q[1] - out[-1][1]) >= min_step_m:
            out.append(q)
        elif i == len(pts) - 1:
            out[-1] = q
    return tuple(out[-keep:])


class PromptContext(FrozenModel):
    """What the prompt says about the agent.

    Attributes
    ----------
    target : str
        Target category (``"bed"``, ``"tv_monitor"`` ...): letters, digits, spaces, ``_`` and
        ``-``, at most 64 characters (it is written into the prompt outside JSON).
    current_viewpoint_id : int or None
        Viewpoint the agent is at (or nearest to), if any.
    position : (x, y, z)
        Agent position, metres, world frame.
    current_room_id : int or None
        Room the agent is in, if known.
    trajectory : tuple of (x, y, z)
        Past positions, oldest first; compacted on construction with
        :func:`compact_trajectory` (last :data:`TRAJECTORY_KEEP` positions at least
        :data:`TRAJECTORY_MIN_STEP_M` apart).
    steps_taken : int
        Actions taken so far.
    max_steps : int
        Step budget of the episode.
    """

    target: str
    current_viewpoint_id: int | None = None
    position: Vec3
    current_room_id: int | None = None
    trajectory: tuple[Vec3, ...] = ()
    steps_taken: int = Field(default=0, ge=0)
    max_steps: int = Field(default=500, ge=1)

    @field_validator("target")
    @classmethod
    def _check_target(cls, v: str) -> str:
        if not _TARGET.match(v):
            raise ValueError(
                "target must be 1-64 letters, digits, spaces, '_' or '-' starting with a "
                f"letter or digit; got {v[:40]!r}"
            )
        return v

    @field_validator("position")
    @classmethod
    def _check_position(cls, v: Vec3) -> Vec3:
        if not all(math.isfinite(c) for c in v):
            raise ValueError(f"position must be finite; got {v}")
        return v

    @field_validator("trajectory", mode="before")
    @classmethod
    def _compact(cls, v: object) -> object:
        if isinstance(v, Sequence) and not isinstance(v, str):
            return compact_trajectory(v)
        return v

    @model_validator(mode="after")
    def _check_steps(self) -> PromptContext:
        if self.steps_taken > self.max_steps:
            raise ValueError(
                f"steps_taken ({self.steps_taken}) must not exceed max_steps ({self.max_steps})"
            )
        return self
