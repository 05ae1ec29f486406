"""The shared pydantic base for strive's immutable value types."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

__all__ = ["FrozenModel"]


class FrozenModel(BaseModel):
    """Immutable, strict-keyed pydantic model; updates go through ``model_copy(update=...)``."""

    model_config = ConfigDict(frozen=True, extra="forbid", arbitrary_types_allowed=False)
