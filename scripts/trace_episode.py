"""Rerun one episode of a ``strive eval`` folder and print its room-level decisions.

Usage::

    python scripts/trace_episode.py EVAL_DIR INDEX [--policy NAME] [--statistics FILE]

The episode is rebuilt from ``EVAL_DIR/settings.json`` exactly as the run drew it (same house,
start, target and seeds) and rerun for ``--policy`` (default ``strive``; ``strive-no_<name>``
for an ablation). The script first checks that the rerun ends as the stored record of
``episodes.jsonl`` did (success, SPL, steps), then prints every next-room and early-stop
decision: the step, the answer and the reasoning the VLM sent back (the offline reasoner's
per-room probability, distance and score).

For analysis only, each room of a next-room prompt is annotated with the rooms of the house
that its viewpoints stand in, and the target's true rooms are printed: the simulator's ground
truth, which the policy and the reasoner never see. A room of the agent's room layer that spans
two true rooms, or one true room split in two, shows up there.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from functools import partial
from pathlib import Path
from typing import Any


def _scene_json(user: str) -> dict[str, Any] | None:
    """The scene JSON line of a prompt's user text."""
    for line in user.splitlines():
        if line.startswith("{"):
            try:
                value = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(value, dict) and "rooms" in value:
                return value
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("eval_dir", type=Path)
    ap.add_argument("index", type=int, help="the episode's index in episodes.jsonl")
    ap.add_argument("--policy", default="strive", help="run name (default strive)")
    ap.add_argument(
        "--statistics",
        default=None,
        help="the statistics file the run used (strive eval --statistics; default the shipped one)",
    )
    args = ap.parse_args(argv)

    from shapely.geometry import Point, Polygon

    from strive.core.errors import StriveError
    from strive.eval import stored_episode
    from strive.vlm import make_vlm
    from strive.vlm.stats import statistics_info

    try:
        stored = stored_episode(
            args.eval_dir,
            args.index,
            vlm_factory=partial(make_vlm, statistics=args.statistics),
            statistics=statistics_info(args.statistics),
        )
    except StriveError as exc:
        sys.stderr.write(f"{exc}\n")
        return 2
    record = stored.records.get(args.policy)
    if record is None:
        sys.stderr.write(f"{args.eval_dir}: no record of {args.policy} on episode {args.index}\n")
        return 2
    house, episode = stored.house, stored.episode
    out = stored.run(args.policy)
    keys = ("success", "spl", "steps", "end_reason")
    rerun = {k: out.record[k] for k in keys}
    same = all(
        math.isclose(float(rerun[k]), float(record[k]), abs_tol=1e-9)
        if isinstance(record[k], float)
        else rerun[k] == record[k]
        for k in keys
    )
    print(
        f"episode {args.index} ({args.policy}): target {episode.object_category}, "
        f"{len(house.rooms)} rooms, geodesic {episode.geodesic_distance_m:.1f} m; rerun "
        + ", ".join(f"{k} {rerun[k]}" for k in keys)
        + (
            " (matches the stored record)"
            if same
            else " (DIFFERS from the stored record: "
            + ", ".join(str(record[k]) for k in keys)
            + ")"
        )
    )

    polys = {r.id: (r.room_type, Polygon(r.polygon)) for r in house.rooms}

    def true_room(xy: Any) -> str:
        for rid, (kind, poly) in polys.items():
            if poly.contains(Point(float(xy[0]), float(xy[1]))):
                return f"{rid} {kind}"
        return "outside every room"

    goal = sorted(
        {
            f"{o.room_id} {polys[o.room_id][0]}"
            for o in house.objects
            if o.label == episode.object_category and o.room_id in polys
        }
    )
    print(
        f"ground truth, for analysis only: the {episode.object_category} stands in "
        f"{', '.join(goal) or 'no room'}; the start is in {true_room(episode.start_xy_yaw[:2])}"
    )
    for d in out.result.decisions:
        purpose = d.get("purpose")
        if purpose not in ("next_room", "early_stop"):
            continue
        for request, response in zip(
            d.get("requests") or [], d.get("responses") or [], strict=False
        ):
            parsed = response.get("parsed") or {}
            answer = parsed.get("final_answer", parsed.get("continue_exploring"))
            print(f"step {d['step']} {purpose}: answer {answer}")
            print(f"  {parsed.get('steps') or response.get('text', '')}")
            user = str(request.get("user", ""))
            scene = _scene_json(user)
            if scene is None:
                continue
            asked = re.search(r"^Room under consideration: (\d+)\.", user, re.MULTILINE)
            where = {int(v["viewpoint_idx"]): v["position"] for v in scene.get("viewpoints", [])}
            for room in scene["rooms"]:
                if asked is not None and int(room["room_idx"]) != int(asked.group(1)):
                    continue
                inside = sorted(
                    {true_room(where[v]) for v in room.get("viewpoints", []) if v in where}
                )
                print(f"  room {room['room_idx']}: viewpoints in {', '.join(inside) or '-'}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
