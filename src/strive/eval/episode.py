"""Run one ObjectNav episode in the built-in simulator and score it (DESIGN.md §6)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from strive.core.checks import check_option
from strive.eval.metrics import soft_spl, spl, success
from strive.policy import POLICIES, NavigationResult, Navigator, PolicyConfig, PolicyName
from strive.protocols import VLM
from strive.sim.detector import SIM_VOCABULARY, SimDetector
from strive.sim.episodes import Episode, GoalOracle
from strive.sim.house import House
from strive.sim.noise import NoiseConfig
from strive.sim.robot import SimRobot
from strive.sim.world import GroundTruthMap, ground_truth_map

__all__ = ["DETECTOR_PROFILES", "DetectorProfile", "EpisodeOutcome", "run_episode"]

DetectorProfile = Literal["perfect", "realistic"]
DETECTOR_PROFILES: tuple[DetectorProfile, ...] = ("perfect", "realistic")


@dataclass
class EpisodeOutcome:
    """An episode's metrics record plus the policy's full result (not serialised)."""

    record: dict[str, Any]
    result: NavigationResult
    trajectory_xy: list[tuple[float, float]]
    gt_map: GroundTruthMap
    navigator: Navigator


def run_episode(
    house: House,
    episode: Episode,
    *,
    policy: PolicyName,
    vlm: VLM | None,
    detector: DetectorProfile = "realistic",
    seed: int = 0,
    config: PolicyConfig | None = None,
    gt_map: GroundTruthMap | None = None,
    noise: NoiseConfig | None = None,
) -> EpisodeOutcome:
    """Run ``policy`` on ``episode`` and return its metrics.

    The policy sees only the robot's observations and the detector's output; the robot's
    ground truth (pose, path length) and the goal oracle are used for the metrics alone.

    Parameters
    ----------
    house : House
        The house of the episode.
    episode : Episode
        Start pose and target category.
    policy : {"strive", "viewpoint", "frontier"}
        Which policy runs.
    vlm : VLM or None
        The VLM (``None`` only for ``frontier``).
    detector : {"perfect", "realistic"}
        Simulated detector profile.
    seed : int
        Seeds the detector noise.
    config : PolicyConfig, optional
        Policy parameters (success distance, step budget ...).
    gt_map : GroundTruthMap, optional
        Reuse a ground-truth grid of ``house``.
    noise : NoiseConfig, optional
        Actuation, odometry and depth noise of the robot (:mod:`strive.sim.noise`; default
        none). Success and path length are judged on the true pose.

    Returns
    -------
    EpisodeOutcome
        ``record`` holds: house_file, house_index (line of the house in that file, from the
        episode or the ProcTHOR house id), episode_id, scene_id, policy, object_category, success, spl,
        soft_spl, dtg_m, geodesic_distance_m, start_room_hops, path_length_m, steps,
        called_stop, end_reason, collisions, vlm_calls, prompt_tokens, completion_tokens,
        seconds, fallbacks, room_decisions (next-room and early-stop decisions, fallbacks
        included), verifications, rejected_objects, odometry_error_m.

    Notes
    -----
    The shortest path ``l`` of SPL is the geodesic distance to the goal region of radius
    ``config.success_distance_m``, recomputed here when the episode was drawn with another
    radius; success allows half a map cell (:func:`strive.eval.metrics.success`).
    """
    check_option(policy, "policy", POLICIES)
    check_option(detector, "detector", DETECTOR_PROFILES)
    cfg = config if config is not None else PolicyConfig()
    gt = gt_map if gt_map is not None else ground_truth_map(house)
    rng = np.random.default_rng([seed, 1])
    x, y, yaw = episode.start_xy_yaw
    robot = SimRobot(
        house,
        start_xy=(x, y),
        start_yaw_rad=yaw,
        rng=np.random.default_rng([seed, 2]),
        gt_map=gt,
        noise=noise,
    )
    sim_detector = SimDetector(house, profile=detector, rng=rng)
    oracle = GoalOracle(
        house, gt, category=episode.object_category, success_distance_m=cfg.success_distance_m
    )
    t0 = time.perf_counter()
    nav = Navigator(
        robot,
        sim_detector,
        vlm if policy != "frontier" else None,
        target=episode.object_category,
        policy=policy,
        config=cfg,
        vocabulary=SIM_VOCABULARY,
    )
    result = nav.run()
    seconds = time.perf_counter() - t0
    truth = robot.truth
    final_xy = (truth.x, truth.y)
    dtg = oracle.distance_to_goal_m(final_xy)
    if abs(episode.success_distance_m - cfg.success_distance_m) < 1e-9:
        geo = float(episode.info["geodesic_distance"])
    else:
        geo = oracle.distance_to_goal_m((x, y))
    ok = success(
        called_stop=result.called_stop,
        distance_to_goal_m=dtg if math.isfinite(dtg) else math.inf,
        tolerance_m=0.5 * gt.spec.resolution_m,
    )
    bx, by, _ = robot.believed_xy_yaw
    purposes = [str(d.get("purpose", "")) for d in result.decisions]
    record: dict[str, Any] = {
        **_house_location(house, episode),
        "episode_id": episode.episode_id,
        "scene_id": episode.scene_id,
        "policy": policy,
        "object_category": episode.object_category,
        "detector": detector,
        "success": ok,
        "spl": spl(success=ok, shortest_path_m=geo, path_length_m=truth.path_length_m),
        "soft_spl": soft_spl(
            shortest_path_m=geo,
            path_length_m=truth.path_length_m,
            start_distance_m=geo,
            final_distance_m=dtg,
        ),
        "dtg_m": round(dtg, 3) if math.isfinite(dtg) else None,
        "geodesic_distance_m": round(geo, 3),
        "start_room_hops": _hops(episode.info.get("start_room_hops")),
        "success_distance_m": cfg.success_distance_m,
        "path_length_m": round(truth.path_length_m, 3),
        "steps": result.steps,
        "called_stop": result.called_stop,
        "end_reason": result.end_reason,
        "collisions": truth.collisions,
        "vlm_calls": result.vlm_calls,
        "prompt_tokens": result.prompt_tokens,
        "completion_tokens": result.completion_tokens,
        "fallbacks": sum(1 for d in result.decisions if d.get("fallback_used")),
        "room_decisions": sum(1 for p in purposes if p in ("next_room", "early_stop")),
        "verifications": sum(1 for p in purposes if p in ("verify", "reverify")),
        "odometry_error_m": round(math.hypot(bx - truth.x, by - truth.y), 3),
        "rejected_objects": len(result.rejected_objects),
        "seconds": round(seconds, 3),
    }
    trajectory = [(float(r["x"]), float(r["y"])) for r in result.log]
    trajectory.append(final_xy)
    return EpisodeOutcome(
        record=record, result=result, trajectory_xy=trajectory, gt_map=gt, navigator=nav
    )


def _house_location(house: House, episode: Episode) -> dict[str, Any]:
    """``house_file`` (base name, ``None`` for procedural houses) and ``house_index``."""
    from pathlib import Path

    from strive.sim.procthor import JSON_SUFFIXES, JSONL_SUFFIXES

    src = Path(house.source).name if house.source else ""
    house_file = src if src.endswith(JSONL_SUFFIXES + JSON_SUFFIXES) else None
    index = episode.house_index
    if index is None and house_file is not None and "#" in house.house_id:
        tail = house.house_id.rsplit("#", 1)[1]
        index = int(tail) if tail.isdigit() else None
    return {"house_file": house_file, "house_index": index}


def _hops(value: float | None) -> int | None:
    """Room hops as an int (``None`` when unknown or unreachable)."""
    if value is None or not math.isfinite(float(value)):
        return None
    return int(value)
