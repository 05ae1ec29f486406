"""An animated GIF of an episode: the map, rooms, viewpoints, objects and path as they grew.

Each :class:`ReplayFrame` is the map and scene graph of one moment (the latest refresh), the
path walked so far and a caption (the decision of the moment). Frames are drawn with the same
symbols and colours as :func:`~strive.viz.draw_scene_map` onto a fixed view, so the picture
does not jump as the map grows. Needs matplotlib and Pillow (the ``plot`` extra).
"""

from __future__ import annotations

import os
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.core.errors import InputError, MissingDependencyError
from strive.core.graph import SceneGraph
from strive.core.grid import GridSpec
from strive.viz.maps import _draw_map, _layers, _plt, _view_limits

__all__ = ["ReplayFrame", "write_replay_gif"]


@dataclass(frozen=True, eq=False)
class ReplayFrame:
    """One moment of an episode."""

    step: int
    """Actions taken so far."""
    spec: GridSpec
    """Grid of the arrays (the map's grid at that moment)."""
    free: NDArray[np.bool_]
    """Known free floor, shape ``spec.shape``."""
    obstacle: NDArray[np.bool_]
    """Known obstacles, shape ``spec.shape``."""
    frontier: NDArray[np.bool_] | None = None
    """Frontier cells, shape ``spec.shape`` (``None``: not drawn)."""
    room_labels: NDArray[np.integer[Any]] | None = None
    """Room label image on ``spec`` (0 = none, else the room id; ``None``: not drawn)."""
    graph: SceneGraph | None = None
    """Viewpoints, objects and rooms of that moment (``None``: not drawn)."""
    trajectory_xy: Sequence[tuple[float, float]] = ()
    """The path walked so far, ``(x, y)`` in metres."""
    caption: str = ""
    """Printed under the map (e.g. the decision of the moment)."""


def write_replay_gif(
    path: str | os.PathLike[str],
    frames: Sequence[ReplayFrame],
    *,
    goals_xy: Sequence[tuple[float, float]] = (),
    highlight_objects: Sequence[int] = (),
    title: str = "",
    frame_ms: int = 350,
    last_frame_ms: int = 3000,
    dpi: int = 72,
) -> Path:
    """Draw ``frames`` into an animated GIF at ``path`` (written atomically).

    Every frame shows its map, scene graph and path in one shared view (the extent of all
    frames' maps, paths and goals), so the picture does not jump as the map grows; the title
    and the frame's step stand above it and up to three lines of its caption below.

    Parameters
    ----------
    path : path
        Output GIF.
    frames : sequence of ReplayFrame
        In time order; at least one.
    goals_xy : sequence of (x, y)
        Goal positions, drawn in every frame.
    highlight_objects : sequence of int
        Object ids drawn as the target (in frames whose graph has them).
    title : str
        Printed above every frame, followed by the frame's step.
    frame_ms, last_frame_ms : int
        How long each frame, and the last one, is shown.
    dpi : int
        Resolution (the figure is 8 inches wide).

    Raises
    ------
    InputError
        No frames, or an array that does not match its grid.
    MissingDependencyError
        matplotlib or Pillow is missing.
    """
    if not frames:
        raise InputError("frames must hold at least one ReplayFrame; got none")
    plt = _plt()
    try:
        from PIL import Image
    except ImportError as exc:  # pragma: no cover - Pillow comes with matplotlib
        raise MissingDependencyError('replays need Pillow: pip install "strive[plot]"') from exc
    layers = [_layers(f.spec, f.free, f.obstacle, f.frontier, f.room_labels, None) for f in frames]
    xy = [(float(p[0]), float(p[1])) for f in frames for p in f.trajectory_xy]
    xy += [(float(g[0]), float(g[1])) for g in goals_xy]
    lims = [_view_limits(lay, xy) for lay in layers]
    limits = (
        min(v[0] for v in lims),
        max(v[1] for v in lims),
        min(v[2] for v in lims),
        max(v[3] for v in lims),
    )
    aspect = (limits[1] - limits[0]) / max(limits[3] - limits[2], 1e-6)
    width = 8.0
    map_w = width - 0.3
    map_h = min(map_w / aspect, 8.0)
    map_w = min(map_w, map_h * aspect)
    cap_h = 0.75
    height = map_h + cap_h + 0.35
    fig = plt.figure(figsize=(width, height), dpi=dpi)
    chars = int(width * 72 / (9 * 0.6))
    images = []
    try:
        for frame, lay in zip(frames, layers, strict=True):
            fig.clf()
            ax = fig.add_axes(
                ((width - map_w) / 2 / width, cap_h / height, map_w / width, map_h / height)
            )
            ax.set_axis_off()
            _draw_map(
                fig,
                ax,
                lay,
                graph=frame.graph,
                trajectory_xy=frame.trajectory_xy,
                goals_xy=goals_xy,
                highlight_objects=highlight_objects,
                limits=limits,
                label_objects=False,
            )
            head = f"{title} - step {frame.step}" if title else f"step {frame.step}"
            fig.text(0.5, 1 - 0.06 / height, head, ha="center", va="top", fontsize=10)
            caption = "\n".join(textwrap.wrap(frame.caption, width=chars)[:3])
            fig.text(0.02, (cap_h - 0.08) / height, caption, fontsize=9, va="top", ha="left")
            fig.canvas.draw()
            rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3]
            images.append(Image.fromarray(np.ascontiguousarray(rgb)).quantize(colors=96))
    finally:
        plt.close(fig)
    durations = [frame_ms] * (len(images) - 1) + [last_frame_ms]
    out = Path(path)
    tmp = out.with_name(f".{out.name}.tmp.gif")
    images[0].save(
        tmp, format="GIF", save_all=True, append_images=images[1:], duration=durations, loop=0
    )
    os.replace(tmp, out)
    return out
