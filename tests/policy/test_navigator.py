"""End-to-end episodes of the policies in procedural houses."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest

from strive.core import InputError, ProtocolConformanceError
from strive.eval import run_episode
from strive.policy import Navigator, PolicyConfig
from strive.protocols import VLMRequest, VLMResponse
from strive.sim.detector import SimDetector
from strive.sim.episodes import generate_episodes
from strive.sim.procedural import generate_house
from strive.sim.robot import SimRobot
from strive.sim.world import ground_truth_map
from strive.vlm import OfflineReasoner

PURPOSES = {"next_room", "early_stop", "verify", "reverify", "viewpoint"}


@pytest.fixture(scope="module")
def scene() -> tuple[Any, Any, Any]:
    house = generate_house(n_rooms=4, rng=np.random.default_rng(5))
    gt = ground_truth_map(house)
    episodes = generate_episodes(house, rng=np.random.default_rng(1), gt_map=gt)
    assert episodes
    return house, gt, episodes[0]


def test_strive_episode_is_consistent(scene: tuple[Any, Any, Any]) -> None:
    house, gt, episode = scene
    out = run_episode(
        house,
        episode,
        policy="strive",
        vlm=OfflineReasoner(),
        detector="perfect",
        seed=3,
        config=PolicyConfig(max_steps=150),
        gt_map=gt,
    )
    rec, res = out.record, out.result
    assert res.steps <= 150
    assert len(res.log) == res.steps
    assert [r["step"] for r in res.log] == list(range(1, res.steps + 1))
    if res.called_stop:
        assert res.log[-1]["action"] == "stop"
        assert res.end_reason == "stop"
    assert {d["purpose"] for d in res.decisions} <= PURPOSES
    assert rec["vlm_calls"] == sum(d["calls"] for d in res.decisions)
    assert 0.0 <= rec["spl"] <= 1.0
    assert 0.0 <= rec["soft_spl"] <= 1.0
    assert rec["success"] == (res.called_stop and rec["dtg_m"] == 0.0)
    g = res.graph
    assert g.viewpoints
    assert any(v.visited for v in g.viewpoints)


def test_same_seed_same_episode(scene: tuple[Any, Any, Any]) -> None:
    house, gt, episode = scene
    runs = [
        run_episode(
            house,
            episode,
            policy="frontier",
            vlm=None,
            detector="realistic",
            seed=11,
            config=PolicyConfig(max_steps=60),
            gt_map=gt,
        )
        for _ in range(2)
    ]
    assert runs[0].result.log == runs[1].result.log
    a = {k: v for k, v in runs[0].record.items() if k != "seconds"}
    b = {k: v for k, v in runs[1].record.items() if k != "seconds"}
    assert a == b


class _RejectAll:
    """A VLM that rejects every target and otherwise defers to the offline reasoner."""

    def __init__(self) -> None:
        self.inner = OfflineReasoner()
        self.verifications: list[str] = []

    def complete(self, request: VLMRequest) -> VLMResponse:
        if request.purpose in ("verify", "reverify"):
            self.verifications.append(request.user)
            return VLMResponse(
                text='{"is_target": false, "reason": "a picture of one"}', model="reject-all"
            )
        return self.inner.complete(request)


def test_rejected_targets_stay_rejected(scene: tuple[Any, Any, Any]) -> None:
    house, gt, episode = scene
    x, y, yaw = episode.start_xy_yaw
    robot = SimRobot(house, start_xy=(x, y), start_yaw_rad=yaw, gt_map=gt)
    vlm = _RejectAll()
    nav = Navigator(
        robot,
        SimDetector(house, profile="perfect"),
        vlm,
        target=episode.object_category,
        config=PolicyConfig(max_steps=150, rejected_retry_gain=None),
    )
    res = nav.run()
    assert not res.called_stop
    verified = [d["choice"] for d in res.decisions if d["purpose"] == "verify"]
    assert all(c is False for c in verified)
    # each rejected node was asked about once and is never a candidate again
    assert len(res.rejected_objects) == len(set(res.rejected_objects)) == len(verified)
    for nid in res.rejected_objects:
        assert nav.builder.objects.node(nav.builder.objects.resolve(nid)).rejected
        assert nid not in nav.builder.objects.candidates(episode.object_category)


def test_bad_collaborators_are_named(scene: tuple[Any, Any, Any]) -> None:
    house, gt, episode = scene
    x, y, yaw = episode.start_xy_yaw
    robot = SimRobot(house, start_xy=(x, y), start_yaw_rad=yaw, gt_map=gt)
    with pytest.raises(
        ProtocolConformanceError, match="detector does not implement the Detector protocol"
    ):
        Navigator(robot, object(), OfflineReasoner(), target="bed")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="needs a vlm"):
        Navigator(robot, SimDetector(house), None, target="bed", policy="strive")
    with pytest.raises(InputError, match="policy must be one of"):
        Navigator(robot, SimDetector(house), OfflineReasoner(), target="bed", policy="random")  # type: ignore[arg-type]


def test_depth_contrast_tells_a_picture_from_an_object_in_front_of_a_wall() -> None:
    from strive.policy.target import depth_contrast

    mask = np.zeros((40, 40), dtype=bool)
    mask[15:25, 15:25] = True
    wall = np.full((40, 40), 3.0, dtype=np.float32)
    assert depth_contrast(wall, mask) == pytest.approx(0.0)
    standing = wall.copy()
    standing[mask] = 2.0
    assert depth_contrast(standing, mask) == pytest.approx(1.0)
    assert depth_contrast(np.zeros((40, 40), np.float32), mask) is None


class _RejectFirstLook:
    """A VLM that rejects the first look at every node and accepts the next one."""

    def __init__(self) -> None:
        self.inner = OfflineReasoner()
        self.asked: list[int] = []

    def complete(self, request: VLMRequest) -> VLMResponse:
        if request.purpose in ("verify", "reverify"):
            found = re.search(r'"object_idx":\s*(\d+)', request.user)
            assert found is not None
            nid = int(found.group(1))
            first = nid not in self.asked
            self.asked.append(nid)
            ok = "false" if first else "true"
            return VLMResponse(text=f'{{"is_target": {ok}, "reason": "look"}}', model="first-no")
        return self.inner.complete(request)


def test_a_rejected_target_found_again_gets_one_more_look(scene: tuple[Any, Any, Any]) -> None:
    house, gt, episode = scene
    x, y, yaw = episode.start_xy_yaw
    runs = {}
    for gain in (None, 0.05):
        robot = SimRobot(house, start_xy=(x, y), start_yaw_rad=yaw, gt_map=gt)
        vlm = _RejectFirstLook()
        nav = Navigator(
            robot,
            SimDetector(house, profile="realistic", rng=np.random.default_rng(4)),
            vlm,
            target=episode.object_category,
            config=PolicyConfig(max_steps=300, rejected_retry_gain=gain, reverify=False),
        )
        runs[gain] = (nav.run(), vlm)
    final, vlm = runs[None]
    assert not final.called_stop  # every first look says no, and a rejection is final
    assert len(vlm.asked) == len(set(vlm.asked))
    res, vlm = runs[0.05]
    assert res.called_stop
    assert res.end_reason == "stop"
    assert max(vlm.asked.count(n) for n in vlm.asked) == 2  # one more look, never a third
    assert res.target_object_id is not None
