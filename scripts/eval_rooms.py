"""Score the room segmentation (Bormann protocol) and print the tables of docs/rooms.md.

Usage::

    .venv/bin/python scripts/eval_rooms.py [--limit N] [--json OUT.json] [--figures docs/images]
    .venv/bin/python scripts/eval_rooms.py --episodes N [--json OUT.json]

The first form scores three methods on the ROSE² real robot maps (all 20, and the 5 full maps
alone), on the ProcTHOR rasterisations without and with furniture (``--limit`` houses per
file, default all 220), on two-wing office floors of about 45 rooms bare and furnished
(``synthetic_wing_floor``, 4 seeds each) and on synthetic office floors with perturbations (4
seeds each):

* ``reference``: the plain morphological pass (erosion seeds + distance-transform watershed,
  :func:`strive.bench.rooms_eval.reference_labels`);
* ``paper``: the paper's method alone (dilation seeds + watershed, no merge,
  ``RoomParams(merge_saddle_ratio=0, blob_max_area_m2=0)``);
* ``default``: :func:`strive.layers.rooms.segment_occupancy` with the default parameters.

``--episodes N`` instead runs N simulated episodes (one per ProcTHOR multiroom house, frontier
policy, perfect detector) through :func:`strive.eval.episode.run_episode` and scores the room
layer on the map the agent built (:func:`strive.bench.rooms_eval.agent_map_scores`).

Scores: recall = mean over ground-truth rooms of the largest share of the room inside one
segment; precision = mean over segments of the largest share of the segment inside one room;
F1 = one-to-one matches at IoU > 0.5; regions of <= 100 px ignored; means over maps.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from strive.bench.rooms_eval import (
    HOUSE_FILES,
    ROSE2_FULL,
    SyntheticFloor,
    agent_map_scores,
    evaluate_maps,
    iter_houses,
    load_assets,
    load_rose2,
    perturb,
    rasterize_house,
    reference_labels,
    shared_data_dir,
    synthetic_office,
    synthetic_wing_floor,
)
from strive.core.grid import GridSpec
from strive.io.occupancy import classify_pixels
from strive.layers.rooms import RoomParams, segment_occupancy

Segmenter = Callable[[Any, Any, GridSpec], Any]


def _method(params: RoomParams | None) -> Segmenter:
    def seg(occ: Any, free: Any, spec: GridSpec) -> Any:
        return segment_occupancy(occ, free, spec, params=params).labels

    return seg


METHODS: dict[str, Segmenter] = {
    "reference": reference_labels,
    "paper": _method(RoomParams(merge_saddle_ratio=0, blob_max_area_m2=0)),
    "default": _method(None),
}

#: Synthetic cases: name -> (synthetic_office kwargs, perturb kwargs).
SYNTHETIC: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "clean": ({}, {}),
    "grey 0.05 m walls (anti-aliased)": ({"antialias": True, "wall_m": 0.05}, {}),
    "speckle 0.3 %": ({}, {"speckle": 0.003}),
    "ragged outlines + 3 boxes per office": ({}, {"jagged": 0.3, "furniture": 3}),
    "free-standing tables (3 per office)": ({}, {"tables": 3}),
    "partial (60 % explored)": ({}, {"explored": 0.6}),
    "rotated 90°": ({}, {"rotate": 1}),
    "0.02 m/px (anti-aliased)": ({"resolution_m": 0.02, "antialias": True}, {}),
    "0.1 m/px (anti-aliased)": ({"resolution_m": 0.1, "antialias": True}, {}),
}


class _Map:
    def __init__(self, name: str, occ: Any, free: Any, gt: Any, spec: GridSpec) -> None:
        self.name, self.occupied, self.free, self.gt_labels, self.spec = name, occ, free, gt, spec


def synthetic_maps(case: str, seeds: int = 4) -> list[_Map]:
    """The synthetic floors of one case, read with the bare-image contract."""
    kw, pk = SYNTHETIC[case]
    out = []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        f: SyntheticFloor = perturb(synthetic_office(rng, **kw), rng, **pk)
        occ, free = classify_pixels(f.image, occupied_thresh=0.65, free_thresh=5.5 / 255)
        spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=f.resolution_m, shape=occ.shape)
        out.append(_Map(f"{case}/{seed}", occ, free, f.gt_labels, spec))
    return out


def wing_maps(furnished: bool, seeds: int = 4) -> list[_Map]:
    """The two-wing office floors (``synthetic_wing_floor``), black outside."""
    out = []
    for seed in range(seeds):
        f = synthetic_wing_floor(np.random.default_rng(seed), furnished=furnished)
        occ, free = classify_pixels(f.image, occupied_thresh=0.65, free_thresh=5.5 / 255)
        spec = GridSpec(origin_xy=(0.0, 0.0), resolution_m=f.resolution_m, shape=occ.shape)
        out.append(
            _Map(
                f"wing/{'furnished' if furnished else 'bare'}/{seed}", occ, free, f.gt_labels, spec
            )
        )
    return out


def procthor_maps(furniture: bool, limit: int | None) -> list[_Map]:
    root = shared_data_dir()
    assets = load_assets(root / "asset-database.json")
    out = []
    for name in HOUSE_FILES:
        for i, house in enumerate(iter_houses(root / HOUSE_FILES[name], limit=limit)):
            r = rasterize_house(house, assets, furniture=furniture)
            out.append(_Map(f"{name}/{i}", r.occupied, r.free, r.gt_labels, r.spec))
    return out


def procthor_pair() -> list[_Map]:
    """ProcTHOR multiroom house 0, bare and furnished (the figures of docs/rooms.md)."""
    root = shared_data_dir()
    assets = load_assets(root / "asset-database.json")
    house = next(iter_houses(root / HOUSE_FILES["multiroom"], limit=1))
    out = []
    for name, furn in (("bare", False), ("furnished", True)):
        r = rasterize_house(house, assets, furniture=furn)
        out.append(_Map(name, r.occupied, r.free, r.gt_labels, r.spec))
    return out


def _fmt(r: dict[str, Any]) -> str:
    return f"{100 * r['recall']:.1f} | {100 * r['precision']:.1f} | {100 * r['f1']:.1f}"


def figures(out_dir: Path, maps: list[Any]) -> list[Path]:
    """Overlays (ground truth above, default segmentation below) of the given maps."""
    import cv2

    from strive.io.occupancy import OccupancyGrid, render_overlay

    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for m in maps:
        grid = OccupancyGrid(
            occupied=m.occupied, free=m.free, unknown=~(m.occupied | m.free), spec=m.spec
        )
        lab = segment_occupancy(m.occupied, m.free, m.spec).labels
        gt = render_overlay(grid, m.gt_labels)
        pic = render_overlay(grid, lab)
        bar = np.full((6, pic.shape[1], 3), 255, np.uint8)
        img = np.vstack([gt, bar, pic])
        if img.shape[1] < 800:
            img = cv2.resize(img, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)
        path = out_dir / f"rooms-{m.name.replace('/', '-')}.png"
        cv2.imwrite(str(path), img)
        written.append(path)
    return written


def main_maps(args: argparse.Namespace) -> dict[str, Any]:
    results: dict[str, Any] = {}
    rose = load_rose2()
    full = [m for m in rose if m.name in ROSE2_FULL]
    groups: list[tuple[str, list[Any]]] = [
        ("ROSE² all 20 maps", rose),
        ("ROSE² 5 full maps", full),
        ("ProcTHOR bare", procthor_maps(False, args.limit)),
        ("ProcTHOR furnished", procthor_maps(True, args.limit)),
        ("two-wing floors bare", wing_maps(False)),
        ("two-wing floors furnished", wing_maps(True)),
    ]
    print("| maps | n | method | recall % | precision % | matched-IoU F1 % | seconds |")
    print("|---|---|---|---|---|---|---|")
    for gname, maps in groups:
        for mname, fn in METHODS.items():
            t0 = time.perf_counter()
            r = evaluate_maps(maps, fn, per_map=True)
            dt = time.perf_counter() - t0
            results[f"{gname} / {mname}"] = r
            print(f"| {gname} | {len(maps)} | {mname} | {_fmt(r)} | {dt:.1f} |", flush=True)
    print()
    print("Per ROSE² map (default): recall / precision / F1 %, segments / rooms")
    print()
    print("| map | recall % | precision % | F1 % | segments / rooms |")
    print("|---|---|---|---|---|")
    for row in results["ROSE² all 20 maps / default"]["per_map"]:
        print(
            f"| {row['name']} | {_fmt(row)} | {row['n_pred']} / {row['n_gt']} |",
        )
    print()
    print("Synthetic office floors (12 offices + corridor, 4 seeds each)")
    print()
    print("| case | reference | paper | default |")
    print("|---|---|---|---|")
    for case in SYNTHETIC:
        maps = synthetic_maps(case)
        cells = []
        for mname, fn in METHODS.items():
            r = evaluate_maps(maps, fn)
            results[f"synthetic {case} / {mname}"] = r
            cells.append(_fmt(r).replace(" | ", " / "))
        print(f"| {case} | {' | '.join(cells)} |", flush=True)
    if args.figures:
        hardest = sorted(results["ROSE² all 20 maps / default"]["per_map"], key=lambda r: r["f1"])[
            :2
        ]
        names = {r["name"] for r in hardest}
        pictures = [m for m in rose if m.name in names] + procthor_pair()
        for p in figures(args.figures, pictures):
            print(f"wrote {p}", file=sys.stderr)
    return results


def main_episodes(args: argparse.Namespace) -> dict[str, Any]:
    r = agent_map_scores(
        args.episodes,
        seed=args.seed,
        params=[
            ("default", RoomParams()),
            ("paper", RoomParams(merge_ratio=0)),
            ("previous defaults", RoomParams(min_room_area_m2=0.5)),
        ],
    )
    print(f"Agent-built maps: {r['episodes']} episodes (ProcTHOR multiroom, frontier policy)")
    print()
    print("| segmentation | recall % | precision % | matched-IoU F1 % |")
    print("|---|---|---|---|")
    labels = {
        "layer": "room layer as the agent used it (last refresh)",
        "default": "final map, default parameters",
        "paper": "final map, paper's method (no merge)",
        "previous defaults": "final map, previous defaults (minimum room 0.5 m²)",
    }
    for key, text in labels.items():
        if key in r:
            print(f"| {text} | {_fmt(r[key])} |")
    return r


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--limit", type=int, default=None, help="ProcTHOR houses per file (all)")
    ap.add_argument("--json", type=Path, default=None, help="also write the scores here")
    ap.add_argument("--figures", type=Path, default=None, help="write overlay PNGs here")
    ap.add_argument("--episodes", type=int, default=0, help="score agent-built maps instead")
    ap.add_argument("--seed", type=int, default=0, help="episode seed (--episodes)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    results = main_episodes(args) if args.episodes else main_maps(args)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1, default=str) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
