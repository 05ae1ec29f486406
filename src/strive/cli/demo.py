"""``strive demo``: one ObjectNav episode with the STRIVE policy in the built-in simulator.

Writes ``DIR/episode.json`` (metrics and per-step log), ``DIR/map.png`` (map, rooms,
viewpoints, objects, frontiers, trajectory, the decisions as sentences), ``DIR/prompts.jsonl``
(every VLM prompt and reply) and, with ``--replay``, ``DIR/replay.gif``. Without ``--houses``
it uses a procedurally generated house.

Output contract: one summary line on stdout (one JSON object with ``--json``), whether or not
stdout is a terminal; warnings go to stderr.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from strive.cli._common import POLICIES, add_episode_options, add_vlm_options, staged_output

__all__ = ["add_parser", "draw_episode_map", "episode_decisions", "run", "write_episode_replay"]

logger = logging.getLogger(__name__)

#: The targets the built-in simulator places (HM3D ObjectNav categories).
_SIM_TARGETS = ("bed", "chair", "plant", "sofa", "toilet", "tv_monitor")


def add_parser(sub: Any) -> None:
    """Register the ``demo`` subcommand."""
    p = sub.add_parser(
        "demo",
        help="run one episode and write episode.json, map.png, prompts.jsonl",
        description="Run one ObjectNav episode in the built-in simulator and write "
        "episode.json, map.png and prompts.jsonl (and replay.gif with --replay) into --out.",
    )
    p.add_argument(
        "--houses",
        metavar="PATH",
        help="ProcTHOR .jsonl(.gz) or .json(.gz) file, or a folder of .jsonl(.gz) files "
        "(default: a procedural house)",
    )
    p.add_argument(
        "--house-index",
        type=int,
        default=None,
        metavar="N",
        help="house number in --houses, from 0 (default 0; needs --houses)",
    )
    p.add_argument(
        "--target",
        metavar="CAT",
        help=f"target category: {', '.join(_SIM_TARGETS)}, or a synonym in any case "
        "(Toilet, couch, TV); default: drawn by the seed",
    )
    add_episode_options(
        p,
        seed_help="seed of house, episode and detector noise (default 0)",
        detector_help="simulated detector: perfect (ground truth) or realistic (misses, false "
        "positives, noisy scores); default realistic",
        steps_help="step budget of the episode (default 500)",
    )
    add_vlm_options(p, base_url_help="VLM server base URL (OpenAI-compatible or Gemini)")
    p.add_argument(
        "--policy",
        choices=POLICIES,
        default="strive",
        help="strive (two-stage room then frontier policy), viewpoint (VLM picks viewpoints) "
        "or frontier (nearest frontier, no VLM); default strive",
    )
    p.add_argument(
        "--replay",
        action="store_true",
        help="also write replay.gif: the map, rooms and path every few steps, with the "
        "decision of the moment as caption",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (metrics and written files) instead of the summary line",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (required)")
    from strive.record.sim import add_record_options

    add_record_options(p)


def _load_house(args: argparse.Namespace) -> Any:
    from strive.core.errors import InputError

    if args.houses is None:
        from strive.sim.procedural import generate_house

        rng = np.random.default_rng([args.seed, 11])
        return generate_house(n_rooms=int(rng.integers(4, 8)), rng=rng)
    from strive.sim.procthor import count_procthor_houses, load_procthor_houses

    index = 0 if args.house_index is None else args.house_index
    n = count_procthor_houses(args.houses)
    if not 0 <= index < n:
        raise InputError(f"--house-index must be in [0, {n - 1}] for {args.houses}; got {index}")
    return load_procthor_houses(args.houses, indices=[index])[0]


def _check_args(args: argparse.Namespace) -> str | None:
    """Validate the options; the canonical target (or None)."""
    from strive.core.errors import InputError
    from strive.core.labels import check_target

    if args.house_index is not None and args.houses is None:
        raise InputError(
            "--house-index needs --houses (a ProcTHOR file or folder); without --houses the "
            "demo uses a procedural house, chosen by --seed"
        )
    if args.max_steps < 1:
        raise InputError(f"--max-steps must be >= 1; got {args.max_steps}")
    if args.houses is not None and not Path(args.houses).exists():
        raise InputError(f"--houses {args.houses}: no such file or folder")
    if args.target is None:
        return None
    target = check_target(args.target, parameter="--target")
    if target not in _SIM_TARGETS:
        raise InputError(
            f"--target {args.target!r} names {target!r}, which the built-in simulator does not "
            f"place; it has {', '.join(_SIM_TARGETS)}"
        )
    return target


def run(args: argparse.Namespace) -> int:
    """Run the demo episode."""
    from strive.core.errors import InputError
    from strive.eval.episode import run_episode
    from strive.policy import PolicyConfig
    from strive.sim.episodes import generate_episodes
    from strive.sim.world import ground_truth_map
    from strive.vlm import make_vlm

    target = _check_args(args)
    house = _load_house(args)
    gt = ground_truth_map(house)
    episodes = generate_episodes(
        house, rng=np.random.default_rng([args.seed, 12]), per_category=1, gt_map=gt
    )
    if target is not None:
        episodes = [e for e in episodes if e.object_category == target]
    if not episodes:
        present = sorted(
            {
                e.object_category
                for e in generate_episodes(house, rng=np.random.default_rng(0), gt_map=gt)
            }
        )
        raise InputError(
            f"house {house.house_id} has no reachable {target or 'target'}; it has: "
            f"{', '.join(present) or 'none'}"
        )
    episode = episodes[int(np.random.default_rng([args.seed, 13]).integers(len(episodes)))]
    vlm = make_vlm(args.vlm, model=args.model, base_url=args.base_url)
    outcome = run_episode(
        house,
        episode,
        policy=args.policy,
        vlm=vlm,
        detector=args.detector,
        seed=args.seed,
        config=PolicyConfig(max_steps=args.max_steps),
        gt_map=gt,
    )
    from strive import __version__

    written = ["episode.json", "prompts.jsonl"]
    with staged_output(args.out) as tmp:
        result = outcome.result
        episode_doc = {
            "metrics": outcome.record,
            "episode": episode.model_dump(mode="json"),
            "house": {
                "house_id": house.house_id,
                "source": house.source,
                "rooms": len(house.rooms),
            },
            "config": {
                "seed": args.seed,
                "detector": args.detector,
                "vlm": args.vlm,
                "model": getattr(vlm, "model", args.model),
                "base_url": args.base_url,
                "policy": args.policy,
                "max_steps": args.max_steps,
                "version": __version__,
            },
            "decisions": episode_decisions(result.decisions),
            "log": result.log,
        }
        (tmp / "episode.json").write_text(json.dumps(episode_doc, indent=1), encoding="utf-8")
        with (tmp / "prompts.jsonl").open("w", encoding="utf-8") as fh:
            for d in result.decisions:
                fh.write(json.dumps(d, sort_keys=True) + "\n")
        if _pictures(tmp, outcome, house, episode, replay=args.replay):
            written.append("map.png")
            if args.replay:
                written.append("replay.gif")
    from strive.record.sim import record_demo

    record_demo(args, house=house, episode=episode, outcome=outcome)
    m = outcome.record
    if args.json:
        doc = {"out": str(args.out), "files": sorted(written), "metrics": m}
        sys.stdout.write(json.dumps(doc, sort_keys=True) + "\n")
    else:
        sys.stdout.write(
            f"{episode.object_category}: {'SUCCESS' if m['success'] else 'failure'} "
            f"(steps {m['steps']}, SPL {m['spl']:.2f}, DTG {m['dtg_m']} m, "
            f"VLM calls {m['vlm_calls']}) -> {args.out}\n"
        )
    return 0


def episode_decisions(decisions: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The decision summaries stored in ``episode.json`` (no prompts or replies)."""
    keys = (
        "step",
        "purpose",
        "choice",
        "room_id",
        "object_id",
        "fallback_used",
        "repaired",
        "reason",
        "calls",
    )
    return [{k: d.get(k) for k in keys} for d in decisions]


def _pictures(tmp: Path, outcome: Any, house: Any, episode: Any, *, replay: bool) -> bool:
    """Write map.png (and replay.gif); False when matplotlib is missing (a warning)."""
    from strive.core.errors import MissingDependencyError

    try:
        draw_episode_map(tmp / "map.png", outcome, house, episode)
        if replay:
            write_episode_replay(tmp / "replay.gif", outcome, house, episode)
    except MissingDependencyError as exc:
        logger.warning("%s; map.png%s not written", exc, " and replay.gif" if replay else "")
        return False
    return True


def _goals_xy(house: Any, episode: Any) -> list[tuple[float, float]]:
    goal_ids = set(episode.goal_instance_ids)
    return [
        (float(o.center[0]), float(o.center[1])) for o in house.objects if o.instance_id in goal_ids
    ]


def _title(outcome: Any, house: Any, episode: Any) -> str:
    m = outcome.record
    return (
        f"{house.house_id}: find the {episode.object_category} — "
        f"{'success' if m['success'] else 'failure'}, {m['steps']} steps, SPL {m['spl']:.2f}"
    )


def draw_episode_map(path: Path, outcome: Any, house: Any, episode: Any) -> Path:
    """The episode's ``map.png``: the final map, with the rooms of the refresh the room
    decisions were made on (resampled onto the grown map) and the decisions as sentences.

    The tint shows the segmentation of the latest refresh at or before the last next-room or
    early-stop decision, so every room the notes name carries its tint and its ``room_idx``.
    A room an earlier decision named that this segmentation no longer holds is outlined
    (dashed) from the refresh of that decision. The PNG's text chunks hold the decision list
    (``strive:decisions``, :func:`strive.viz.decision_key`) and the episode (``strive:episode``:
    house, episode id, target, steps, success).
    """
    from strive import __version__
    from strive.policy import refresh_of_step
    from strive.viz import decision_key, decision_lines, draw_scene_map, rooms_named

    nav = outcome.navigator
    m = nav.builder.map
    result = outcome.result
    decisions = result.decisions
    refreshes = nav.refreshes
    graph = result.graph
    room_labels = room_spec = None
    caption = ""
    earlier: list[tuple[int, Any, Any]] = []
    room_decisions = [d for d in decisions if d.get("purpose") in ("next_room", "early_stop")]
    shown = None
    if room_decisions:
        shown = refresh_of_step(refreshes, int(room_decisions[-1]["step"]))
        if shown is not None:
            caption = f"as segmented at step {shown.step}, when the last room decision was made"
    if shown is None and refreshes:
        shown = refreshes[-1]
        caption = f"as segmented at the last refresh (step {shown.step})"
    if shown is not None:
        room_labels, room_spec = shown.room_labels, shown.spec
        graph = graph.model_copy(update={"rooms": shown.graph.rooms, "room_viewpoint_edges": ()})
        present = {int(v) for v in np.unique(room_labels) if v > 0}
        for rid in sorted(rooms_named(decisions) - present):
            last = [d for d in room_decisions if rid in rooms_named([d])][-1]
            then = refresh_of_step(refreshes, int(last["step"]))
            if then is not None and (then.room_labels == rid).any():
                earlier.append((rid, then.room_labels == rid, then.spec))
    target = episode.object_category
    objects = nav.builder.objects
    names = {
        objects.resolve(int(d["object_id"])): f"object {d['object_id']}"
        for d in decisions
        if d.get("object_id") is not None
    }
    viewpoints = {
        int(d["choice"]): f"viewpoint {d['choice']}"
        for d in decisions
        if d.get("purpose") == "viewpoint" and not isinstance(d.get("choice"), bool)
    }
    return draw_scene_map(
        path,
        spec=m.spec,
        free=m.free,
        obstacle=m.obstacle,
        graph=graph,
        room_labels=room_labels,
        room_spec=room_spec,
        earlier_rooms=earlier,
        rooms_caption=caption,
        frontier=m.frontier,
        trajectory_xy=outcome.trajectory_xy,
        goals_xy=_goals_xy(house, episode),
        highlight_objects=[result.target_object_id] if result.target_object_id is not None else [],
        object_names=names,
        viewpoint_names=viewpoints,
        notes=decision_lines(decisions, target=target, max_lines=14) or ["no VLM decisions"],
        title=_title(outcome, house, episode),
        metadata={
            "Software": f"strive {__version__}",
            "strive:decisions": json.dumps(decision_key(decisions), sort_keys=True),
            "strive:episode": json.dumps(
                {
                    "house_id": house.house_id,
                    "episode_id": episode.episode_id,
                    "target": target,
                    "steps": outcome.record["steps"],
                    "success": outcome.record["success"],
                },
                sort_keys=True,
            ),
        },
    )


def write_episode_replay(
    path: Path, outcome: Any, house: Any, episode: Any, *, max_frames: int = 60
) -> Path:
    """The episode's ``replay.gif``: one frame every few steps (and at every decision), each
    with the map and scene graph of the latest refresh, the path so far and the decision of
    the moment as caption."""
    from strive.policy import refresh_of_step
    from strive.viz import ReplayFrame, decision_lines, resample_to_grid, write_replay_gif

    result = outcome.result
    refreshes = outcome.navigator.refreshes
    total = int(result.steps)
    stride = max(1, math.ceil(total / max(max_frames - 1, 1)))
    steps = set(range(0, total + 1, stride)) | {total}
    steps |= {int(d["step"]) for d in result.decisions}
    target = episode.object_category
    traj = list(outcome.trajectory_xy)
    frames = []
    final_map = outcome.navigator.builder.map
    for t in sorted(steps):
        ref = refresh_of_step(refreshes, t)
        if ref is None:
            continue
        spec, free, obstacle, frontier = ref.spec, ref.free, ref.obstacle, ref.frontier
        labels = ref.room_labels
        if t == total:  # the map as it ended, with the rooms of the latest refresh
            spec, free, obstacle = final_map.spec, final_map.free, final_map.obstacle
            frontier = final_map.frontier
            labels = resample_to_grid(ref.room_labels, ref.spec, spec)
        said = [d for d in result.decisions if int(d["step"]) <= t]
        lines = decision_lines(said, target=target)
        caption = f"latest decision, {lines[-1]}" if lines else "looking around and mapping"
        if t == total:
            m = outcome.record
            caption = (
                f"{caption}. End: {'STOP at the ' + target if result.called_stop else result.end_reason}"
                f" ({'success' if m['success'] else 'failure'})"
            )
        frames.append(
            ReplayFrame(
                step=t,
                spec=spec,
                free=free,
                obstacle=obstacle,
                frontier=frontier,
                room_labels=labels,
                graph=ref.graph,
                trajectory_xy=traj[: t + 1],
                caption=caption,
            )
        )
    return write_replay_gif(
        path,
        frames,
        goals_xy=_goals_xy(house, episode),
        highlight_objects=[result.target_object_id]
        if result.called_stop and result.target_object_id is not None
        else [],
        title=f"{house.house_id}: find the {target}",
    )
