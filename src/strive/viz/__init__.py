"""Pictures of maps and scene graphs (needs the ``plot`` extra: matplotlib)."""

from strive.viz.maps import draw_scene_map

__all__ = ["draw_scene_map"]
