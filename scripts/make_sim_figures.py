"""Make the simulator pictures of docs/simulator.md.

Writes ``docs/images/sim-topview.png`` (a procedural 6-room house: rooms, walls with doors and
windows, objects, one episode's start and goal region), ``docs/images/sim-rgbd.png`` (an RGB,
depth and instance-id triple rendered from that start) and, when the shared ProcTHOR data is
present, ``docs/images/sim-procthor-topview.png``. Needs matplotlib (the ``plot`` extra).

    .venv/bin/python scripts/make_sim_figures.py [--out docs/images] [--seed 7]
"""

from __future__ import annotations

import argparse
import logging
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from strive.sim.episodes import Episode, GoalOracle, generate_episodes
from strive.sim.house import House
from strive.sim.procedural import generate_house
from strive.sim.render import label_color
from strive.sim.robot import SimRobot
from strive.sim.world import GroundTruthMap, ground_truth_map

__all__ = ["draw_topview", "main"]

logger = logging.getLogger("make_sim_figures")

ROOM_COLORS = {
    "Kitchen": "#f3e7c4",
    "LivingRoom": "#f0d9c8",
    "Bedroom": "#d5e2f0",
    "Bathroom": "#d8efe9",
}


def draw_topview(ax: Any, house: House, gt: GroundTruthMap, episode: Episode | None) -> None:
    """Draw rooms, walls (doors white, windows blue), objects and an episode on ``ax``."""
    from matplotlib.patches import Polygon as MplPolygon

    for room in house.rooms:
        ax.add_patch(
            MplPolygon(
                room.polygon, closed=True, fc=ROOM_COLORS.get(room.room_type, "#eee"), ec="none"
            )
        )
        cx, cy = room.centroid_xy
        ax.text(
            cx,
            cy,
            f"{room.room_type}\n#{room.id}",
            ha="center",
            va="center",
            fontsize=7,
            color="#555",
        )
    if episode is not None:
        oracle = GoalOracle(house, gt, category=episode.object_category)
        x0, y0, x1, y1 = gt.spec.extent_xy
        region = np.ma.masked_where(~oracle.region, oracle.region.astype(float))
        ax.imshow(
            region, origin="lower", extent=(x0, x1, y0, y1), cmap="autumn", alpha=0.35, zorder=1
        )
    for w in house.walls:
        sx, sy = w.start_xy
        ln = w.length_m
        ux, uy = (w.end_xy[0] - sx) / ln, (w.end_xy[1] - sy) / ln
        ax.plot([sx, w.end_xy[0]], [sy, w.end_xy[1]], color="#333", lw=1.6, zorder=3)
        for h in w.holes:
            color = "white" if h.kind == "door" else "#4a90d9"
            ax.plot(
                [sx + ux * h.start_m, sx + ux * h.end_m],
                [sy + uy * h.start_m, sy + uy * h.end_m],
                color=color,
                lw=2.6,
                zorder=4,
            )
    for o in sorted(house.objects, key=lambda o: o.z_range_m[0]):
        fp = o.footprint()
        rgb = np.asarray(label_color(o.label)) / 255.0
        ax.add_patch(MplPolygon(fp, closed=True, fc=rgb, ec="k", lw=0.3, alpha=0.9, zorder=5))
        if o.parent_id is None and o.size[0] * o.size[1] > 0.3:
            ax.text(*o.center[:2], o.label, fontsize=5, ha="center", va="center", zorder=6)
    if episode is not None:
        x, y, yaw = episode.start_xy_yaw
        ax.plot(x, y, "o", color="#d62728", ms=7, zorder=7)
        ax.arrow(
            x, y, 0.6 * math.cos(yaw), 0.6 * math.sin(yaw), width=0.05, color="#d62728", zorder=7
        )
        ax.set_title(
            f"{house.house_id}: find the {episode.object_category} "
            f"(geodesic {episode.info['geodesic_distance']:.1f} m; goal region shaded)",
            fontsize=8,
        )
    ax.set_aspect("equal")
    bx0, by0, bx1, by1 = house.bounds_xy
    ax.set_xlim(bx0 - 0.3, bx1 + 0.3)
    ax.set_ylim(by0 - 0.3, by1 + 0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _best_episode(house: House, gt: GroundTruthMap, seed: int) -> Episode:
    eps = generate_episodes(house, rng=np.random.default_rng(seed), per_category=3, gt_map=gt)
    if not eps:
        raise SystemExit(f"no episodes in {house.house_id}")
    return max(eps, key=lambda e: e.info["geodesic_distance"])


def main(argv: list[str] | None = None) -> int:
    """Write the figures; returns 0."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/images"))
    p.add_argument("--seed", type=int, default=7)
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    house = generate_house(n_rooms=6, rng=np.random.default_rng(args.seed))
    gt = ground_truth_map(house)
    ep = _best_episode(house, gt, args.seed)
    fig, ax = plt.subplots(figsize=(8, 6), dpi=130)
    draw_topview(ax, house, gt, ep)
    fig.tight_layout()
    fig.savefig(args.out / "sim-topview.png")
    plt.close(fig)

    # A view with objects in it: over episode starts and twelve headings, the view showing the
    # most objects (of > 300 valid pixels) with at least 85 % valid depth.
    best = None
    starts = generate_episodes(
        house, rng=np.random.default_rng(args.seed), per_category=3, gt_map=gt
    )
    for e in starts:
        x, y, yaw = e.start_xy_yaw
        for k in range(12):
            robot = SimRobot(house, start_xy=(x, y), start_yaw_rad=yaw + k * math.pi / 6, gt_map=gt)
            obs = robot.observe()
            valid = np.count_nonzero(obs.depth > 0) / obs.depth.size
            if valid < 0.85:
                continue
            ids, counts = np.unique(obs.instance_ids[obs.depth > 0], return_counts=True)
            score = int(np.count_nonzero((ids > 0) & (counts > 300))) + valid
            if best is None or score > best[0]:
                best = (score, obs)
    assert best is not None
    obs = best[1]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.3), dpi=110)
    axes[0].imshow(obs.rgb)
    axes[0].set_title("RGB (640×480, HFOV 79°)", fontsize=9)
    depth = np.where(obs.depth > 0, obs.depth, np.nan)
    im = axes[1].imshow(depth, cmap="viridis", vmin=0.5, vmax=5.0)
    axes[1].set_title("depth (m; invalid = 0 shown blank)", fontsize=9)
    fig.colorbar(im, ax=axes[1], fraction=0.035)
    ids = np.ma.masked_where(obs.instance_ids == 0, obs.instance_ids)
    axes[2].imshow(obs.rgb, alpha=0.35)
    axes[2].imshow(ids, cmap="tab20", interpolation="nearest")
    for k in np.unique(obs.instance_ids):
        if k == 0:
            continue
        vv, uu = np.nonzero(obs.instance_ids == k)
        if vv.size > 400:
            axes[2].text(uu.mean(), vv.mean(), house.object(int(k)).label, fontsize=7, ha="center")
    axes[2].set_title("instance ids (0 = wall / floor)", fontsize=9)
    for a in axes:
        a.set_xticks([])
        a.set_yticks([])
    fig.tight_layout()
    fig.savefig(args.out / "sim-rgbd.png")
    plt.close(fig)

    shared = Path(
        os.environ.get("STRIVE_SHARED", Path(__file__).resolve().parents[1] / ".." / "shared")
    )
    houses = shared / "data" / "procthor" / "houses" / "procthor-multiroom.jsonl.gz"
    if houses.is_file():
        from strive.sim.procthor import load_procthor_houses

        real = load_procthor_houses(houses, indices=[26])[0]
        rgt = ground_truth_map(real)
        fig, ax = plt.subplots(figsize=(8, 6), dpi=130)
        draw_topview(ax, real, rgt, _best_episode(real, rgt, args.seed))
        fig.tight_layout()
        fig.savefig(args.out / "sim-procthor-topview.png")
        plt.close(fig)
    logger.info("wrote figures to %s", args.out)
    return 0


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO)
    raise SystemExit(main())
