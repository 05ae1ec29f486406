"""strive: structured multi-layer scene graphs for zero-shot object navigation.

``import strive`` is cheap: it imports no submodule. Its names (listed in ``__init__.pyi``) come from the typed core
(:mod:`strive.core`) and load on first use (PEP 562 ``__getattr__``), as do the subpackages
(``strive.mapping``, ``strive.layers``, ``strive.sim`` ...).
"""

from __future__ import annotations

from strive.core._lazy import attach_stub

__version__ = "0.1.0"

# The public names are the imports of __init__.pyi (read by type checkers and by attach_stub).
__getattr__, __dir__, __all__ = attach_stub(__name__, __file__, globals())
