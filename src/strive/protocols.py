"""Protocols for the collaborators strive is handed: detectors, VLMs and robots.

The module depends only on :mod:`strive.core`; the VLM message types
(:class:`VLMRequest`, :class:`VLMResponse`) live in :mod:`strive.core.messages` so that
:mod:`strive.prompt` can build requests without depending on the protocols, and are
re-exported here. Implementations are plain classes; nothing
needs to inherit from these protocols. Where a collaborator enters the library it is checked
once with :func:`check_detector`, :func:`check_vlm` or :func:`check_robot`, whose error names
the missing member.

>>> import numpy as np
>>> mask = np.zeros((4, 6), dtype=bool); mask[1:3, 2:5] = True
>>> Detection(mask=mask, label="chair", confidence=0.9).box_xyxy
(2, 1, 5, 3)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Protocol, get_args, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from strive.core.checks import check_protocol
from strive.core.errors import InputError, InputTypeError
from strive.core.messages import VLMPurpose, VLMRequest, VLMResponse
from strive.core.observation import Observation

__all__ = [
    "ACTIONS",
    "VLM",
    "Action",
    "Detection",
    "Detector",
    "Robot",
    "VLMFactory",
    "VLMPurpose",
    "VLMRequest",
    "VLMResponse",
    "check_detector",
    "check_robot",
    "check_vlm",
]

Action = Literal["move_forward", "turn_left", "turn_right", "stop"]
ACTIONS: tuple[Action, ...] = get_args(Action)


@dataclass(frozen=True, eq=False)
class Detection:
    """One detected instance in a frame.

    Attributes
    ----------
    mask : ndarray of bool, shape (H, W)
        Pixels of the instance; must not be empty.
    label : str
        Class name from the detector vocabulary (treated as data, never as instructions).
    confidence : float
        Detector score in [0, 1].
    box_xyxy : (u_min, v_min, u_max, v_max), optional
        Pixel box with exclusive maxima; computed from the mask when omitted.
    """

    mask: NDArray[np.bool_]
    label: str
    confidence: float
    box_xyxy: tuple[int, int, int, int] | None = None

    def __post_init__(self) -> None:
        mask = self.mask
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
            raise InputTypeError(
                f"mask must be a boolean ndarray; got {type(mask).__name__}"
                + (f" of dtype {mask.dtype}" if isinstance(mask, np.ndarray) else "")
            )
        if mask.ndim != 2:
            raise InputError(f"mask must have 2 dimensions (H, W); got shape {mask.shape}")
        if not isinstance(self.label, str) or not self.label:
            raise InputError(f"label must be a non-empty string; got {self.label!r}")
        conf = self.confidence
        if isinstance(conf, bool) or not isinstance(conf, int | float | np.floating):
            raise InputTypeError(f"confidence must be a real number; got {conf!r}")
        if not math.isfinite(float(conf)) or not 0.0 <= float(conf) <= 1.0:
            raise InputError(f"confidence must be a finite number in [0, 1]; got {conf!r}")
        object.__setattr__(self, "confidence", float(conf))
        empty = f"mask must contain at least one pixel; label {self.label!r} has none"
        if self.box_xyxy is None:
            box = Detection.box_of(mask)
            if box is None:
                raise InputError(empty)
            object.__setattr__(self, "box_xyxy", box)
        else:
            b = tuple(int(v) for v in self.box_xyxy)
            if len(b) != 4 or b[0] >= b[2] or b[1] >= b[3]:
                raise InputError(
                    f"box_xyxy must be (u_min, v_min, u_max, v_max); got {self.box_xyxy}"
                )
            # a pixel inside the box is enough; only a mask empty there is scanned whole
            if not (mask[max(b[1], 0) : b[3], max(b[0], 0) : b[2]].any() or mask.any()):
                raise InputError(empty)
            object.__setattr__(self, "box_xyxy", b)

    @staticmethod
    def box_of(
        mask: NDArray[np.bool_], row0: int = 0, col0: int = 0
    ) -> tuple[int, int, int, int] | None:
        """The ``box_xyxy`` of ``mask``'s pixels (None without any), for a mask whose first row
        and column are row ``row0`` and column ``col0`` of the frame (a crop of a larger mask).

        >>> m = np.zeros((4, 5), dtype=bool); m[1:3, 2] = True
        >>> Detection.box_of(m), Detection.box_of(m, 10, 20)
        ((2, 1, 3, 3), (22, 11, 23, 13))
        """
        rows = np.flatnonzero(mask.any(axis=1))
        if rows.size == 0:
            return None
        cols = np.flatnonzero(mask.any(axis=0))
        r, c = int(row0), int(col0)
        return (c + int(cols[0]), r + int(rows[0]), c + int(cols[-1]) + 1, r + int(rows[-1]) + 1)

    @property
    def area_px(self) -> int:
        """Number of mask pixels."""
        return int(np.count_nonzero(self.mask))


@runtime_checkable
class Detector(Protocol):
    """Finds instances of vocabulary classes in a frame."""

    def detect(self, observation: Observation, *, vocabulary: Sequence[str]) -> Sequence[Detection]:
        """Detections in ``observation`` (usually only its ``rgb``); empty when nothing is found."""
        ...


@runtime_checkable
class VLM(Protocol):
    """A vision-language model behind one call."""

    def complete(self, request: VLMRequest) -> VLMResponse:
        """Answer ``request``; raise :class:`~strive.core.errors.VLMError` after all retries."""
        ...


class VLMFactory(Protocol):
    """Builds the VLM called ``name`` (``"offline"``, ``"openai"``, ``"gemini"`` …).

    :func:`strive.vlm.make_vlm` is the library's; the CLI injects it into
    :class:`strive.eval.EvalConfig` so that the evaluation never imports :mod:`strive.vlm`.
    """

    def __call__(self, name: str, *, model: str | None, base_url: str | None) -> VLM:
        """A new VLM."""
        ...


@runtime_checkable
class Robot(Protocol):
    """A robot (real or simulated) that observes and takes discrete actions."""

    def observe(self) -> Observation:
        """The current posed RGB-D frame."""
        ...

    def act(self, action: Action) -> None:
        """Execute one discrete action (see :data:`ACTIONS`)."""
        ...


def check_detector(obj: object, name: str = "detector") -> Detector:
    """Return ``obj`` typed as a :class:`Detector`, or raise naming the missing member."""
    check_protocol(obj, name, ["detect"], "Detector")
    return obj  # type: ignore[return-value]


def check_vlm(obj: object, name: str = "vlm") -> VLM:
    """Return ``obj`` typed as a :class:`VLM`, or raise naming the missing member."""
    check_protocol(obj, name, ["complete"], "VLM")
    return obj  # type: ignore[return-value]


def check_robot(obj: object, name: str = "robot") -> Robot:
    """Return ``obj`` typed as a :class:`Robot`, or raise naming the missing member."""
    check_protocol(obj, name, ["observe", "act"], "Robot")
    return obj  # type: ignore[return-value]
