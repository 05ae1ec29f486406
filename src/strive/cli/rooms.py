"""``strive rooms MAP... --out DIR``: segment robot occupancy maps into rooms.

Each MAP is a ROS map_server YAML or a PNG/PGM image (pixel >= 250 free, <= 89 occupied, between
unknown, default 0.05 m/px; ``--free-thresh``, ``--occupied-thresh`` and ``--negate`` give the
map_server rule for other encodings). For each map it writes ``rooms.png`` (16-bit labels, same
size and orientation as the input image, 0 = no room), ``rooms.json`` (rooms with area, centroid
and polygon in metres, and their adjacency) and ``rooms-overlay.png``: into DIR itself for one
map, into one subfolder of DIR per map for several (the map file's stem, prefixed by parent
folder names until the names are unique). Every map is read and segmented before anything is
written; each map's files are written to a temporary folder and moved in only when all three
succeeded, so a failure leaves nothing half-written. One summary line per map goes to stdout:
``MAP: K rooms, A m² -> OUT``; a progress bar goes to stderr when it is a terminal.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path
from typing import Any

from strive.cli._common import staged_output

__all__ = ["OUTPUT_FILES", "add_parser", "output_names", "rooms_json", "run"]

logger = logging.getLogger(__name__)

#: The files ``strive rooms`` writes for each map.
OUTPUT_FILES = ("rooms.png", "rooms.json", "rooms-overlay.png")

_DESCRIPTION = (
    "Segment robot occupancy maps into rooms. Each MAP is a ROS map_server YAML or a PNG/PGM "
    "image (pixel >= 250 free, <= 89 occupied, anything between unknown; unknown is never "
    "labelled). Writes rooms.png (16-bit labels, 0 = no room), rooms.json (area, centroid and "
    "polygon of each room in metres, and their adjacency) and rooms-overlay.png: into DIR for "
    "one map, into one subfolder of DIR per map for several. Prints one line per map: "
    "'MAP: K rooms, A m² -> OUT'."
)


def _probability(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1]; got {text!r}") from None
    if not 0.0 <= v <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1]; got {text!r}")
    return v


def add_parser(sub: Any) -> None:
    """Register the ``rooms`` subcommand."""
    p = sub.add_parser(
        "rooms",
        help="segment occupancy maps (ROS map_server YAML or PNG/PGM) into rooms",
        description=_DESCRIPTION,
    )
    p.add_argument(
        "maps",
        nargs="+",
        metavar="MAP",
        help="map_server YAML or PNG/PGM image; several may be given",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="output folder (one subfolder per map when several are given)",
    )
    p.add_argument(
        "--resolution",
        type=float,
        default=None,
        metavar="M",
        help="metres per pixel of a bare image (default 0.05; a YAML gives its own)",
    )
    p.add_argument(
        "--free-thresh",
        type=_probability,
        default=None,
        metavar="P",
        help="bare image: free where the occupancy p = (255 - v) / 255 is below P (map_server "
        "rule; default: pixel >= 250 is free)",
    )
    p.add_argument(
        "--occupied-thresh",
        type=_probability,
        default=None,
        metavar="P",
        help="bare image: occupied where p is above P (default 0.65, i.e. pixel <= 89)",
    )
    p.add_argument(
        "--negate",
        action="store_true",
        default=None,
        help="bare image: white is occupied, black is free (p = v / 255, map_server negate)",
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


def _json_text(doc: dict[str, Any]) -> str:
    """``doc`` as JSON text, one line per key and one per room (``json.dumps`` with ``indent``
    falls back to the pure-Python encoder, several times slower on a floor's polygons)."""
    lines = []
    for key, value in doc.items():
        if key == "rooms" and value:
            body = ",\n  ".join(json.dumps(r) for r in value)
            lines.append(f' "rooms": [\n  {body}\n ]')
        else:
            lines.append(f" {json.dumps(key)}: {json.dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def output_names(maps: list[str]) -> list[str]:
    """Subfolder names for several maps: the file stem, prefixed by parent folder names until
    all names are unique (``g4s_y2-derived_map``).

    >>> output_names(["a/x/map.png", "b/x/map.png", "c/other.pgm"])
    ['a-x-map', 'b-x-map', 'other']
    """
    paths = [Path(m) for m in maps]
    parts = [[*p.resolve().parent.parts[1:], p.stem] for p in paths]
    depth = [1] * len(paths)
    while True:
        names = ["-".join(pp[-d:]) for pp, d in zip(parts, depth, strict=True)]
        seen: dict[str, list[int]] = {}
        for i, n in enumerate(names):
            seen.setdefault(n, []).append(i)
        clash = [i for ix in seen.values() if len(ix) > 1 for i in ix]
        grow = [i for i in clash if depth[i] < len(parts[i])]
        if not grow:
            if clash:
                # Identical paths given twice: number the repeats.
                for ix in seen.values():
                    for k, i in enumerate(ix[1:], start=2):
                        names[i] = f"{names[i]}-{k}"
            return names
        for i in grow:
            depth[i] += 1


class _Bar:
    """A one-line progress bar on stderr, drawn only when stderr is a terminal."""

    def __init__(self, total: int, label: str) -> None:
        self.total = total
        self.label = label
        self.done = 0
        self.tty = total > 1 and sys.stderr.isatty()

    def step(self) -> None:
        self.done += 1
        if self.tty:
            w = 30
            k = int(w * self.done / self.total)
            sys.stderr.write(f"\r{self.label} [{'#' * k}{'.' * (w - k)}] {self.done}/{self.total}")
            if self.done == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    """Read and segment every MAP, then write the three output files of each."""
    # When pydantic builds its first model it looks for plugins: ``importlib.metadata`` reads
    # the metadata of every installed package, a tenth of a second of this command on the
    # development machine. No plugin has anything to observe here (the models are a grid and
    # the parameters); a value the user set is kept.
    os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "__all__")
    from strive.core.checks import check_positive
    from strive.core.errors import InputError
    from strive.io.occupancy import load_occupancy_map, save_label_png, save_overlay_png
    from strive.layers.rooms import segment_occupancy

    if args.resolution is not None:
        check_positive(args.resolution, "--resolution")
    maps: list[str] = list(args.maps)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    dests = [out] if len(maps) == 1 else [out / n for n in output_names(maps)]
    bar = _Bar(2 * len(maps), "rooms")
    results = []
    for m in maps:  # everything is read and segmented before anything is written
        grid = load_occupancy_map(
            m,
            resolution_m=args.resolution,
            free_thresh=args.free_thresh,
            occupied_thresh=args.occupied_thresh,
            negate=args.negate,
        )
        seg = segment_occupancy(grid.occupied, grid.free, grid.spec)
        if int(seg.labels.max(initial=0)) > 65535:  # pragma: no cover - needs > 65535 rooms
            raise InputError(f"{m}: more rooms than a 16-bit label PNG can hold")
        results.append((m, grid, seg))
        bar.step()
    for (m, grid, seg), dest in zip(results, dests, strict=True):
        doc = rooms_json(seg, source=str(m), image_shape=grid.spec.shape)
        with staged_output(dest) as tmp:
            save_label_png(tmp / "rooms.png", seg.labels)
            (tmp / "rooms.json").write_text(_json_text(doc), encoding="utf-8")
            save_overlay_png(tmp / "rooms-overlay.png", grid, seg.labels)
        area = sum(r.area_m2 for r in seg.rooms)
        if bar.tty and bar.done < bar.total:
            sys.stderr.write("\r\x1b[K")
        print(f"{m}: {len(seg.rooms)} rooms, {area:.1f} m² -> {dest}", flush=True)
        bar.step()
    return 0
