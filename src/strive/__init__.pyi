"""Type stub of ``strive``: its public names, each an explicit re-export.

The package reads this file at import time (:func:`strive.core._lazy.attach_stub`) to
build its lazy ``__getattr__``, ``__dir__`` and ``__all__``: these imports are the one list
of the package's names."""

from strive.core import CameraIntrinsics as CameraIntrinsics
from strive.core import GridSpec as GridSpec
from strive.core import InputError as InputError
from strive.core import ObjectNode as ObjectNode
from strive.core import Observation as Observation
from strive.core import Pose3D as Pose3D
from strive.core import RoomNode as RoomNode
from strive.core import SceneGraph as SceneGraph
from strive.core import StriveError as StriveError
from strive.core import ViewpointNode as ViewpointNode

__version__: str
