"""Noise models: means and spreads of actuation, odometry and depth; the robot's belief."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_helpers import box_house, obj

from strive.core.errors import InputError
from strive.sim.noise import (
    NOISE_CONFIGS,
    ActuationModel,
    DepthModel,
    OdometryModel,
    apply_depth_noise,
    noise_config,
    noise_sha256,
)
from strive.sim.robot import SimRobot

N = 20_000


def test_forward_step_statistics_match_the_habitat_magnitudes() -> None:
    m = ActuationModel()
    rng = np.random.default_rng(0)
    s = np.array([m.forward(0.25, rng) for _ in range(N)])
    dist, lat, dyaw = s.T
    assert dist.mean() == pytest.approx(0.25 + 0.0085, abs=3e-4)
    assert dist.std() == pytest.approx(0.0035, rel=0.05)
    # a random side per step: zero mean, RMS sqrt(mean² + std²) of the habitat term
    assert lat.mean() == pytest.approx(0.0, abs=1e-3)
    assert np.sqrt((lat**2).mean()) == pytest.approx(math.hypot(0.021, 0.0115), rel=0.03)
    assert dyaw.mean() == pytest.approx(0.0, abs=1e-3)
    assert np.sqrt((dyaw**2).mean()) == pytest.approx(math.hypot(0.0155, 0.013), rel=0.03)
    assert (dist >= 0.05 * 0.25).all()


def test_turn_statistics() -> None:
    m = ActuationModel()
    rng = np.random.default_rng(1)
    turn = math.radians(30)
    s = np.array([m.turn(turn, rng) for _ in range(N)])
    assert s[:, 2].mean() == pytest.approx(turn + 0.0215, abs=3e-4)
    assert s[:, 2].std() == pytest.approx(0.0085, rel=0.05)
    right = np.array([m.turn(-turn, rng)[2] for _ in range(2000)])
    assert right.mean() == pytest.approx(-(turn + 0.0215), abs=1e-3)
    assert np.hypot(s[:, 0], s[:, 1]).mean() < 0.005


def test_odometry_error_is_zero_mean_and_proportional() -> None:
    m = OdometryModel()
    rng = np.random.default_rng(2)
    s = np.array([m.measure(0.25, 0.0, 0.0, rng) for _ in range(N)])
    assert s[:, 0].mean() == pytest.approx(0.25, abs=2e-4)
    assert s[:, 0].std() == pytest.approx(0.02 * 0.25, rel=0.05)
    assert s[:, 2].std() == pytest.approx(0.005 * 0.25, rel=0.05)
    t = np.array([m.measure(0.0, 0.0, 0.5, rng)[2] for _ in range(N)])
    assert t.std() == pytest.approx(0.01 * 0.5, rel=0.05)
    assert m.measure(0.0, 0.0, 0.0, rng) == (0.0, 0.0, 0.0)


def test_depth_noise_grows_with_range_and_is_quantised() -> None:
    model = DepthModel(edge_dropout=0.0, speckle_dropout=0.0)
    rng = np.random.default_rng(3)
    for z in (1.0, 3.0, 4.5):
        d = np.full((200, 200), z, dtype=np.float32)
        before = d.copy()
        out = apply_depth_noise(d, None, model=model, rng=rng)
        assert np.array_equal(d, before)  # input untouched
        err = out[out > 0] - z
        assert abs(err.mean()) < 0.15 * model.sigma_m(z) + 1e-3
        # quantisation adds step²/12 of variance
        step = max(model.quantum_m, model.quantisation_per_m * z * z)
        expected = math.sqrt(model.sigma_m(z) ** 2 + step**2 / 12)
        assert err.std() == pytest.approx(expected, rel=0.1)
        q = out[out > 0] / np.float32(step)
        assert np.allclose(q, np.round(q), atol=1e-2)  # on the quantisation grid
    assert model.sigma_m(4.0) > 10 * model.sigma_m(1.0) / 2


def test_depth_dropout_at_edges_speckle_and_dark_surfaces() -> None:
    model = DepthModel()
    rng = np.random.default_rng(4)
    d = np.full((100, 100), 2.0, dtype=np.float32)
    d[:, 50:] = 4.0  # a depth edge at column 50
    d[:10, :10] = 0.0  # missing stays missing
    ids = np.zeros((100, 100), dtype=np.int32)
    ids[60:, :40] = 7
    outs = [
        apply_depth_noise(d, ids, model=model, dark_ids=frozenset({7}), rng=rng) for _ in range(200)
    ]
    miss = np.mean([o == 0 for o in outs], axis=0)
    assert miss[:10, :10].min() == 1.0
    assert miss[20:50, 49:51].mean() == pytest.approx(0.5 + 0.01 * 0.5, abs=0.05)
    assert miss[20:50, 20:40].mean() == pytest.approx(0.01, abs=0.005)
    dark = np.mean([(o[60:, :40] == 0).all() for o in outs])
    assert dark == pytest.approx(0.6, abs=0.1)


def test_depth_noise_of_a_strided_view_equals_that_of_its_copy() -> None:
    # The input may be any float array view (a transposed or cropped image): same draws, same
    # result, the input untouched.
    base = np.random.default_rng(1).uniform(0.5, 6.0, size=(80, 120)).astype(np.float32)
    base[5:15, 20:30] = 0.0
    view = base.T[::2]
    before = view.copy()
    a = apply_depth_noise(view, None, model=DepthModel(), rng=np.random.default_rng(9))
    b = apply_depth_noise(view.copy(), None, model=DepthModel(), rng=np.random.default_rng(9))
    assert np.array_equal(a.view(np.uint32), b.view(np.uint32))
    assert np.array_equal(view, before)
    assert a.dtype == np.float32
    assert a.shape == view.shape


def _house():
    bed = obj(1, "Bed", (5.0, 2.0, 0.3), (1.4, 2.0, 0.6))
    return box_house(8.0, 4.0, objects=(bed,))


def test_robot_believes_a_drifting_pose_and_truth_stays_for_metrics() -> None:
    house = _house()
    cfg = NOISE_CONFIGS["realistic"]
    errors = []
    for seed in range(10):
        r = SimRobot(
            house,
            start_xy=(1.0, 2.0),
            start_yaw_rad=0.0,
            noise=cfg,
            rng=np.random.default_rng(seed),
        )
        for i in range(24):
            r.act("turn_left" if i % 4 == 3 else "move_forward")
            r.act("turn_right" if i % 4 == 3 else "move_forward")
        t = r.truth
        bx, by, _ = r.believed_xy_yaw
        errors.append(math.hypot(bx - t.x, by - t.y))
        obs = r.observe()
        assert obs.camera2world.position[0] == pytest.approx(bx)
        assert t.path_length_m > 0
    assert 0.005 < float(np.mean(errors)) < 0.5


def test_ideal_noise_is_the_noise_free_robot() -> None:
    house = _house()
    a = SimRobot(house, start_xy=(1.0, 2.0), start_yaw_rad=0.1)
    b = SimRobot(
        house,
        start_xy=(1.0, 2.0),
        start_yaw_rad=0.1,
        noise=noise_config("ideal"),
        rng=np.random.default_rng(0),
    )
    for act in ("move_forward", "turn_left", "move_forward", "move_forward", "turn_right"):
        a.act(act)  # type: ignore[arg-type]
        b.act(act)  # type: ignore[arg-type]
    assert a.truth == b.truth
    assert np.array_equal(a.observe().depth, b.observe().depth)
    assert b.believed_xy_yaw == (a.truth.x, a.truth.y, a.truth.yaw_rad)


def test_noise_needs_an_rng_and_the_hash_is_stable() -> None:
    with pytest.raises(InputError, match="noise needs an rng"):
        SimRobot(_house(), start_xy=(1.0, 2.0), start_yaw_rad=0.0, noise=NOISE_CONFIGS["realistic"])
    with pytest.raises(InputError, match="noise must be one of 'ideal', 'realistic'"):
        noise_config("loud")  # type: ignore[arg-type]
    h = noise_sha256()
    assert len(h) == 64
    assert h == noise_sha256()
