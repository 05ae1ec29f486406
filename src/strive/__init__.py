"""strive: structured multi-layer scene graphs for zero-shot object navigation.

``import strive`` is cheap: it imports no submodule. The names below come from the typed core
(:mod:`strive.core`) and load on first use (PEP 562 ``__getattr__``), as do the subpackages
(``strive.mapping``, ``strive.layers``, ``strive.sim`` ...).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from strive.core._lazy import lazy_exports

if TYPE_CHECKING:
    from strive.core import (
        CameraIntrinsics,
        GridSpec,
        InputError,
        ObjectNode,
        Observation,
        Pose3D,
        RoomNode,
        SceneGraph,
        StriveError,
        ViewpointNode,
    )

__version__ = "0.1.0"

#: Public name -> the module that defines it, imported on first access.
_EXPORTS: dict[str, str] = {
    "CameraIntrinsics": "strive.core",
    "GridSpec": "strive.core",
    "InputError": "strive.core",
    "ObjectNode": "strive.core",
    "Observation": "strive.core",
    "Pose3D": "strive.core",
    "RoomNode": "strive.core",
    "SceneGraph": "strive.core",
    "StriveError": "strive.core",
    "ViewpointNode": "strive.core",
}

__all__ = [
    "CameraIntrinsics",
    "GridSpec",
    "InputError",
    "ObjectNode",
    "Observation",
    "Pose3D",
    "RoomNode",
    "SceneGraph",
    "StriveError",
    "ViewpointNode",
    "__version__",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
