"""Typed core of strive: value types, the scene graph, errors and validation helpers.

Every public name loads its module on first use (PEP 562 ``__getattr__``), so a caller
that needs one type (``strive.core.grid.GridSpec``, ``strive.core.errors``) does not build the
pydantic models of the others.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from strive.core._lazy import lazy_exports

if TYPE_CHECKING:
    from strive.core.camera import DEFAULT_HFOV_RAD, CameraIntrinsics
    from strive.core.checks import (
        check_array,
        check_finite_float,
        check_in_range,
        check_instance,
        check_int,
        check_option,
        check_positive,
        check_protocol,
    )
    from strive.core.errors import (
        ConfigurationError,
        FileFormatError,
        HouseFormatError,
        InputError,
        InputTypeError,
        MissingDependencyError,
        NoPathError,
        PlanningError,
        ProtocolConformanceError,
        StriveError,
        VLMError,
        VLMResponseError,
        VLMTimeoutError,
    )
    from strive.core.graph import SCENE_GRAPH_VERSION, SceneGraph, atomic_write_text
    from strive.core.grid import GridSpec
    from strive.core.nodes import (
        ObjectNode,
        ObjectViewpointEdge,
        RoomNode,
        RoomViewpointEdge,
        ViewpointEdge,
        ViewpointNode,
    )
    from strive.core.observation import Observation
    from strive.core.pose import OPTICAL2BODY, Pose3D

#: Public name -> the module that defines it, imported on first access.
_EXPORTS: dict[str, str] = {
    "DEFAULT_HFOV_RAD": "strive.core.camera",
    "CameraIntrinsics": "strive.core.camera",
    "check_array": "strive.core.checks",
    "check_finite_float": "strive.core.checks",
    "check_in_range": "strive.core.checks",
    "check_instance": "strive.core.checks",
    "check_int": "strive.core.checks",
    "check_option": "strive.core.checks",
    "check_positive": "strive.core.checks",
    "check_protocol": "strive.core.checks",
    "ConfigurationError": "strive.core.errors",
    "FileFormatError": "strive.core.errors",
    "HouseFormatError": "strive.core.errors",
    "InputError": "strive.core.errors",
    "InputTypeError": "strive.core.errors",
    "MissingDependencyError": "strive.core.errors",
    "NoPathError": "strive.core.errors",
    "PlanningError": "strive.core.errors",
    "ProtocolConformanceError": "strive.core.errors",
    "StriveError": "strive.core.errors",
    "VLMError": "strive.core.errors",
    "VLMResponseError": "strive.core.errors",
    "VLMTimeoutError": "strive.core.errors",
    "SCENE_GRAPH_VERSION": "strive.core.graph",
    "SceneGraph": "strive.core.graph",
    "atomic_write_text": "strive.core.graph",
    "GridSpec": "strive.core.grid",
    "ObjectNode": "strive.core.nodes",
    "ObjectViewpointEdge": "strive.core.nodes",
    "RoomNode": "strive.core.nodes",
    "RoomViewpointEdge": "strive.core.nodes",
    "ViewpointEdge": "strive.core.nodes",
    "ViewpointNode": "strive.core.nodes",
    "Observation": "strive.core.observation",
    "OPTICAL2BODY": "strive.core.pose",
    "Pose3D": "strive.core.pose",
}

__all__ = [
    "DEFAULT_HFOV_RAD",
    "OPTICAL2BODY",
    "SCENE_GRAPH_VERSION",
    "CameraIntrinsics",
    "ConfigurationError",
    "FileFormatError",
    "GridSpec",
    "HouseFormatError",
    "InputError",
    "InputTypeError",
    "MissingDependencyError",
    "NoPathError",
    "ObjectNode",
    "ObjectViewpointEdge",
    "Observation",
    "PlanningError",
    "Pose3D",
    "ProtocolConformanceError",
    "RoomNode",
    "RoomViewpointEdge",
    "SceneGraph",
    "StriveError",
    "VLMError",
    "VLMResponseError",
    "VLMTimeoutError",
    "ViewpointEdge",
    "ViewpointNode",
    "atomic_write_text",
    "check_array",
    "check_finite_float",
    "check_in_range",
    "check_instance",
    "check_int",
    "check_option",
    "check_positive",
    "check_protocol",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
