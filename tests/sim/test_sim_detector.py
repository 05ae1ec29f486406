"""SimDetector: perfect masks, vocabulary; the realistic model's statistics (misses, false
positives, confidences, masks, open-vocabulary labels), seeding."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sim_helpers import box_house, obj

from strive.core.errors import FileFormatError, InputError, InputTypeError
from strive.core.labels import canonical_label
from strive.core.observation import Observation
from strive.protocols import check_detector
from strive.sim.detector import (
    SIM_VOCABULARY,
    SimDetector,
    detector_model_bytes,
    load_detector_model,
)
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


def _rate(distance_m: float, n: int = 200) -> float:
    det, robot = _scene(distance_m)
    obs = robot.observe()
    real = SimDetector(det.house, profile="realistic", rng=np.random.default_rng(0))
    hits = sum(
        any(canonical_label(d.label) == "chair" for d in real.detect(obs, vocabulary=[]))
        for _ in range(n)
    )
    return hits / n


def test_realistic_misses_grow_with_distance() -> None:
    rates = [_rate(d) for d in (1.0, 2.0, 3.0, 4.0)]
    assert rates[0] >= 0.8
    assert rates[1] >= 0.75
    assert rates == sorted(rates, reverse=True)
    assert rates[3] < 0.6


def test_realistic_misses_grow_with_occlusion() -> None:
    # a wall-high box between the robot and most of the chair
    screen = obj(2, "Box", (2.3, 2.15, 0.6), (0.1, 0.5, 1.2))
    det, robot = _scene(2.0, screen)
    obs = robot.observe()
    visible = int((obs.instance_ids == 1).sum())
    real = SimDetector(det.house, profile="realistic", rng=np.random.default_rng(0))
    hits = sum(
        any(canonical_label(d.label) == "chair" for d in real.detect(obs, vocabulary=[]))
        for _ in range(200)
    )
    assert 0 < visible < 6000
    assert hits / 200 < _rate(2.0) - 0.1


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


def _stats(n: int = 400) -> tuple[list[str], list[float], list[float], int]:
    """Labels, true and false confidences, and frames with a false positive."""
    det, robot = _scene(2.0)
    obs = robot.observe()
    real = SimDetector(det.house, profile="realistic", rng=np.random.default_rng(3))
    labels: list[str] = []
    true_c: list[float] = []
    false_c: list[float] = []
    fp_frames = 0
    chair = obs.instance_ids == 1
    for _ in range(n):
        fp = False
        for d in real.detect(obs, vocabulary=[]):
            labels.append(d.label)
            on_chair = (d.mask & chair).sum() > 0.5 * d.mask.sum()
            if canonical_label(d.label) == "chair" and on_chair:
                true_c.append(d.confidence)
            else:
                false_c.append(d.confidence)
                fp = True
        fp_frames += fp
    return labels, true_c, false_c, fp_frames


def test_open_vocabulary_labels_normalise_to_the_category() -> None:
    labels, true_c, _, _ = _stats()
    chairish = [x for x in labels if canonical_label(x) == "chair"]
    assert len(set(chairish)) >= 4  # synonyms, plurals and case variants
    assert any(x != x.lower() for x in chairish)
    assert "chair" in chairish
    assert len(true_c) > 250


def test_confidences_of_true_and_false_detections_overlap() -> None:
    _, true_c, false_c, fp_frames = _stats()
    t, f = np.asarray(true_c), np.asarray(false_c)
    # documented Beta(5, 3) nudged by quality vs Beta(3, 4)
    assert 0.6 < t.mean() < 0.8
    assert 0.3 < f.mean() < 0.55
    assert t.std() > 0.08
    assert f.std() > 0.1
    assert np.quantile(f, 0.9) > np.quantile(t, 0.2)  # the distributions overlap
    # false positives per frame: background 0.12 + furniture 0.12 + confusions (0.08 · p)
    assert 0.1 < fp_frames / 400 < 0.45


def test_false_positives_on_background_follow_the_model_file() -> None:
    house = box_house(7.0, 4.0, objects=())
    robot = SimRobot(house, start_xy=(1.0, 2.0), start_yaw_rad=0.0)
    obs = robot.observe()
    real = SimDetector(house, profile="realistic", rng=np.random.default_rng(0))
    n = 500
    frames = [real.detect(obs, vocabulary=[]) for _ in range(n)]
    rate = sum(bool(f) for f in frames) / n
    assert 0.07 < rate < 0.17  # background_rate 0.12 (boxes on too little wall are dropped)
    assert all(np.all(obs.instance_ids[d.mask] == 0) for f in frames for d in f)
    plants = [d for f in frames for d in f if canonical_label(d.label) == "plant"]
    assert plants  # the most likely hallucination


def test_vocabulary_filter_matches_synonyms() -> None:
    det, robot = _scene(2.0)
    obs = robot.observe()
    real = SimDetector(det.house, profile="realistic", rng=np.random.default_rng(0))
    got = [d.label for _ in range(50) for d in real.detect(obs, vocabulary=["Chairs"])]
    assert got
    assert {canonical_label(x) for x in got} == {"chair"}


def test_masks_bleed_into_the_background() -> None:
    det, robot = _scene(2.0)
    obs = robot.observe()
    chair = obs.instance_ids == 1
    real = SimDetector(det.house, profile="realistic", rng=np.random.default_rng(0))
    outside = []
    for _ in range(100):
        for d in real.detect(obs, vocabulary=["chair"]):
            if (d.mask & chair).sum() > 0.5 * d.mask.sum():
                outside.append(int((d.mask & ~chair).sum()))
    assert max(outside) > 100  # blobs
    assert min(outside) == 0  # eroded masks stay inside


def test_detector_model_file_errors_name_the_field(tmp_path: Path) -> None:
    bad = tmp_path / "model.json"
    doc = json.loads(detector_model_bytes())
    doc["confusion"]["rate"] = 2.0
    bad.write_text(json.dumps(doc))
    with pytest.raises(FileFormatError, match=r"model.json: confusion.rate"):
        load_detector_model(str(bad))
    assert load_detector_model().lookalikes("plant") == ("floor lamp", "statue", "vase")


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 10_000), h=st.integers(1, 24), w=st.integers(1, 24))
def test_instance_boxes_equal_bincount_and_find_objects(seed: int, h: int, w: int) -> None:
    from scipy import ndimage

    from strive.sim.detector import _instance_boxes

    rng = np.random.default_rng(seed)
    # blocky ids with background (0) and invalid (-1) pixels, as a render has
    ids = rng.integers(-1, int(rng.integers(1, 8)), (h, w)).astype(np.int32)
    ids = np.repeat(np.repeat(ids, 2, axis=0), 3, axis=1)[:h, :w].copy()
    counts, boxes = _instance_boxes(ids)
    plain = np.bincount(ids.ravel().clip(min=0))
    plain[0] = 0
    np.testing.assert_array_equal(counts, np.pad(plain, (0, counts.size - plain.size)))
    for k, sl in enumerate(ndimage.find_objects(ids.clip(min=0)), start=1):
        if sl is not None:
            assert tuple(boxes[k]) == (sl[0].start, sl[0].stop, sl[1].start, sl[1].stop)


@settings(max_examples=80, deadline=None)
@given(
    values=st.lists(
        st.floats(0.0, 50.0, width=32, exclude_min=True) | st.just(math.inf),
        min_size=1,
        max_size=40,
    )
)
def test_median_equals_numpy_median(values: list[float]) -> None:
    from strive.sim.detector import _median

    a = np.array(values, dtype=np.float32)
    assert _median(a) == float(np.median(a))
