"""Typed core of strive: value types, the scene graph, errors and validation helpers.

Every public name loads its module on first use (PEP 562 ``__getattr__``), so a caller
that needs one type (``strive.core.grid.GridSpec``, ``strive.core.errors``) does not build the
pydantic models of the others.
"""

from __future__ import annotations

from strive.core._lazy import attach_stub

# The public names are the imports of __init__.pyi (read by type checkers and by attach_stub).
__getattr__, __dir__, __all__ = attach_stub(__name__, __file__, globals())
