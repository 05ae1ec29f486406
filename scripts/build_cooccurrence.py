#!/usr/bin/env python
"""Build the offline reasoner's co-occurrence statistics from the statistics split of the houses.

Usage (from the repository root)::

    .venv/bin/python scripts/build_cooccurrence.py \
        [--houses ../shared/data/procthor] [--out src/strive/vlm/data/cooccurrence.json]

Only houses of the *statistics split* are read (``strive.vlm.stats.house_split``: a fixed
hash of the file name and line index; about 30 % of each file); the other houses are the
evaluation split, which ``strive eval`` evaluates, so the offline reasoner never counts a
house it is scored on. For every room of every such house it collects the set of labels of the
objects in the room (top-level objects and their children; the room is the first number of
the object id, the type comes from ``objectType`` or the asset database, the label is
``strive.core.labels.canonical_label`` of ``strive.sim.labels.label_for_type``, so synonyms
share one key). It writes, per room type, the number of rooms and, per
label, the number of rooms of each type that contain at least one such object. Labels found in
fewer than ``--min-rooms`` rooms are dropped to keep the file small. The output is sorted and
deterministic: rerunning on the same houses gives the same bytes. The file's ``split.houses``
lists the key of every counted house (``strive.core.split.house_key``, the SHA-256 prefix of its
JSON line), so ``strive eval`` recognises a counted house in any file and at any line, and
evaluates every other house, whatever its file is called.

``--counted-split evaluation --out FILE`` counts the other part instead and records
``"counted": "evaluation"`` in the file's ``split``. That file is for development only:
``strive eval --statistics FILE`` then never draws an evaluation-split house, so a change to
the reasoner can be measured on the statistics-split houses with statistics that never counted
them, before the suite is run (docs/policy.md).

How the numbers are used is documented in ``strive.vlm.stats`` and docs/vlm.md.
"""

from __future__ import annotations

import argparse
import gzip
import json
import re
import sys
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
DEFAULT_HOUSES = REPO / ".." / "shared" / "data" / "procthor"
DEFAULT_OUT = REPO / "src" / "strive" / "vlm" / "data" / "cooccurrence.json"
_ROOM_NUMBER = re.compile(r"\d+")


def _walk(objects: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    stack = list(objects)
    while stack:
        o = stack.pop()
        out.append(o)
        stack.extend(o.get("children") or [])
    return out


def build(houses_dir: Path, *, min_rooms: int, counted: str = "statistics") -> dict[str, Any]:
    """Count rooms per type and rooms per (label, type) over the ``counted`` split of every
    house file (``"evaluation"``: the other part, for development runs on the statistics
    split; the file then records ``split.counted``)."""
    from strive.core.labels import canonical_label
    from strive.core.split import house_key
    from strive.sim.labels import label_for_type
    from strive.vlm.stats import STATS_SPLIT_FRACTION, house_split

    assets = json.loads((houses_dir / "asset-database.json").read_text("utf-8"))
    type_of_asset = {a["assetId"]: t for t, lst in assets.items() for a in lst}
    n_rooms: Counter[str] = Counter()
    counts: dict[str, Counter[str]] = defaultdict(Counter)
    n_houses = 0
    files = sorted((houses_dir / "houses").glob("*.jsonl.gz"))
    if not files:
        raise SystemExit(f"{houses_dir / 'houses'}: no *.jsonl.gz house files")
    used_files: list[str] = []
    keys: set[str] = set()
    for path in files:
        used_files.append(path.name)
        with gzip.open(path, "rt", encoding="utf-8") as fh:
            index = -1
            for line in fh:
                if not line.strip():
                    continue
                index += 1  # house numbers count non-empty lines (strive.sim.procthor)
                if house_split(path.name, index) != counted:
                    continue
                house = json.loads(line)
                keys.add(house_key(line))
                n_houses += 1
                room_type = {}
                for room in house["rooms"]:
                    num = _ROOM_NUMBER.search(room["id"])
                    if num:
                        room_type[num.group()] = room["roomType"]
                labels: dict[str, set[str]] = defaultdict(set)
                for o in _walk(house["objects"]):
                    num = _ROOM_NUMBER.search(str(o.get("id", "")))
                    otype = o.get("objectType") or type_of_asset.get(o.get("assetId", ""))
                    if num is None or otype is None or num.group() not in room_type:
                        continue
                    labels[num.group()].add(canonical_label(label_for_type(otype)))
                for rid, rtype in room_type.items():
                    n_rooms[rtype] += 1
                    for label in labels.get(rid, ()):
                        counts[label][rtype] += 1
    kept = {
        label: dict(sorted(c.items()))
        for label, c in sorted(counts.items())
        if sum(c.values()) >= min_rooms
    }
    split: dict[str, Any] = {
        "rule": "sha256('<file name>:<line index>')[:8] / 2**32 < fraction",
        "fraction": STATS_SPLIT_FRACTION,
        "files": used_files,
        "houses": sorted(keys),
    }
    if counted != "statistics":  # the shipped file keeps its bytes
        split["counted"] = counted
    return {
        "format": "strive.cooccurrence",
        "version": 1,
        "source": f"{counted} split of {houses_dir.name} houses (scripts/build_cooccurrence.py)"
        if counted != "statistics"
        else "statistics split of shared/data/procthor houses (scripts/build_cooccurrence.py)",
        "houses": n_houses,
        "split": split,
        "min_rooms": min_rooms,
        "room_types": dict(sorted(n_rooms.items())),
        "labels": kept,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument("--houses", type=Path, default=DEFAULT_HOUSES)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    p.add_argument("--min-rooms", type=int, default=3)
    p.add_argument(
        "--counted-split",
        choices=("statistics", "evaluation"),
        default="statistics",
        help="which split of the houses to count (default statistics, the shipped file); "
        "evaluation makes a development file with which strive eval --statistics evaluates "
        "only the statistics split",
    )
    args = p.parse_args(argv)
    if not (args.houses / "asset-database.json").is_file():
        sys.stderr.write(f"{args.houses}: no asset-database.json (pass --houses)\n")
        return 2
    data = build(args.houses, min_rooms=args.min_rooms, counted=args.counted_split)
    text = json.dumps(data, indent=None, separators=(",", ":"), sort_keys=False) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text, encoding="utf-8")
    sys.stderr.write(
        f"{args.out}: {len(data['labels'])} labels, {sum(data['room_types'].values())} rooms "
        f"from {data['houses']} houses, {len(text)} bytes\n"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
