"""Quality of the object layer on simulated look-arounds in the shared ProcTHOR houses.

For each house the walk stands at a few traversable positions per room (the cell nearest the
room centroid, then farthest-point samples at least 2.5 m apart, at most ``--per-room``) and
turns a full circle in 30° steps (12 frames each). Every frame goes through the detector and
:class:`strive.layers.objects.ObjectLayer`. Each detection is traced to the ground-truth
instance under most of its mask pixels; a node belongs to the instance that contributed the
most mask pixels to it (after all merges).

Scores per detector profile:

* ``nodes_per_instance`` — nodes of real instances / instances that got a node
  (1.0 = no duplicates); ``duplication`` = that minus 1;
* ``missed`` — share of detectable instances (some frame had a detection of it with valid
  depth on at least ``min_valid_share`` of the mask) without a node; instances detected only
  beyond the depth range are counted apart (``instances_out_of_range``);
* ``centre_error_m`` — median and p90 distance between a node's position and its instance's
  box centre (3-D), and the same in the floor plane;
* ``false_nodes`` — nodes whose pixels came mostly from no instance (background).

Usage::

    python scripts/eval_objects.py [--houses PATH] [--n-houses 8] [--per-room 2] [--seed 0]
        [--detector perfect realistic] [--config JSON] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import sys
import time
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

logger = logging.getLogger("eval_objects")

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("STRIVE_SHARED", REPO / ".." / "shared"))
DEFAULT_HOUSES = SHARED / "data" / "procthor" / "houses" / "procthor-multiroom.jsonl.gz"


def walk_positions(
    house: Any, gt: Any, *, per_room: int, spacing_m: float = 2.5
) -> list[tuple[float, float]]:
    """Standing positions: per room, the traversable cell nearest its centroid, then FPS."""
    from strive.geometry import cell_to_world
    from strive.sim.world import nearest_traversable_cell

    out: list[tuple[float, float]] = []
    for room in house.rooms:
        cells = np.argwhere(gt.traversable & (gt.room_ids == room.id + 1))
        if cells.size == 0:
            continue
        xy = cell_to_world(cells, gt.spec)
        first = nearest_traversable_cell(gt, room.centroid_xy, max_distance_m=1.0)
        if first is not None and gt.room_ids[first] == room.id + 1:
            start = cell_to_world(np.asarray([first]), gt.spec)[0]
        else:
            start = xy[int(np.argmin(np.hypot(*(xy - np.asarray(room.centroid_xy)).T)))]
        chosen = [start]
        d = np.hypot(*(xy - start).T)
        while len(chosen) < per_room:
            k = int(np.argmax(d))
            if d[k] < spacing_m:
                break
            chosen.append(xy[k])
            d = np.minimum(d, np.hypot(*(xy - xy[k]).T))
        out.extend((float(p[0]), float(p[1])) for p in chosen)
    return out


def _make_detector(profile: str, house: Any, seed: int) -> tuple[Any, str]:
    """The simulator's detector for ``profile`` (seeded)."""
    from strive.core import check_option
    from strive.sim.detector import PROFILES, DetectorProfile, SimDetector

    p = cast(DetectorProfile, check_option(profile, "profile", PROFILES))
    det = SimDetector(house, profile=p, rng=np.random.default_rng(seed))
    return det, f"SimDetector({p})"


def evaluate_house(
    house: Any, profile: str, *, per_room: int, seed: int, config: Any = None
) -> dict[str, Any]:
    """Run the look-around walk in one house and score the layer."""
    from strive.layers.objects import ObjectLayer
    from strive.sim.render import Renderer
    from strive.sim.robot import SimRobot
    from strive.sim.world import ground_truth_map

    renderer = Renderer(house)
    gt = ground_truth_map(house)
    detector, detector_name = _make_detector(profile, house, seed)
    vocabulary = list(getattr(detector, "vocabulary", sorted({o.label for o in house.objects})))
    layer = ObjectLayer(config)
    node_px: dict[int, dict[int, int]] = defaultdict(lambda: defaultdict(int))
    detected: set[int] = set()  # detected with enough valid depth to be localised
    seen_far: set[int] = set()  # detected, but only beyond the depth range
    cfg = layer.config
    step = 0
    t_integrate = 0.0
    positions = walk_positions(house, gt, per_room=per_room)
    for x, y in positions:
        robot = SimRobot(house, start_xy=(x, y), start_yaw_rad=0.0, gt_map=gt, renderer=renderer)
        for k in range(12):
            if k:
                robot.act("turn_left")
            sim_obs = robot.observe()
            # re-number the steps across the walk's positions
            obs = dataclasses.replace(sim_obs, step=step)
            dets = list(detector.detect(obs, vocabulary=vocabulary))
            t0 = time.perf_counter()
            update = layer.integrate(obs, dets)
            t_integrate += time.perf_counter() - t0
            for det, node in zip(dets, update.assignments, strict=True):
                ids = obs.instance_ids[det.mask]
                vals, counts = np.unique(ids, return_counts=True)
                inst = int(vals[int(np.argmax(counts))])
                d = obs.depth[det.mask]
                valid = np.count_nonzero((d >= cfg.depth_min_m) & (d <= cfg.depth_max_m))
                if inst > 0:
                    if valid >= cfg.min_valid_share * d.size:
                        detected.add(inst)
                    else:
                        seen_far.add(inst)
                if node is not None:
                    node_px[node][inst] += int(counts.max())
            step += 1
    # Resolve merged node ids and give each node its majority instance.
    merged: dict[int, dict[int, int]] = defaultdict(lambda: defaultdict(int))
    for nid, votes in node_px.items():
        root = layer.resolve(nid)
        for inst, px in votes.items():
            merged[root][inst] += px
    owner = {nid: max(votes, key=lambda i: votes[i]) for nid, votes in merged.items()}
    real = {nid: inst for nid, inst in owner.items() if inst > 0}
    found = set(real.values())
    err3, err2 = [], []
    for nid, inst in real.items():
        o = house.object(inst)
        p = np.asarray(layer.node(nid).position)
        err3.append(float(np.linalg.norm(p - np.asarray(o.center))))
        err2.append(float(np.linalg.norm(p[:2] - np.asarray(o.center[:2]))))
    return {
        "house": house.house_id,
        "detector": detector_name,
        "frames": step,
        "positions": len(positions),
        "instances_detectable": len(detected),
        "instances_out_of_range": len(seen_far - detected),
        "instances_found": len(found),
        "missed": len(detected - found),
        "nodes": len(layer),
        "real_nodes": len(real),
        "false_nodes": len(owner) - len(real),
        "centre_error_m": err3,
        "centre_error_xy_m": err2,
        "integrate_ms_per_frame": 1e3 * t_integrate / max(step, 1),
    }


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Pool the per-house rows of one detector profile."""
    found = sum(r["instances_found"] for r in rows)
    detectable = sum(r["instances_detectable"] for r in rows)
    out_of_range = sum(r["instances_out_of_range"] for r in rows)
    real = sum(r["real_nodes"] for r in rows)
    e3 = np.asarray([e for r in rows for e in r["centre_error_m"]])
    e2 = np.asarray([e for r in rows for e in r["centre_error_xy_m"]])
    return {
        "detector": rows[0]["detector"] if rows else "",
        "houses": len(rows),
        "frames": sum(r["frames"] for r in rows),
        "instances_detectable": detectable,
        "instances_out_of_range": out_of_range,
        "instances_found": found,
        "nodes": sum(r["nodes"] for r in rows),
        "nodes_per_instance": real / found if found else float("nan"),
        "duplication": real / found - 1.0 if found else float("nan"),
        "missed": (detectable - found) / detectable if detectable else float("nan"),
        "false_nodes": sum(r["false_nodes"] for r in rows),
        "centre_error_median_m": float(np.median(e3)) if e3.size else float("nan"),
        "centre_error_p90_m": float(np.percentile(e3, 90)) if e3.size else float("nan"),
        "centre_error_xy_median_m": float(np.median(e2)) if e2.size else float("nan"),
        "integrate_ms_per_frame": float(np.mean([r["integrate_ms_per_frame"] for r in rows])),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Evaluate each detector profile and print (or write) the JSON summary."""
    from strive.sim.procthor import load_procthor_houses

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--houses", type=Path, default=DEFAULT_HOUSES)
    p.add_argument("--n-houses", type=int, default=8)
    p.add_argument("--per-room", type=int, default=2)
    p.add_argument("--detector", nargs="+", default=["perfect", "realistic"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=Path, default=None, help="write the summary here")
    p.add_argument(
        "--config", default="{}", help="ObjectConfig overrides as JSON, e.g. '{\"erode_px\": 2}'"
    )
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    if not args.houses.exists():
        sys.stderr.write(f"eval_objects: {args.houses} does not exist\n")
        return 2
    from strive.layers.objects import ObjectConfig

    config = ObjectConfig(**json.loads(args.config))
    houses = load_procthor_houses(args.houses, indices=list(range(args.n_houses)))
    out: dict[str, Any] = {
        "houses_file": str(args.houses),
        "n_houses": len(houses),
        "per_room": args.per_room,
        "config": config.model_dump(),
        "profiles": {},
    }
    for profile in args.detector:
        rows = []
        for i, house in enumerate(houses):
            rows.append(
                evaluate_house(
                    house, profile, per_room=args.per_room, seed=args.seed + i, config=config
                )
            )
            logger.info(
                "%s %s: %d nodes, %d/%d found",
                profile,
                house.house_id,
                rows[-1]["nodes"],
                rows[-1]["instances_found"],
                rows[-1]["instances_detectable"],
            )
        out["profiles"][profile] = summarise(rows)
    text = json.dumps(out, indent=2, sort_keys=True)
    if args.json is not None:
        args.json.write_text(text + "\n", encoding="utf-8")
    sys.stdout.write(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
