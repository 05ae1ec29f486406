"""Rerun the episodes of a ``strive eval`` folder and score every VLM decision against the
house's ground truth.

Usage::

    python scripts/audit_decisions.py EVAL_DIR [--policy NAME] [--episodes N] [--workers K]
                                      [--json PATH] [--statistics FILE]

Each episode is drawn again from ``EVAL_DIR/settings.json`` (:func:`strive.eval.stored_episode`)
and rerun for ``--policy`` (default ``strive``); an episode whose rerun does not end as its
stored record did is counted and named. Then, with the simulator's ground truth, which the
policy and the VLM never see:

* **next room**: a room of the agent's layer *holds the target* when one of its viewpoints
  stands in a house room that holds a target instance. A decision is *informative* when its
  candidates include rooms that hold the target and rooms that do not; for those the script
  counts how often the VLM's choice holds the target, and how often the nearest candidate
  (the ``no_room_selection`` rule) does.
* **room moves**: how often the agent moved on to another room (a ``next_room`` goal,
  ``NavigationResult.goals``; in all and the median per episode) and how many of those moves
  asked the VLM; the others had one candidate room, so there was nothing to decide.
* **early stop**: how often the VLM left a room that holds the target, and how often it kept
  exploring one that does not.
* **verification**: a look is at a *true* target when the object (its node in the final
  graph, else the detection's box centre) lies within 1 m of a target instance's footprint;
  the script counts accepted and rejected looks of each kind.

Informative next-room decisions are where room selection can win or lose: a choice that
holds the target no more often than the nearest room cannot shorten paths.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import re
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from statistics import median
from typing import Any

#: A look is at a true target when the object lies this close to a target's footprint (m).
TRUE_TARGET_M = 1.0

_ROOM_Q = re.compile(r"^Room under consideration: (\d+)\.", re.MULTILINE)


def _json_line(text: str, needle: str) -> dict[str, Any] | None:
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("{") and needle in s:
            try:
                value = json.loads(s)
            except json.JSONDecodeError:
                continue
            if isinstance(value, dict):
                return value
    return None


def audit_episode(
    eval_dir: Path, index: int, policy: str, statistics: str | None = None
) -> dict[str, Any]:
    """Rerun one episode and score its decisions (module docstring); ``statistics`` is the
    file the run used (``strive eval --statistics``; ``None``: the shipped one)."""
    from shapely.geometry import Point, Polygon

    from strive.core.labels import canonical_label
    from strive.eval import stored_episode
    from strive.vlm import make_vlm
    from strive.vlm.stats import statistics_info

    stored = stored_episode(
        eval_dir,
        index,
        vlm_factory=functools.partial(make_vlm, statistics=statistics),
        statistics=statistics_info(statistics),
    )
    record = stored.records.get(policy)
    out = stored.run(policy)
    keys = ("success", "spl", "steps", "end_reason")
    same = record is not None and all(
        math.isclose(float(out.record[k]), float(record[k]), abs_tol=1e-9)
        if isinstance(record[k], float)
        else out.record[k] == record[k]
        for k in keys
    )
    house, gt = stored.house, stored.gt_map
    want = canonical_label(stored.episode.object_category)
    targets = [o for o in house.objects if canonical_label(o.label) == want]
    goal_rooms = {int(o.room_id) for o in targets}
    shapes = [Polygon(o.footprint()) for o in targets]

    def house_room(xy: Any) -> int:
        r, c = gt.cell_of(xy[:2])
        h, w = gt.room_ids.shape
        return int(gt.room_ids[r, c]) - 1 if 0 <= r < h and 0 <= c < w else -1

    nodes = {o.id: o for o in out.result.graph.objects}
    rows: list[dict[str, Any]] = []
    for d in out.result.decisions:
        purpose = d.get("purpose")
        for request, response in zip(
            d.get("requests") or [], d.get("responses") or [], strict=False
        ):
            parsed = response.get("parsed") or {}
            user = str(request.get("user", ""))
            if purpose in ("verify", "reverify"):
                det = _json_line(user, '"box_xyxy"')
                if det is None:
                    continue
                node = nodes.get(int(det.get("object_idx", -1)))
                xy = node.position[:2] if node is not None else det.get("position", [0, 0])[:2]
                near = min(
                    (s.distance(Point(float(xy[0]), float(xy[1]))) for s in shapes),
                    default=math.inf,
                )
                rows.append(
                    {
                        "kind": purpose,
                        "true_target": bool(near <= TRUE_TARGET_M),
                        "accepted": bool(parsed.get("is_target")),
                    }
                )
                continue
            if purpose not in ("next_room", "early_stop"):
                continue
            scene = _json_line(user, '"rooms"')
            if scene is None:
                continue
            where = {int(v["viewpoint_idx"]): v["position"] for v in scene.get("viewpoints", [])}
            holds = {
                int(r["room_idx"]): bool(
                    {house_room(where[v]) for v in r.get("viewpoints", []) if v in where}
                    & goal_rooms
                )
                for r in scene.get("rooms", [])
            }
            if purpose == "early_stop":
                asked = _ROOM_Q.search(user)
                if asked is None:
                    continue
                rows.append(
                    {
                        "kind": "early_stop",
                        "holds_target": holds.get(int(asked.group(1)), False),
                        "kept": bool(parsed.get("continue_exploring")),
                    }
                )
                continue
            partial = {
                int(r["room_idx"]): float(r.get("distance", math.inf))
                for r in scene.get("rooms", [])
                if not r.get("state")
            }
            if len(partial) < 2 or "final_answer" not in parsed:
                continue
            nearest = min(partial, key=lambda r: (partial[r], r))
            rows.append(
                {
                    "kind": "next_room",
                    "informative": len({holds[r] for r in partial}) == 2,
                    "chosen_holds": holds.get(int(parsed["final_answer"]), False),
                    "nearest_holds": holds[nearest],
                    "chosen_is_nearest": int(parsed["final_answer"]) == nearest,
                }
            )
    moves = sum(1 for g in out.result.goals if g["kind"] == "next_room")
    asked = sum(1 for d in out.result.decisions if d.get("purpose") == "next_room")
    return {
        "index": index,
        "reproduced": same,
        "record": out.record,
        "decisions": rows,
        "room_moves": moves,
        "room_moves_asked": asked,
    }


def summarize(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts over the audited episodes (module docstring)."""
    rows = [r for e in episodes for r in e["decisions"]]
    nxt = [r for r in rows if r["kind"] == "next_room"]
    info = [r for r in nxt if r["informative"]]
    stops = [r for r in rows if r["kind"] == "early_stop"]
    looks = Counter(
        (
            r["kind"],
            "true" if r["true_target"] else "false",
            "accepted" if r["accepted"] else "rejected",
        )
        for r in rows
        if r["kind"] in ("verify", "reverify")
    )
    return {
        "episodes": len(episodes),
        "not_reproduced": sorted(e["index"] for e in episodes if not e["reproduced"]),
        "next_room": {
            "decisions": len(nxt),
            "informative": len(info),
            "chosen_holds_target": sum(r["chosen_holds"] for r in info),
            "nearest_holds_target": sum(r["nearest_holds"] for r in info),
            "chose_nearest": sum(r["chosen_is_nearest"] for r in info),
        },
        "room_moves": {
            "moves": sum(e["room_moves"] for e in episodes),
            "asked": sum(e["room_moves_asked"] for e in episodes),
            "per_episode_median": median([e["room_moves"] for e in episodes]) if episodes else 0.0,
        },
        "early_stop": {
            "decisions": len(stops),
            "left_a_room_holding_target": sum(r["holds_target"] and not r["kept"] for r in stops),
            "kept_a_room_without_target": sum(r["kept"] and not r["holds_target"] for r in stops),
        },
        "verification": {" ".join(k): v for k, v in sorted(looks.items())},
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("eval_dir", type=Path)
    ap.add_argument("--policy", default="strive", help="run name (default strive)")
    ap.add_argument("--episodes", type=int, default=None, help="the first N episodes only")
    ap.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    ap.add_argument("--json", type=Path, default=None, help="write every scored decision here")
    ap.add_argument(
        "--statistics",
        default=None,
        help="the statistics file the run used (strive eval --statistics; default the shipped one)",
    )
    args = ap.parse_args(argv)

    from strive.eval import load_records

    records = load_records(args.eval_dir / "episodes.jsonl")
    indices = sorted(
        {int(r["index"]) for r in records if r.get("policy") == args.policy and "skipped" not in r}
    )
    if not indices:
        sys.stderr.write(f"{args.eval_dir}: no record of {args.policy}\n")
        return 2
    if args.episodes is not None:
        indices = indices[: max(args.episodes, 0)]
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            episodes = list(
                pool.map(
                    audit_episode,
                    [args.eval_dir] * len(indices),
                    indices,
                    [args.policy] * len(indices),
                    [args.statistics] * len(indices),
                )
            )
    else:
        episodes = [audit_episode(args.eval_dir, i, args.policy, args.statistics) for i in indices]
    summary = summarize(episodes)
    if args.json is not None:
        args.json.write_text(json.dumps({"summary": summary, "episodes": episodes}, indent=1))
    n = summary["next_room"]
    e = summary["early_stop"]
    print(f"{args.eval_dir} ({args.policy}): {summary['episodes']} episodes audited")
    if summary["not_reproduced"]:
        print(f"  NOT reproduced (rerun differs from the record): {summary['not_reproduced']}")
    print(
        f"  next room: {n['decisions']} decisions, {n['informative']} informative; the choice "
        f"holds the target in {n['chosen_holds_target']}, the nearest room in "
        f"{n['nearest_holds_target']} (the choice was the nearest in {n['chose_nearest']})"
    )
    m = summary["room_moves"]
    print(
        f"  room moves: {m['moves']}, of which {m['asked']} asked the VLM and "
        f"{m['moves'] - m['asked']} had one candidate room (or the policy does not ask); "
        f"median {m['per_episode_median']:.1f} per episode"
    )
    print(
        f"  early stop: {e['decisions']} decisions; left a room holding the target "
        f"{e['left_a_room_holding_target']}, kept exploring one without it "
        f"{e['kept_a_room_without_target']}"
    )
    looks = ", ".join(f"{k} {v}" for k, v in summary["verification"].items()) or "none"
    print(f"  verification looks: {looks}")
    return 1 if summary["not_reproduced"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
