"""Scene-graph layers: viewpoints, objects and rooms, each usable on its own.

* :mod:`strive.layers.viewpoints` — frontier segments, mutual-visibility graph, iterative
  maximum-clique removal, region centres, straight-line traversability edges (Alg. 1).
* :mod:`strive.layers.objects` — instances back-projected from masks, merged across frames,
  linked to viewpoints.
* :mod:`strive.layers.rooms` — wall extraction, background dilation and watershed; stable room
  ids; true vs inner frontiers. Works on robot occupancy maps too.

Every public name loads its layer module on first use (PEP 562 ``__getattr__``): using the
room layer does not import the object and viewpoint layers.
"""

from __future__ import annotations

from strive.core._lazy import attach_stub

# The public names are the imports of __init__.pyi (read by type checkers and by attach_stub).
__getattr__, __dir__, __all__ = attach_stub(__name__, __file__, globals())
