"""The incremental 2.5-D map and frontiers."""

from strive.mapping.config import MapConfig
from strive.mapping.frontiers import FrontierCluster, frontier_clusters, frontier_mask
from strive.mapping.occupancy import MapUpdate, OccupancyMap

__all__ = [
    "FrontierCluster",
    "MapConfig",
    "MapUpdate",
    "OccupancyMap",
    "frontier_clusters",
    "frontier_mask",
]
