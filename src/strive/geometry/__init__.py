"""Pure geometry over arrays: grids, camera models, line of sight, polygons."""

from strive.geometry.angles import wrap_angle
from strive.geometry.camera import (
    DEPTH_MAX_M,
    DEPTH_MIN_M,
    camera_rays,
    depth_to_points,
    intrinsics_matrix,
    normalised_coords,
    pixel_rays,
    pixels_to_points,
    project_camera_points,
    project_points,
    split_heading,
    valid_depth_mask,
    visible_box,
)
from strive.geometry.grid import cell_to_world, cells_in_bounds, resample_to_grid, world_to_cell
from strive.geometry.polygons import mask_to_polygons, polygon_to_mask
from strive.geometry.raycast import cast_rays, line_cells, line_of_sight, lines_of_sight

__all__ = [
    "DEPTH_MAX_M",
    "DEPTH_MIN_M",
    "camera_rays",
    "cast_rays",
    "cell_to_world",
    "cells_in_bounds",
    "depth_to_points",
    "intrinsics_matrix",
    "line_cells",
    "line_of_sight",
    "lines_of_sight",
    "mask_to_polygons",
    "normalised_coords",
    "pixel_rays",
    "pixels_to_points",
    "polygon_to_mask",
    "project_camera_points",
    "project_points",
    "resample_to_grid",
    "split_heading",
    "valid_depth_mask",
    "visible_box",
    "world_to_cell",
    "wrap_angle",
]
