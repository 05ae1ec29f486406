"""SimRobot: motion with collisions and no sliding, turns, stop, noise, observations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_helpers import box_house

from strive.core.errors import InputError
from strive.protocols import check_robot
from strive.sim.robot import ActuationNoise, SimObservation, SimRobot


def test_forward_and_turns() -> None:
    robot = SimRobot(box_house(), start_xy=(1.0, 2.0), start_yaw_rad=0.0)
    check_robot(robot)
    for _ in range(4):
        robot.act("move_forward")
    t = robot.truth
    assert (t.x, t.y) == pytest.approx((2.0, 2.0))
    assert t.path_length_m == pytest.approx(1.0)
    assert t.collisions == 0
    assert t.steps == 4
    for _ in range(3):
        robot.act("turn_left")
    assert robot.truth.yaw_rad == pytest.approx(math.pi / 2)
    robot.act("turn_right")
    assert robot.truth.yaw_rad == pytest.approx(math.pi / 3)


def test_blocked_step_stops_at_the_wall_without_sliding() -> None:
    yaw = math.radians(20)
    robot = SimRobot(box_house(6.0, 4.0), start_xy=(4.0, 1.0), start_yaw_rad=yaw)
    for _ in range(20):
        robot.act("move_forward")
    t = robot.truth
    assert t.collisions > 0
    assert t.x < 6.0 - 0.18
    assert t.x > 5.5
    # moved only along the heading
    assert math.atan2(t.y - 1.0, t.x - 4.0) == pytest.approx(yaw, abs=1e-9)
    assert t.path_length_m == pytest.approx(math.hypot(t.x - 4.0, t.y - 1.0))


def test_stop_ends_the_episode() -> None:
    robot = SimRobot(box_house(), start_xy=(1.0, 2.0), start_yaw_rad=0.0)
    robot.act("stop")
    robot.act("move_forward")
    assert robot.truth.stopped
    assert robot.truth.steps == 1
    assert robot.truth.x == 1.0


def test_actuation_noise_is_seeded() -> None:
    def run(seed: int) -> tuple[float, float, float]:
        r = SimRobot(
            box_house(),
            start_xy=(1.0, 2.0),
            start_yaw_rad=0.0,
            actuation_noise=ActuationNoise(),
            rng=np.random.default_rng(seed),
        )
        for a in ("move_forward", "turn_left", "move_forward", "move_forward"):
            r.act(a)  # type: ignore[arg-type]
        return (r.truth.x, r.truth.y, r.truth.yaw_rad)

    assert run(3) == run(3)
    assert run(3) != run(4)
    with pytest.raises(InputError, match="needs an rng"):
        SimRobot(
            box_house(), start_xy=(1.0, 2.0), start_yaw_rad=0.0, actuation_noise=ActuationNoise()
        )


def test_observation_pose_and_ids() -> None:
    robot = SimRobot(box_house(), start_xy=(1.0, 2.0), start_yaw_rad=0.5)
    obs = robot.observe()
    assert isinstance(obs, SimObservation)
    assert obs.camera2world.position == pytest.approx((1.0, 2.0, 0.88))
    assert obs.camera2world.camera_yaw_rad == pytest.approx(0.5)
    assert obs.instance_ids.shape == obs.depth.shape == (480, 640)
    assert robot.ground_truth.is_traversable((1.0, 2.0))
    assert robot.house.house_id == "box"


def test_bad_inputs() -> None:
    with pytest.raises(InputError, match="not traversable"):
        SimRobot(box_house(), start_xy=(0.05, 0.05), start_yaw_rad=0.0)
    robot = SimRobot(box_house(), start_xy=(1.0, 2.0), start_yaw_rad=0.0)
    with pytest.raises(InputError, match="action must be one of"):
        robot.act("jump")  # type: ignore[arg-type]
    obs = robot.observe()
    with pytest.raises(InputError, match="instance_ids must have shape"):
        SimObservation(
            rgb=obs.rgb,
            depth=obs.depth,
            camera2world=obs.camera2world,
            intrinsics=obs.intrinsics,
            instance_ids=np.zeros((2, 2), dtype=np.int32),
        )


HOUSE = None


def _house() -> object:
    global HOUSE
    if HOUSE is None:
        from strive.sim.procedural import generate_house

        HOUSE = generate_house(n_rooms=4, rng=np.random.default_rng(8))
    return HOUSE


@settings(max_examples=20)
@given(
    actions=st.lists(
        st.sampled_from(["move_forward", "move_forward", "turn_left", "turn_right"]),
        min_size=1,
        max_size=60,
    ),
    seed=st.integers(0, 1000),
    noisy=st.booleans(),
)
def test_random_walks_stay_traversable_and_never_slide(
    actions: list[str], seed: int, noisy: bool
) -> None:
    from strive.sim.world import ground_truth_map

    house = _house()
    gt = ground_truth_map(house)  # type: ignore[arg-type]
    cells = np.argwhere(gt.traversable)
    rng = np.random.default_rng(seed)
    c = cells[rng.integers(len(cells))]
    x0 = gt.spec.origin_xy[0] + (c[1] + 0.5) * gt.spec.resolution_m
    y0 = gt.spec.origin_xy[1] + (c[0] + 0.5) * gt.spec.resolution_m
    robot = SimRobot(
        house,  # type: ignore[arg-type]
        start_xy=(x0, y0),
        start_yaw_rad=float(rng.uniform(-math.pi, math.pi)),
        gt_map=gt,
        actuation_noise=ActuationNoise() if noisy else None,
        rng=rng if noisy else None,
    )
    path = 0.0
    for a in actions:
        before = robot.truth
        robot.act(a)  # type: ignore[arg-type]
        after = robot.truth
        assert gt.is_traversable((after.x, after.y))
        step = math.hypot(after.x - before.x, after.y - before.y)
        path += step
        if a == "move_forward" and step > 1e-9 and not noisy:
            heading = math.atan2(after.y - before.y, after.x - before.x)
            assert math.cos(heading - before.yaw_rad) == pytest.approx(1.0, abs=1e-9)
            assert step <= 0.25 + 1e-9
    assert robot.truth.path_length_m == pytest.approx(path)
    assert robot.truth.steps == len(actions)


def test_from_episode() -> None:
    from strive.sim.episodes import generate_episodes
    from strive.sim.procedural import generate_house

    house = generate_house(n_rooms=3, rng=np.random.default_rng(2))
    ep = generate_episodes(house, rng=np.random.default_rng(0))[0]
    robot = SimRobot.from_episode(house, ep)
    x, y, yaw = ep.start_xy_yaw
    assert (robot.truth.x, robot.truth.y, robot.truth.yaw_rad) == pytest.approx((x, y, yaw))
