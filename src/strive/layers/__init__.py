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

from typing import TYPE_CHECKING

from strive.core._lazy import lazy_exports

if TYPE_CHECKING:
    from strive.layers.cliques import (
        clique_partition,
        iterative_max_cliques,
        max_clique,
        overlapping_maximal_cliques,
    )
    from strive.layers.objects import (
        ObjectConfig,
        ObjectLayer,
        ObjectUpdate,
        instance_points,
        object_viewpoint_edges,
        voxel_downsample,
    )
    from strive.layers.rooms import (
        RoomLayer,
        RoomParams,
        RoomRegion,
        RoomSegmentation,
        classify_frontier,
        match_room_ids,
        segment_map_arrays,
        segment_occupancy,
        segment_rooms,
    )
    from strive.layers.viewpoints import (
        FrontierSegment,
        ViewpointConfig,
        ViewpointLayer,
        ViewpointUpdate,
        clique_viewpoint,
        controlled_region,
        frontier_segments,
        frontier_visibility_graph,
        region_center,
        viewpoint_edges,
    )

#: Public name -> the module that defines it, imported on first access.
_EXPORTS: dict[str, str] = {
    "clique_partition": "strive.layers.cliques",
    "iterative_max_cliques": "strive.layers.cliques",
    "max_clique": "strive.layers.cliques",
    "overlapping_maximal_cliques": "strive.layers.cliques",
    "ObjectConfig": "strive.layers.objects",
    "ObjectLayer": "strive.layers.objects",
    "ObjectUpdate": "strive.layers.objects",
    "instance_points": "strive.layers.objects",
    "object_viewpoint_edges": "strive.layers.objects",
    "voxel_downsample": "strive.layers.objects",
    "RoomLayer": "strive.layers.rooms",
    "RoomParams": "strive.layers.rooms",
    "RoomRegion": "strive.layers.rooms",
    "RoomSegmentation": "strive.layers.rooms",
    "classify_frontier": "strive.layers.rooms",
    "match_room_ids": "strive.layers.rooms",
    "segment_map_arrays": "strive.layers.rooms",
    "segment_occupancy": "strive.layers.rooms",
    "segment_rooms": "strive.layers.rooms",
    "FrontierSegment": "strive.layers.viewpoints",
    "ViewpointConfig": "strive.layers.viewpoints",
    "ViewpointLayer": "strive.layers.viewpoints",
    "ViewpointUpdate": "strive.layers.viewpoints",
    "clique_viewpoint": "strive.layers.viewpoints",
    "controlled_region": "strive.layers.viewpoints",
    "frontier_segments": "strive.layers.viewpoints",
    "frontier_visibility_graph": "strive.layers.viewpoints",
    "region_center": "strive.layers.viewpoints",
    "viewpoint_edges": "strive.layers.viewpoints",
}

__all__ = [
    "FrontierSegment",
    "ObjectConfig",
    "ObjectLayer",
    "ObjectUpdate",
    "RoomLayer",
    "RoomParams",
    "RoomRegion",
    "RoomSegmentation",
    "ViewpointConfig",
    "ViewpointLayer",
    "ViewpointUpdate",
    "classify_frontier",
    "clique_partition",
    "clique_viewpoint",
    "controlled_region",
    "frontier_segments",
    "frontier_visibility_graph",
    "instance_points",
    "iterative_max_cliques",
    "match_room_ids",
    "max_clique",
    "object_viewpoint_edges",
    "overlapping_maximal_cliques",
    "region_center",
    "segment_map_arrays",
    "segment_occupancy",
    "segment_rooms",
    "viewpoint_edges",
    "voxel_downsample",
]


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
