"""SimDetector: perfect masks, vocabulary, realistic misses/confusions, seeding."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_helpers import box_house, obj

from strive.core.errors import InputError, InputTypeError
from strive.core.observation import Observation
from strive.protocols import check_detector
from strive.sim.detector import SIM_VOCABULARY, SimDetector
from strive.sim.robot import SimRobot


def _scene(distance_m: float, *extra: object) -> tuple[SimDetector, SimRobot]:
    chair = obj(1, "Chair", (1.0 + distance_m, 2.0, 0.44), (0.54, 0.48, 0.88), yaw_rad=math.pi)
    house = box_house(7.0, 4.0, objects=(chair, *extra))  # type: ignore[arg-type]
    robot = SimRobot(house, start_xy=(1.0, 2.0), start_yaw_rad=0.0)
    return SimDetector(house), robot


def test_perfect_profile_reports_exact_masks() -> None:
    det, robot = _scene(2.0)
    check_detector(det)
    obs = robot.observe()
    ids_before = obs.instance_ids.copy()
    dets = det.detect(obs, vocabulary=[])
    assert [d.label for d in dets] == ["chair"]
    assert dets[0].confidence == 1.0
    assert np.array_equal(dets[0].mask, obs.instance_ids == 1)
    assert np.array_equal(obs.instance_ids, ids_before)
    assert det.detect(obs, vocabulary=["bed"]) == []
    assert len(det.detect(obs, vocabulary=["chair", "bed"])) == 1
    assert "chair" in SIM_VOCABULARY
    assert "tv_monitor" in SIM_VOCABULARY


def test_min_pixels() -> None:
    det, robot = _scene(2.0)
    big = SimDetector(det.house, min_pixels=10**6)
    assert big.detect(robot.observe(), vocabulary=[]) == []


def test_needs_a_sim_observation() -> None:
    det, robot = _scene(2.0)
    o = robot.observe()
    plain = Observation(
        rgb=o.rgb, depth=o.depth, camera2world=o.camera2world, intrinsics=o.intrinsics
    )
    with pytest.raises(InputTypeError, match="needs a SimObservation"):
        det.detect(plain, vocabulary=[])


def test_profile_checks() -> None:
    det, _ = _scene(2.0)
    with pytest.raises(InputError, match="needs an rng"):
        SimDetector(det.house, profile="realistic")
    with pytest.raises(InputError, match="profile must be one of"):
        SimDetector(det.house, profile="noisy")  # type: ignore[arg-type]


def _rate(distance_m: float, n: int = 60) -> float:
    det, robot = _scene(distance_m)
    obs = robot.observe()
    real = SimDetector(det.house, profile="realistic", rng=np.random.default_rng(0))
    hits = sum(any(d.label == "chair" for d in real.detect(obs, vocabulary=[])) for _ in range(n))
    return hits / n


def test_realistic_detects_a_clear_target_most_frames() -> None:
    near, far = _rate(2.0), _rate(5.5)
    assert near >= 0.8
    assert far < near


def test_realistic_is_seeded_and_noisy() -> None:
    det, robot = _scene(3.0)
    obs = robot.observe()

    def run(seed: int) -> list[tuple[str, float]]:
        d = SimDetector(det.house, profile="realistic", rng=np.random.default_rng(seed))
        return [(x.label, x.confidence) for _ in range(20) for x in d.detect(obs, vocabulary=[])]

    a = run(1)
    assert a == run(1)
    assert a != run(2)
    assert all(0.05 <= c < 1.0 for _, c in a)


def test_painting_of_a_plant_is_a_false_positive() -> None:
    painting = obj(4, "Painting", (6.97, 2.0, 1.2), (0.04, 0.8, 0.6), yaw_rad=math.pi)
    det, robot = _scene(2.0, painting)
    obs = robot.observe()
    real = SimDetector(det.house, profile="realistic", rng=np.random.default_rng(0))
    labels = [d.label for _ in range(30) for d in real.detect(obs, vocabulary=["plant"])]
    assert labels
    assert set(labels) == {"plant"}
