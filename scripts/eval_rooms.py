"""Score the room segmentation on the shared ProcTHOR houses and draw the docs figures.

Usage::

    .venv/bin/python scripts/eval_rooms.py [--limit N] [--json OUT.json] [--figures docs/images]

Prints the Markdown table of docs/rooms.md (Bormann recall / precision, matched-IoU F1; means
over houses) for bare and furnished maps: the paper's plain method (no merges), with the
open-border merge only, and the default (open-border merge and furniture filter). See
strive.bench.rooms_eval for the protocol.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any

from strive.bench.rooms_eval import (
    HOUSE_FILES,
    evaluate,
    iter_houses,
    load_assets,
    rasterize_house,
    shared_data_dir,
)
from strive.layers.rooms import RoomParams, segment_occupancy

CONFIGS: dict[str, RoomParams] = {
    "paper (no merges)": RoomParams(merge_ratio=0.0, furniture_min_width_m=0.0),
    "open-border merge only": RoomParams(furniture_min_width_m=0.0),
    "default (+ furniture filter)": RoomParams(),
}


def figures(out_dir: Path) -> list[Path]:
    """Overlay pictures of one multi-room house, bare and furnished."""
    import cv2

    from strive.io.occupancy import OccupancyGrid, render_overlay

    out_dir.mkdir(parents=True, exist_ok=True)
    root = shared_data_dir()
    assets = load_assets()
    house = next(iter_houses(root / HOUSE_FILES["multiroom"], limit=1))
    written = []
    for name, furn, params in (
        ("bare", False, RoomParams()),
        ("furnished", True, RoomParams()),
    ):
        r = rasterize_house(house, assets, furniture=furn)
        seg = segment_occupancy(r.occupied, r.free, r.spec, params=params)
        grid = OccupancyGrid(
            occupied=r.occupied,
            free=r.free,
            unknown=~(r.occupied | r.free),
            spec=r.spec,
        )
        pic = render_overlay(grid, seg.labels)
        pic = cv2.resize(pic, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)
        path = out_dir / f"rooms-{name}.png"
        cv2.imwrite(str(path), pic)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=int, default=None, help="houses per file (default all)")
    ap.add_argument("--json", type=Path, default=None, help="also write the scores here")
    ap.add_argument("--figures", type=Path, default=None, help="write overlay PNGs here")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO)
    results: dict[str, Any] = {}
    rows = []
    for cname, params in CONFIGS.items():
        for furn in (False, True):
            t0 = time.perf_counter()
            r = evaluate(furniture=furn, limit=args.limit, params=params)
            r["seconds"] = time.perf_counter() - t0
            key = f"{cname} / {'furnished' if furn else 'bare'}"
            results[key] = r
            rows.append(
                f"| {'furnished' if furn else 'bare'} | {cname} | {r['houses']} | "
                f"{100 * r['recall']:.1f} | {100 * r['precision']:.1f} | {100 * r['f1']:.1f} |"
            )
            logging.info("%s: %s", key, {k: v for k, v in r.items() if k != "per_file"})
    print("| map | method | houses | recall % | precision % | matched-IoU F1 % |")
    print("|---|---|---|---|---|---|")
    for row in sorted(rows, key=lambda s: s.split("|")[1]):
        print(row)
    print()
    print("Per file (default parameters; bare, then furnished):")
    for kind in ("bare", "furnished"):
        per_file = results[f"default (+ furniture filter) / {kind}"]["per_file"]
        for name, v in per_file.items():
            print(
                f"- {kind} {name}: recall {100 * v['recall']:.1f} %, "
                f"precision {100 * v['precision']:.1f} %"
            )
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    if args.figures:
        for p in figures(args.figures):
            print(f"wrote {p}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
