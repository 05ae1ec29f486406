"""File input and output of maps: ROS map_server YAML, PNG/PGM occupancy images, label PNGs."""

from strive.io.occupancy import (
    DEFAULT_RESOLUTION_M,
    IMAGE_FREE_MIN,
    MapYaml,
    OccupancyGrid,
    classify_pixels,
    load_occupancy_map,
    parse_map_yaml,
    render_overlay,
    save_label_png,
    save_overlay_png,
)

__all__ = [
    "DEFAULT_RESOLUTION_M",
    "IMAGE_FREE_MIN",
    "MapYaml",
    "OccupancyGrid",
    "classify_pixels",
    "load_occupancy_map",
    "parse_map_yaml",
    "render_overlay",
    "save_label_png",
    "save_overlay_png",
]
