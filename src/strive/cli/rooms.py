"""``strive rooms MAP --out DIR [--resolution M]``: segment a robot occupancy map into rooms.

MAP is a ROS map_server YAML or a PNG/PGM image (pixel >= 250 free, default 0.05 m/px). Writes
``DIR/rooms.png`` (16-bit labels, same size and orientation as the input image, 0 = no room),
``DIR/rooms.json`` (rooms with area, centroid and polygon in metres, and their adjacency) and
``DIR/rooms-overlay.png``. The three files are written to a temporary folder beside DIR and moved
in only when all succeeded, so a failure leaves nothing half-written in DIR.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path
from typing import Any

from strive.cli._common import staged_output

__all__ = ["OUTPUT_FILES", "add_parser", "rooms_json", "run"]

logger = logging.getLogger(__name__)

#: The files ``strive rooms`` writes into ``--out``.
OUTPUT_FILES = ("rooms.png", "rooms.json", "rooms-overlay.png")


def add_parser(sub: Any) -> None:
    """Register the ``rooms`` subcommand."""
    p = sub.add_parser(
        "rooms",
        help="segment an occupancy map (ROS map_server YAML or PNG/PGM) into rooms",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    p.add_argument("map", metavar="MAP", help="map_server YAML or PNG/PGM image")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument(
        "--resolution",
        type=float,
        default=None,
        metavar="M",
        help="metres per pixel of a bare image (default 0.05)",
    )


def rooms_json(seg: Any, *, source: str, image_shape: tuple[int, int]) -> dict[str, Any]:
    """The ``rooms.json`` document of a :class:`~strive.layers.rooms.RoomSegmentation`."""
    rooms = []
    for r in seg.rooms:
        ring = (
            []
            if r.polygon.is_empty
            else [[round(x, 4), round(y, 4)] for x, y in r.polygon.exterior.coords[:-1]]
        )
        rooms.append(
            {
                "id": int(r.label),
                "area_m2": round(float(r.area_m2), 4),
                "centroid": [round(r.centroid_xy[0], 4), round(r.centroid_xy[1], 4)],
                "polygon": ring,
            }
        )
    return {
        "format": "strive.rooms",
        "version": 1,
        "map": source,
        "resolution_m": seg.spec.resolution_m,
        "origin_xy": list(seg.spec.origin_xy),
        "image_shape": list(image_shape),
        "rooms": rooms,
        "adjacency": [list(p) for p in seg.adjacency],
    }


def run(args: argparse.Namespace) -> int:
    """Segment MAP and write the three output files into ``--out``."""
    from strive.core.checks import check_positive
    from strive.io.occupancy import load_occupancy_map, save_label_png, save_overlay_png
    from strive.layers.rooms import segment_occupancy

    if args.resolution is not None:
        check_positive(args.resolution, "--resolution")
    grid = load_occupancy_map(args.map, resolution_m=args.resolution)
    seg = segment_occupancy(grid.occupied, grid.free, grid.spec)
    if int(seg.labels.max(initial=0)) > 65535:  # pragma: no cover - needs > 65535 rooms
        from strive.core.errors import InputError

        raise InputError(f"{args.map}: more rooms than a 16-bit label PNG can hold")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        from strive.core.errors import InputError

        raise InputError(f"--out {out}: exists and is not a folder")
    doc = rooms_json(seg, source=str(args.map), image_shape=grid.spec.shape)
    with staged_output(out) as tmp:
        save_label_png(tmp / "rooms.png", seg.labels)
        (tmp / "rooms.json").write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
        save_overlay_png(tmp / "rooms-overlay.png", grid, seg.labels)
    logger.info("%s: %d rooms written to %s", args.map, len(seg.rooms), out)
    return 0
