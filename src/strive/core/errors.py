"""The one exception family of strive.

Every error the library raises on purpose derives from :class:`StriveError`. Input errors also
derive from the matching builtin, so ``except ValueError`` keeps working for callers who do not
know strive.

>>> issubclass(InputError, ValueError) and issubclass(InputError, StriveError)
True
"""

from __future__ import annotations

__all__ = [
    "ConfigurationError",
    "FileFormatError",
    "HouseFormatError",
    "InputError",
    "InputTypeError",
    "MissingDependencyError",
    "NoPathError",
    "PlanningError",
    "ProtocolConformanceError",
    "StriveError",
    "VLMError",
    "VLMResponseError",
    "VLMTimeoutError",
]


class StriveError(Exception):
    """Base class of every error strive raises on purpose."""


class InputError(StriveError, ValueError):
    """A value handed to strive is wrong; the message names the parameter, expected, received."""


class InputTypeError(StriveError, TypeError):
    """A value handed to strive has the wrong type."""


class FileFormatError(InputError):
    """A file is missing, malformed or of an unsupported version; the message names the file."""


class HouseFormatError(FileFormatError):
    """A house description (ProcTHOR JSON) is malformed; the message names house and field."""


class ConfigurationError(InputError):
    """A combination of options cannot work together."""


class ProtocolConformanceError(StriveError, TypeError):
    """A collaborator (detector, VLM, robot) lacks a member its protocol requires."""


class MissingDependencyError(StriveError, ImportError):
    """An optional dependency is not installed; the message names the extra to install."""


class PlanningError(StriveError, RuntimeError):
    """The planner could not do what was asked."""


class NoPathError(PlanningError):
    """No path exists between the requested cells on the given grid."""


class VLMError(StriveError, RuntimeError):
    """A VLM request failed after all retries."""


class VLMTimeoutError(VLMError, TimeoutError):
    """A VLM request timed out."""


class VLMResponseError(VLMError):
    """A VLM reply could not be parsed or repaired."""
