"""Coverage quality of the viewpoint layer: iterative maximum cliques vs overlapping maximal cliques.

For each house, an exploration driven by the paper's layer (``clique_method="iterative"``)
records the map at every stop (360° look-around of range 5 m, then a jump to the nearest
unvisited viewpoint with frontier; :func:`strive.layers.viewpoint_maps.explore`). The same maps
and agent positions are then replayed through a fresh layer of each method, so both see exactly
the same episode. At the middle stop and at the end we measure

* ``covered_share``: share of the explored free area within ζ_cover (2.5 m) and line of sight
  of some viewpoint;
* ``viewpoints_per_100m2``: viewpoints per 100 m² of explored free area.

Usage::

    .venv/bin/python scripts/eval_viewpoints.py [--houses N] [--max-stops S] [--json OUT]

Houses: the first N houses with at least 4 rooms of ``procthor-multiroom.jsonl.gz`` in the
shared data (``$STRIVE_SHARED`` or ``<repo>/../shared``), rasterised at 0.05 m with furniture.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from strive.layers.viewpoint_maps import (
    coverage_quality,
    explore,
    house_grids,
    iter_houses,
)
from strive.layers.viewpoints import CLIQUE_METHODS, ViewpointConfig, ViewpointLayer

logger = logging.getLogger("eval_viewpoints")


def _shared() -> Path:
    env = os.environ.get("STRIVE_SHARED")
    return Path(env) if env else Path(__file__).resolve().parents[1] / ".." / "shared"


def replay(grids: Any, stops: list[Any], method: str, upto: int) -> ViewpointLayer:
    layer = ViewpointLayer(ViewpointConfig(clique_method=method))  # type: ignore[arg-type]
    layer.add_viewpoint(stops[0].agent_xy, step=0)
    for st in stops[:upto]:
        near = layer.nearest_viewpoint(st.agent_xy)
        if near is not None:
            p = layer.node(near).position
            if np.hypot(p[0] - st.agent_xy[0], p[1] - st.agent_xy[1]) <= 0.5:
                layer.mark_visited(near)
        layer.update(
            traversable=st.traversable,
            frontier_clusters=st.frontier_clusters,
            spec=grids.spec,
            agent_xy=st.agent_xy,
            step=st.step,
            see_through=st.see_through,
        )
    return layer


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--houses", type=int, default=10)
    ap.add_argument("--min-rooms", type=int, default=4)
    ap.add_argument("--max-stops", type=int, default=60)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stderr)
    logging.getLogger("strive.layers.cliques").setLevel(logging.ERROR)

    root = _shared() / "data" / "procthor"
    assets = json.loads((root / "asset-database.json").read_text())
    rows: list[dict[str, Any]] = []
    t_start = time.perf_counter()
    done = 0
    for idx, house in enumerate(iter_houses(root / "houses" / "procthor-multiroom.jsonl.gz")):
        if done >= args.houses:
            break
        if len(house["rooms"]) < args.min_rooms:
            continue
        grids = house_grids(house, assets=assets)
        stops = explore(grids, ViewpointLayer(), max_stops=args.max_stops)
        mid = max(1, len(stops) // 2)
        for method in CLIQUE_METHODS:
            for phase, upto in (("mid", mid), ("end", len(stops))):
                layer = replay(grids, stops, method, upto)
                q = coverage_quality(layer, stops[upto - 1].observed, grids.free, grids.spec)
                rows.append(
                    {
                        "house": idx,
                        "rooms": len(house["rooms"]),
                        "method": method,
                        "phase": phase,
                        "stops": upto,
                        "house_free_m2": float(grids.free.sum()) * grids.spec.cell_area_m2,
                        **q,
                    }
                )
        done += 1
        logger.info("house %d (%d rooms, %d stops) done", idx, len(house["rooms"]), len(stops))
    summary: dict[str, Any] = {}
    for method in CLIQUE_METHODS:
        for phase in ("mid", "end"):
            sel = [r for r in rows if r["method"] == method and r["phase"] == phase]
            summary[f"{method}/{phase}"] = {
                "houses": len(sel),
                "covered_share": float(np.mean([r["covered_share"] for r in sel])),
                "viewpoints_per_100m2": float(np.mean([r["viewpoints_per_100m2"] for r in sel])),
                "viewpoints": float(np.mean([r["viewpoints"] for r in sel])),
                "explored_free_m2": float(np.mean([r["explored_free_m2"] for r in sel])),
                "explored_share_of_house": float(
                    np.mean([r["explored_free_m2"] / r["house_free_m2"] for r in sel])
                ),
            }
    out = {"summary": summary, "rows": rows, "seconds": time.perf_counter() - t_start}
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=2))
    print(
        "| method | phase | houses | covered share | viewpoints / 100 m² | viewpoints "
        "| explored m² | explored share of house |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for key, s in summary.items():
        method, phase = key.split("/")
        print(
            f"| {method} | {phase} | {s['houses']} | {s['covered_share']:.3f} | "
            f"{s['viewpoints_per_100m2']:.1f} | {s['viewpoints']:.1f} | "
            f"{s['explored_free_m2']:.0f} | {s['explored_share_of_house']:.2f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
