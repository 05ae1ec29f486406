"""Whole episodes on shared ProcTHOR houses with explicit settings: the privileged-information
guard, the second look inside the loop, the ablation switches and a pinned SR/SPL regression.

Every episode here is built in the test (house, start, target), not drawn by the sampler, and
runs with ``detector="perfect"``, a noise-free robot, the offline reasoner and seed 0.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import pytest

from strive.core import Observation
from strive.eval import run_episode
from strive.policy import Navigator, PolicyConfig
from strive.protocols import Action
from strive.sim.detector import SIM_VOCABULARY, SimDetector
from strive.sim.episodes import (
    Episode,
    GoalOracle,
    world_to_habitat_position,
    yaw_to_habitat_rotation,
)
from strive.sim.house import House
from strive.sim.procthor import load_procthor_houses
from strive.sim.robot import SimRobot
from strive.sim.world import GroundTruthMap, ground_truth_map
from strive.vlm import OfflineReasoner

HOUSES = "procthor-2to3rooms.jsonl.gz"

#: (house index, start x, start y, category) — starts in the last room of each house.
EPISODES = [
    (0, 3.73, 6.32, "bed"),
    (1, 6.02, 2.82, "bed"),
    (2, 3.38, 7.22, "bed"),
    (3, 3.42, 6.39, "bed"),
]


@pytest.fixture(scope="module")
def houses(procthor_dir: Path) -> dict[int, tuple[House, GroundTruthMap]]:
    idx = sorted({e[0] for e in EPISODES})
    loaded = load_procthor_houses(procthor_dir / "houses" / HOUSES, indices=idx)
    return {i: (h, ground_truth_map(h)) for i, h in zip(idx, loaded, strict=True)}


def _episode(house: House, gt: GroundTruthMap, x: float, y: float, category: str) -> Episode:
    geo = GoalOracle(house, gt, category=category).distance_to_goal_m((x, y))
    assert math.isfinite(geo)
    return Episode(
        episode_id=f"{house.house_id}:{category}",
        scene_id=house.house_id,
        start_position=world_to_habitat_position((x, y, 0.0)),
        start_rotation=yaw_to_habitat_rotation(0.0),
        object_category=category,
        info={"geodesic_distance": geo},
    )


class ObserveActOnly:
    """A robot that is nothing but ``observe`` and ``act``: any other attribute access fails,
    so an episode that finishes proves the policy used no privileged information."""

    __slots__ = ("_act", "_observe")

    def __init__(self, robot: SimRobot) -> None:
        object.__setattr__(self, "_observe", robot.observe)
        object.__setattr__(self, "_act", robot.act)

    def observe(self) -> Observation:
        return self._observe()  # type: ignore[no-any-return]

    def act(self, action: Action) -> None:
        self._act(action)

    def __getattr__(self, name: str) -> Any:
        raise AssertionError(f"the policy reached for robot.{name}")


def test_a_robot_with_only_observe_and_act_runs_a_full_episode(
    houses: dict[int, tuple[House, GroundTruthMap]],
) -> None:
    house, gt = houses[3]
    sim = SimRobot(house, start_xy=(3.42, 6.39), start_yaw_rad=0.0, gt_map=gt)
    nav = Navigator(
        ObserveActOnly(sim),
        SimDetector(house, profile="perfect"),
        OfflineReasoner(),
        target="Bed",  # any synonym or case: canonicalised once
        config=PolicyConfig(max_steps=200),
        vocabulary=SIM_VOCABULARY,
    )
    res = nav.run()
    assert nav.target == "bed"
    assert res.called_stop
    assert res.end_reason == "stop"
    assert res.steps == len(res.log) == sim.truth.steps


def test_the_second_look_happens_inside_the_loop_after_moving(
    houses: dict[int, tuple[House, GroundTruthMap]],
) -> None:
    house, gt = houses[0]
    out = run_episode(
        house,
        _episode(house, gt, 3.73, 6.32, "bed"),
        policy="strive",
        vlm=OfflineReasoner(),
        detector="perfect",
        seed=0,
        # act on the first sighting: the far first look this start gives is what needs a
        # second one (with two views the first look is already a good one)
        config=PolicyConfig(max_steps=300, min_target_views=1),
        gt_map=gt,
    )
    res = out.result
    purposes = [d["purpose"] for d in res.decisions]
    assert "verify" in purposes
    assert "reverify" in purposes
    first = next(d for d in res.decisions if d["purpose"] == "verify")
    second = next(d for d in res.decisions if d["purpose"] == "reverify")
    assert second["step"] > first["step"]  # the agent moved to the better view in between
    between = res.log[first["step"] : second["step"]]
    assert any(r["action"] == "move_forward" for r in between)
    assert res.called_stop
    assert res.target_object_id is not None


def test_verification_switch_off_never_asks_to_verify(
    houses: dict[int, tuple[House, GroundTruthMap]],
) -> None:
    house, gt = houses[0]
    out = run_episode(
        house,
        _episode(house, gt, 3.73, 6.32, "bed"),
        policy="strive",
        vlm=OfflineReasoner(),
        detector="perfect",
        seed=0,
        config=PolicyConfig(max_steps=300, verify=False),
        gt_map=gt,
    )
    purposes = {d["purpose"] for d in out.result.decisions}
    assert purposes.isdisjoint({"verify", "reverify"})
    assert out.result.called_stop


# Pinned regression. Regenerate after an intended policy change with
#   PYTHONPATH=src python -m pytest tests/policy/test_episodes.py -k pinned -s
# and copy the printed table here (explain the change in the commit message).
PINNED: dict[str, list[tuple[bool, float]]] = {
    # episode 0 moved (0.2179 -> 0.2272, 0.2442 -> 0.3588) with the room layer of issue #13
    # issue #16: targets need two views before they are acted on (min_target_views) and the
    # policy re-asks the planner on every map (episodes 1, 2 of strive; 0 of frontier moved)
    "strive": [(True, 0.2272), (True, 0.3246), (True, 0.3123), (True, 0.8558)],
    "frontier": [(True, 0.365), (True, 0.8996), (True, 0.3611), (True, 0.8558)],
}


@pytest.mark.parametrize("policy", ["strive", "frontier"])
def test_pinned_success_and_spl_on_fixed_episodes(
    houses: dict[int, tuple[House, GroundTruthMap]], policy: str
) -> None:
    got = []
    goal_counts: list[int] = []
    for hi, x, y, category in EPISODES:
        house, gt = houses[hi]
        out = run_episode(
            house,
            _episode(house, gt, x, y, category),
            policy=policy,  # type: ignore[arg-type]
            vlm=OfflineReasoner() if policy != "frontier" else None,
            detector="perfect",
            seed=0,
            config=PolicyConfig(max_steps=300),
            gt_map=gt,
        )
        got.append((bool(out.record["success"]), round(float(out.record["spl"]), 4)))
        decisions = out.result.decisions
        for d in decisions:
            assert {"step", "purpose", "choice", "fallback_used", "reason"} <= set(d)
        asked = [
            int(re.search(r"Room under consideration: (\d+)", d["requests"][0]["user"])[1])  # type: ignore[index]
            for d in decisions
            if d["purpose"] == "early_stop"
        ]
        assert len(asked) == len(set(asked))  # one early-stop query per room at most
        goals = out.result.goals
        goal_counts.append(len(goals))
        assert [g["step"] for g in goals] == sorted(g["step"] for g in goals)
        # every next-room decision moved the agent on to another room
        moves = {g["step"] for g in goals if g["kind"] == "next_room"}
        assert {d["step"] for d in decisions if d["purpose"] == "next_room"} <= moves
        if policy == "frontier":
            assert decisions == []
    print(policy, got)
    assert got == PINNED[policy]
    assert sum(goal_counts) > 0  # the goal log is kept (one episode sees its target at once)
