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
    PixelNoise,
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


@pytest.mark.parametrize("bank_frames", [0, 4])
def test_depth_noise_grows_with_range_and_is_quantised(bank_frames: int) -> None:
    model = DepthModel(edge_dropout=0.0, speckle_dropout=0.0)
    rng = np.random.default_rng(3)
    pixels = PixelNoise(rng, bank_frames=bank_frames)
    for z in (1.0, 3.0, 4.5):
        d = np.full((200, 200), z, dtype=np.float32)
        before = d.copy()
        out = apply_depth_noise(d, None, model=model, rng=rng, pixel_noise=pixels)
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


@pytest.mark.parametrize("bank_frames", [0, 32])
def test_depth_dropout_at_edges_speckle_and_dark_surfaces(bank_frames: int) -> None:
    model = DepthModel()
    rng = np.random.default_rng(4)
    pixels = PixelNoise(rng, bank_frames=bank_frames)
    d = np.full((100, 100), 2.0, dtype=np.float32)
    d[:, 50:] = 4.0  # a depth edge at column 50
    d[:10, :10] = 0.0  # missing stays missing
    ids = np.zeros((100, 100), dtype=np.int32)
    ids[60:, :40] = 7
    outs = [
        apply_depth_noise(d, ids, model=model, dark_ids=frozenset({7}), rng=rng, pixel_noise=pixels)
        for _ in range(200)
    ]
    miss = np.mean([o == 0 for o in outs], axis=0)
    assert miss[:10, :10].min() == 1.0
    assert miss[20:50, 49:51].mean() == pytest.approx(0.5 + 0.01 * 0.5, abs=0.05)
    assert miss[20:50, 20:40].mean() == pytest.approx(0.01, abs=0.005)
    dark = np.mean([(o[60:, :40] == 0).all() for o in outs])
    assert dark == pytest.approx(0.6, abs=0.1)


def test_pixel_noise_banks_give_independent_fields_of_the_right_distribution() -> None:
    shape = (120, 160)
    rng = np.random.default_rng(5)
    bank = PixelNoise(rng, bank_frames=8)
    frames = [bank.fields(shape) for _ in range(24)]
    z = np.stack([f[0] for f in frames]).astype(np.float64)
    u = np.stack([f[1] for f in frames]).astype(np.float64)
    assert frames[0][0].dtype == np.float32
    assert frames[0][1].dtype == np.float32
    assert z.mean() == pytest.approx(0.0, abs=0.01)
    assert z.std() == pytest.approx(1.0, rel=0.01)
    assert u.min() >= 0.0
    assert u.max() < 1.0
    assert u.mean() == pytest.approx(0.5, abs=0.005)
    assert u.std() == pytest.approx(math.sqrt(1 / 12), rel=0.01)
    # within a frame: no correlation between neighbours, nor between the two fields
    for f in range(3):
        zf, uf = z[f], u[f]
        assert abs(np.corrcoef(zf[:, 1:].ravel(), zf[:, :-1].ravel())[0, 1]) < 0.03
        assert abs(np.corrcoef(zf[1:].ravel(), zf[:-1].ravel())[0, 1]) < 0.03
        assert abs(np.corrcoef(zf.ravel(), uf.ravel())[0, 1]) < 0.03
    # across frames: the same pixel gets unrelated values
    assert abs(np.corrcoef(z[0].ravel(), z[1].ravel())[0, 1]) < 0.03
    assert not np.array_equal(z[0], z[1])
    # the fields are read-only views of the bank; a new bank after bank_frames frames
    with pytest.raises(ValueError, match="read-only"):
        frames[0][0][0, 0] = 1.0
    assert frames[0][0].base is frames[7][0].base
    assert frames[8][0].base is not frames[7][0].base


def test_pixel_noise_without_a_bank_draws_fresh_fields_from_the_rng() -> None:
    shape = (30, 40)
    z, u = PixelNoise(np.random.default_rng(6), bank_frames=0).fields(shape)
    rng = np.random.default_rng(6)
    assert np.array_equal(z, rng.standard_normal(shape, dtype=np.float32))
    assert np.array_equal(u, rng.random(shape, dtype=np.float32))
    d = np.full(shape, 2.0, dtype=np.float32)
    a = apply_depth_noise(d, None, model=DepthModel(), rng=np.random.default_rng(7))
    pixels = PixelNoise(np.random.default_rng(7), bank_frames=0)
    b = apply_depth_noise(d, None, model=DepthModel(), rng=pixels.rng, pixel_noise=pixels)
    assert np.array_equal(a, b)
    with pytest.raises(InputError, match="bank_frames must be >= 0"):
        PixelNoise(rng, bank_frames=-1)
    with pytest.raises(Exception, match="bank_frames"):
        DepthModel(bank_frames=-1)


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
