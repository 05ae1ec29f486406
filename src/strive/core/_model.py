"""The shared pydantic base for strive's immutable value types.

Constructing one with a bad value raises :class:`~strive.core.errors.ConfigurationError` (a
:class:`~strive.core.errors.StriveError` and a :class:`ValueError`) naming the class and the
field, never pydantic's own ``ValidationError``:

>>> from pydantic import Field
>>> class Cfg(FrozenModel):
...     resolution_m: float = Field(default=0.05, gt=0.0)
>>> Cfg(resolution_m=-1)
Traceback (most recent call last):
...
strive.core.errors.ConfigurationError: Cfg: resolution_m: Input should be greater than 0 (got -1)
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError
from pydantic._internal._model_construction import ModelMetaclass

from strive.core.errors import ConfigurationError

__all__ = [
    "FrozenModel",
    "NonNegFloat",
    "NonNegInt",
    "PosFloat",
    "PosInt",
    "UnitFloat",
    "describe_validation_error",
]

PosInt = Annotated[int, Field(ge=1)]
"""A field constraint: an integer ``>= 1``."""
NonNegInt = Annotated[int, Field(ge=0)]
"""A field constraint: an integer ``>= 0``."""
PosFloat = Annotated[float, Field(gt=0.0)]
"""A field constraint: a float ``> 0``."""
NonNegFloat = Annotated[float, Field(ge=0.0)]
"""A field constraint: a float ``>= 0``."""
UnitFloat = Annotated[float, Field(ge=0.0, le=1.0)]
"""A field constraint: a float in ``[0, 1]``."""


def describe_validation_error(owner: str, exc: ValidationError) -> str:
    """One line per failing field: ``owner: field.path: message (got value)``."""
    parts = []
    for err in exc.errors():
        where = ".".join(str(p) for p in err["loc"]) or "value"
        got = err.get("input")
        shown = "" if isinstance(got, dict) or err["type"] == "missing" else f" (got {got!r})"
        msg = str(err["msg"]).removeprefix("Value error, ")
        parts.append(f"{where}: {msg}{shown}")
    return f"{owner}: " + "; ".join(parts)


class _ConfigErrorMeta(ModelMetaclass):
    """Turns pydantic's ``ValidationError`` from ``Cls(...)`` into a ``ConfigurationError``.

    A metaclass ``__call__`` (not an ``__init__`` override) so that ``model_validate`` and
    nested validation keep pydantic's fast path and its own errors.
    """

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        try:
            return super().__call__(*args, **kwargs)
        except ValidationError as exc:
            raise ConfigurationError(describe_validation_error(cls.__name__, exc)) from exc


class FrozenModel(BaseModel, metaclass=_ConfigErrorMeta):
    """Immutable, strict-keyed pydantic model; updates go through ``model_copy(update=...)``."""

    model_config = ConfigDict(frozen=True, extra="forbid", arbitrary_types_allowed=False)
