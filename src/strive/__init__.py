"""strive: structured multi-layer scene graphs for zero-shot object navigation.

``import strive`` is cheap: it loads the typed core only. Subpackages (``strive.mapping``,
``strive.layers``, ``strive.sim`` ...) load on first use.
"""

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
