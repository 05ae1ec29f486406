"""Type stub of ``strive.core``: its public names, each an explicit re-export.

The package reads this file at import time (:func:`strive.core._lazy.attach_stub`) to
build its lazy ``__getattr__``, ``__dir__`` and ``__all__``: these imports are the one list
of the package's names."""

from strive.core.camera import DEFAULT_HFOV_RAD as DEFAULT_HFOV_RAD
from strive.core.camera import CameraIntrinsics as CameraIntrinsics
from strive.core.checks import check_array as check_array
from strive.core.checks import check_finite_float as check_finite_float
from strive.core.checks import check_in_range as check_in_range
from strive.core.checks import check_instance as check_instance
from strive.core.checks import check_int as check_int
from strive.core.checks import check_option as check_option
from strive.core.checks import check_positive as check_positive
from strive.core.checks import check_protocol as check_protocol
from strive.core.errors import ConfigurationError as ConfigurationError
from strive.core.errors import FileFormatError as FileFormatError
from strive.core.errors import HouseFormatError as HouseFormatError
from strive.core.errors import InputError as InputError
from strive.core.errors import InputTypeError as InputTypeError
from strive.core.errors import MissingDependencyError as MissingDependencyError
from strive.core.errors import NoPathError as NoPathError
from strive.core.errors import PlanningError as PlanningError
from strive.core.errors import ProtocolConformanceError as ProtocolConformanceError
from strive.core.errors import StriveError as StriveError
from strive.core.errors import VLMError as VLMError
from strive.core.errors import VLMResponseError as VLMResponseError
from strive.core.errors import VLMTimeoutError as VLMTimeoutError
from strive.core.graph import SCENE_GRAPH_VERSION as SCENE_GRAPH_VERSION
from strive.core.graph import SceneGraph as SceneGraph
from strive.core.graph import atomic_write_text as atomic_write_text
from strive.core.grid import GridSpec as GridSpec
from strive.core.nodes import ObjectNode as ObjectNode
from strive.core.nodes import ObjectViewpointEdge as ObjectViewpointEdge
from strive.core.nodes import RoomNode as RoomNode
from strive.core.nodes import RoomViewpointEdge as RoomViewpointEdge
from strive.core.nodes import ViewpointEdge as ViewpointEdge
from strive.core.nodes import ViewpointNode as ViewpointNode
from strive.core.observation import Observation as Observation
from strive.core.pose import OPTICAL2BODY as OPTICAL2BODY
from strive.core.pose import Pose3D as Pose3D
