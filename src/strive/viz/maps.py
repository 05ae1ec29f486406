"""Top-view pictures of a map with rooms, viewpoints, objects, frontiers and a trajectory."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.core.errors import MissingDependencyError
from strive.core.graph import SceneGraph
from strive.core.grid import GridSpec

__all__ = ["draw_scene_map"]


def _plt() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise MissingDependencyError(
            'pictures need matplotlib: pip install "strive[plot]"'
        ) from exc
    return plt


def draw_scene_map(
    path: str | os.PathLike[str],
    *,
    spec: GridSpec,
    free: NDArray[np.bool_],
    obstacle: NDArray[np.bool_],
    graph: SceneGraph | None = None,
    room_labels: NDArray[np.integer[Any]] | None = None,
    frontier: NDArray[np.bool_] | None = None,
    trajectory_xy: Sequence[tuple[float, float]] = (),
    goals_xy: Sequence[tuple[float, float]] = (),
    highlight_objects: Sequence[int] = (),
    notes: Sequence[str] = (),
    title: str = "",
    dpi: int = 110,
) -> Path:
    """Draw the map and scene graph into a PNG at ``path`` (written atomically).

    Parameters
    ----------
    path : path
        Output PNG.
    spec : GridSpec
        Grid of the arrays.
    free, obstacle : ndarray of bool, shape spec.shape
        Known free floor and obstacle cells.
    graph : SceneGraph, optional
        Viewpoints (filled when visited), viewpoint edges, objects (labelled) and room ids.
    room_labels : ndarray of int, optional
        Room label image (0 = none), tinted per room.
    frontier : ndarray of bool, optional
        Frontier cells.
    trajectory_xy : sequence of (x, y)
        The path the agent took, metres.
    goals_xy : sequence of (x, y)
        Goal positions (e.g. target instances).
    highlight_objects : sequence of int
        Object ids drawn larger (e.g. the target the agent stopped at).
    notes : sequence of str
        Lines printed under the picture (e.g. the VLM's room choices).
    title : str
        Figure title.
    """
    plt = _plt()
    x0, y0, x1, y1 = spec.extent_xy
    img = np.full((*spec.shape, 3), 0.55)
    img[free] = (0.97, 0.97, 0.97)
    if room_labels is not None:
        cmap = plt.get_cmap("Pastel1")
        labs = np.unique(room_labels[room_labels > 0])
        for lab in labs:
            colour = np.asarray(cmap(int(lab) % 9)[:3])
            m = (room_labels == lab) & free
            img[m] = 0.8 * colour + 0.2
    img[obstacle] = (0.15, 0.15, 0.18)
    if frontier is not None:
        img[frontier] = (0.9, 0.1, 0.1)
    h_in = 6.5
    known_cells = free | obstacle
    if known_cells.any():
        kr = np.flatnonzero(known_cells.any(axis=1))
        kc = np.flatnonzero(known_cells.any(axis=0))
        aspect = (kc[-1] - kc[0] + 40) / max(kr[-1] - kr[0] + 40, 1)
    else:
        aspect = (x1 - x0) / max(y1 - y0, 1e-6)
    fig, ax = plt.subplots(
        figsize=(min(max(h_in * aspect, 4.0), 14.0), h_in + 0.25 * len(notes)), dpi=dpi
    )
    ax.imshow(img, origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
    if graph is not None:
        pos = {v.id: v.position for v in graph.viewpoints}
        for e in graph.viewpoint_edges:
            a, b = pos[e.a], pos[e.b]
            ax.plot([a[0], b[0]], [a[1], b[1]], color="#2a7", lw=0.8, alpha=0.7)
        for v in graph.viewpoints:
            ax.plot(
                v.position[0],
                v.position[1],
                "o",
                ms=6,
                mfc="#2a7" if v.visited else "white",
                mec="#2a7" if not v.has_frontier else "#e80",
                mew=1.5,
            )
        for o in graph.objects:
            big = o.id in highlight_objects
            ax.plot(
                o.position[0],
                o.position[1],
                "s",
                ms=8 if big else 3.5,
                color="#c22" if big else "#36c",
            )
            if big or o.confidence > 0.5:
                ax.annotate(
                    o.label,
                    (o.position[0], o.position[1]),
                    fontsize=5.5,
                    color="#124",
                    xytext=(2, 2),
                    textcoords="offset points",
                )
        if room_labels is not None:
            for r in graph.rooms:
                ax.text(
                    r.centroid[0],
                    r.centroid[1],
                    f"room {r.id}",
                    fontsize=8,
                    ha="center",
                    color="#333",
                    weight="bold" if not r.explored else "normal",
                )
    if trajectory_xy:
        t = np.asarray(trajectory_xy)
        ax.plot(t[:, 0], t[:, 1], "-", color="#d1a", lw=1.4)
        ax.plot(t[0, 0], t[0, 1], "^", color="#d1a", ms=9)
        ax.plot(t[-1, 0], t[-1, 1], "*", color="#d1a", ms=12)
    for g in goals_xy:
        ax.plot(g[0], g[1], "*", color="#fc0", mec="k", ms=12)
    known = free | obstacle
    if known.any():
        rows = np.flatnonzero(known.any(axis=1))
        cols = np.flatnonzero(known.any(axis=0))
        res = spec.resolution_m
        pad = 1.0
        ax.set_xlim(x0 + cols[0] * res - pad, x0 + (cols[-1] + 1) * res + pad)
        ax.set_ylim(y0 + rows[0] * res - pad, y0 + (rows[-1] + 1) * res + pad)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    if notes:
        fig.text(0.01, 0.01, "\n".join(notes), fontsize=7, family="monospace", va="bottom")
    fig.tight_layout(rect=(0, 0.03 * len(notes) / 2, 1, 1))
    out = Path(path)
    tmp = out.with_name(f".{out.name}.tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, out)
    return out
