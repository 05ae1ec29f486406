"""``strive eval``: the same N episodes for every policy; episodes.jsonl, summary.json, plot."""

from __future__ import annotations

import argparse
import signal
import sys
from functools import partial
from typing import Any

from strive.cli._common import POLICIES, add_episode_options, add_vlm_options
from strive.core.defaults import SUCCESS_DISTANCE_M

__all__ = ["add_parser", "run"]


def add_parser(sub: Any) -> None:
    """Register the ``eval`` subcommand."""
    p = sub.add_parser(
        "eval",
        help="evaluate policies on many episodes (resumable)",
        description="Run the same episodes for every policy and write DIR/settings.json, "
        "DIR/episodes.jsonl (one record per episode, resumable), DIR/summary.json (rates "
        "with 95 % bootstrap intervals, paired tests) and DIR/summary.png.",
    )
    p.add_argument(
        "--houses",
        nargs="+",
        metavar="PATH",
        help="ProcTHOR .jsonl(.gz) or .json(.gz) files or folders of .jsonl(.gz) files "
        "(default: procedural houses); houses "
        "that the offline reasoner's statistics counted are never evaluated",
    )
    p.add_argument(
        "--episodes", type=int, default=20, metavar="N", help="episodes per policy (default 20)"
    )
    p.add_argument(
        "--policy",
        action="append",
        choices=POLICIES,
        dest="policies",
        help="policy to run; repeat for several (default: all three)",
    )
    p.add_argument(
        "--ablate",
        action="append",
        choices=("early_stop", "penalty", "verification", "room_selection"),
        default=[],
        help="also run STRIVE with this part switched off, as policy strive-no_<name> on the "
        "same episodes; repeat for several",
    )
    p.add_argument(
        "--difficulty",
        choices=("any", "hard"),
        default="hard",
        help="hard (default): houses with >= 4 rooms and a nearest goal >= 2 rooms away or "
        ">= 8 m; any: every reachable start",
    )
    p.add_argument(
        "--noise",
        choices=("ideal", "realistic"),
        default="realistic",
        help="realistic (default): actuation noise, odometry drift and depth noise "
        "(docs/noise.md); ideal: perfect motion, pose and depth",
    )
    p.add_argument(
        "--success-distance",
        type=float,
        default=SUCCESS_DISTANCE_M,
        metavar="M",
        help=f"success radius around the target in metres (default {SUCCESS_DISTANCE_M}); SPL's "
        "shortest path is measured to it",
    )
    p.add_argument(
        "--workers", type=int, default=1, metavar="K", help="parallel worker processes (default 1)"
    )
    p.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local processes (default) or Ray",
    )
    p.add_argument(
        "--ray-address", metavar="ADDR", help="Ray cluster address (default: start a local Ray)"
    )
    add_episode_options(
        p,
        seed_help="draws the episodes and seeds the bootstrap (default 0)",
        detector_help="simulated detector: realistic (default; misses, confusions, false "
        "positives, open-vocabulary labels) or perfect",
        steps_help="step budget per episode (default 500)",
    )
    add_vlm_options(
        p,
        base_url_help="API root of the VLM server; a server that cannot be reached fails the "
        "run at once",
    )
    p.add_argument(
        "--procedural-houses",
        type=int,
        default=8,
        metavar="N",
        help="number of procedural houses when --houses is not given (default 8)",
    )
    p.add_argument(
        "--procedural-rooms",
        default="6-10",
        metavar="MIN-MAX",
        help="room count of the procedural houses, drawn per house in MIN-MAX (2-25, default "
        "6-10); above 10 rooms a house is a large home or office along corridors",
    )
    p.add_argument(
        "--statistics",
        metavar="FILE",
        help="co-occurrence statistics of the offline reasoner (default: the shipped file, "
        "counted on the statistics split of the shared houses); the houses the file counted "
        "are never evaluated, and its hash is recorded (scripts/build_cooccurrence.py "
        "builds one)",
    )
    p.add_argument(
        "--reasoner-option",
        dest="reasoner_options",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="an offline reasoner parameter for this run (repeatable): room_cost_m, "
        "continue_threshold, accept_threshold, inner_hidden_share, context_weight (numbers) "
        "or evidence (labels|confidence); recorded in the settings",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="delete the results of an earlier run in DIR first (needed when the settings "
        "that change results differ)",
    )
    p.add_argument(
        "--out", required=True, metavar="DIR", help="output folder (a rerun resumes into it)"
    )


#: The options that are :class:`~strive.eval.EvalConfig` fields of the same name and value.
_SAME_NAMED = (
    "episodes",
    "detector",
    "noise",
    "difficulty",
    "seed",
    "workers",
    "backend",
    "ray_address",
    "vlm",
    "model",
    "base_url",
    "max_steps",
)


def room_range(text: str, name: str) -> tuple[int, int]:
    """``"MIN-MAX"`` (or ``"N"``) as ``(MIN, MAX)`` room counts of procedural houses.

    Raises
    ------
    InputError
        Not two integers with ``2 <= MIN <= MAX <= 25``.
    """
    from strive.core.errors import InputError

    lo, sep, hi = str(text).partition("-")
    try:
        a = int(lo)
        b = int(hi) if sep else a
    except ValueError:
        raise InputError(
            f"{name} must be MIN-MAX room counts such as 12-25; got {text!r}"
        ) from None
    if not 2 <= a <= b <= 25:
        raise InputError(f"{name} must satisfy 2 <= MIN <= MAX <= 25; got {text!r}")
    return a, b


def _terminate(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    """Run or resume the evaluation and print the summary table."""
    from strive.core.checks import check_int
    from strive.eval import EvalConfig, HouseSource, run_evaluation
    from strive.vlm import make_vlm
    from strive.vlm.clients import check_reachable
    from strive.vlm.offline import parse_reasoner_options
    from strive.vlm.stats import statistics_info

    policies = tuple(dict.fromkeys(args.policies)) if args.policies else POLICIES
    check_int(args.procedural_houses, "--procedural-houses", minimum=1)
    options = parse_reasoner_options(args.reasoner_options)
    factory = partial(make_vlm, statistics=args.statistics, reasoner_options=options)
    config = EvalConfig(
        **{name: getattr(args, name) for name in _SAME_NAMED},
        policies=policies,
        ablate=tuple(dict.fromkeys(args.ablate)),
        vlm_factory=factory,
        statistics=statistics_info(args.statistics),
        reasoner_options=tuple(options.items()),
        success_distance_m=args.success_distance,
    ).validate()
    if config.vlm != "offline" and config.base_url:
        # fail within seconds, before anything is written, when the server cannot be reached
        check_reachable(config.base_url, provider=config.vlm)
    source = HouseSource(
        paths=tuple(args.houses or ()),
        procedural_houses=args.procedural_houses,
        procedural_rooms=room_range(args.procedural_rooms, "--procedural-rooms"),
    )
    source.count()  # fail early on bad paths, before anything is written
    # SIGTERM ends the run like Ctrl-C: workers stopped, finished episodes kept
    signal.signal(signal.SIGTERM, _terminate)

    def note(text: str) -> None:
        sys.stderr.write(f"strive eval: {text}\n")

    summary = run_evaluation(source, config, args.out, overwrite=args.overwrite, log=note)
    rows = summary["policies"]
    width = max(10, *(len(n) for n in rows))
    sys.stdout.write(
        f"{'policy':<{width}} {'n':>4} {'SR':>6} {'SR 95% CI':>13} {'SPL':>6} {'SPL 95% CI':>13} "
        f"{'SoftSPL':>8} {'DTG':>6} {'rooms':>5} {'tokens':>8} {'s/ep':>6}\n"
    )
    for name, m in rows.items():
        sr_lo, sr_hi = m["success_rate_ci"]
        spl_lo, spl_hi = m["spl_ci"]
        sys.stdout.write(
            f"{name:<{width}} {m['episodes']:>4} {m['success_rate']:>6.3f} "
            f"{f'[{sr_lo:.2f}, {sr_hi:.2f}]':>13} {m['spl']:>6.3f} "
            f"{f'[{spl_lo:.2f}, {spl_hi:.2f}]':>13} {m['soft_spl']:>8.3f} {m['dtg_m']:>6.2f} "
            f"{m['room_decisions_per_episode']:>5.1f} {m['prompt_tokens_per_episode']:>8.0f} "
            f"{m['seconds_per_episode']:>6.1f}\n"
        )
    for pair, st in summary["paired"].items():
        lo, hi = st["spl_diff_ci"]
        sys.stdout.write(
            f"{pair}: SPL diff {st['spl_diff']:+.3f} [{lo:+.3f}, {hi:+.3f}], "
            f"McNemar p {st['mcnemar_p']:.3g} ({st['episodes']} episodes)\n"
        )
    return 0
