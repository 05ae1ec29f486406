"""Type stub of ``strive.layers``: its public names, each an explicit re-export.

The package reads this file at import time (:func:`strive.core._lazy.attach_stub`) to
build its lazy ``__getattr__``, ``__dir__`` and ``__all__``: these imports are the one list
of the package's names."""

from strive.layers.cliques import clique_partition as clique_partition
from strive.layers.cliques import iterative_max_cliques as iterative_max_cliques
from strive.layers.cliques import max_clique as max_clique
from strive.layers.cliques import overlapping_maximal_cliques as overlapping_maximal_cliques
from strive.layers.objects import ObjectConfig as ObjectConfig
from strive.layers.objects import ObjectLayer as ObjectLayer
from strive.layers.objects import ObjectUpdate as ObjectUpdate
from strive.layers.objects import instance_points as instance_points
from strive.layers.objects import object_viewpoint_edges as object_viewpoint_edges
from strive.layers.objects import voxel_downsample as voxel_downsample
from strive.layers.rooms import RoomLayer as RoomLayer
from strive.layers.rooms import RoomParams as RoomParams
from strive.layers.rooms import RoomRegion as RoomRegion
from strive.layers.rooms import RoomSegmentation as RoomSegmentation
from strive.layers.rooms import classify_frontier as classify_frontier
from strive.layers.rooms import match_room_ids as match_room_ids
from strive.layers.rooms import segment_map_arrays as segment_map_arrays
from strive.layers.rooms import segment_occupancy as segment_occupancy
from strive.layers.rooms import segment_rooms as segment_rooms
from strive.layers.viewpoints import FrontierSegment as FrontierSegment
from strive.layers.viewpoints import ViewpointConfig as ViewpointConfig
from strive.layers.viewpoints import ViewpointLayer as ViewpointLayer
from strive.layers.viewpoints import ViewpointUpdate as ViewpointUpdate
from strive.layers.viewpoints import clique_viewpoint as clique_viewpoint
from strive.layers.viewpoints import controlled_region as controlled_region
from strive.layers.viewpoints import frontier_segments as frontier_segments
from strive.layers.viewpoints import frontier_visibility_graph as frontier_visibility_graph
from strive.layers.viewpoints import region_center as region_center
from strive.layers.viewpoints import viewpoint_edges as viewpoint_edges
