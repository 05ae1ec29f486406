"""Scene-graph layers: viewpoints, objects and rooms, each usable on its own.

* :mod:`strive.layers.viewpoints` — frontier segments, mutual-visibility graph, iterative
  maximum-clique removal, region centres, straight-line traversability edges (Alg. 1).
* :mod:`strive.layers.objects` — instances back-projected from masks, merged across frames,
  linked to viewpoints.
* :mod:`strive.layers.rooms` — wall extraction, background dilation and watershed; stable room
  ids; true vs inner frontiers. Works on robot occupancy maps too.
"""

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
