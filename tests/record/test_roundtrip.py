"""A simulated episode recorded as MCAP, then built, reproduces the live episode's map,
viewpoints and rooms exactly and its objects within 0.1 m; recorded as a TUM folder (depth in
0.2 mm steps), its map up to one cell and its layers up to what one cell can change."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from strive.cli import main
from strive.core.graph import SceneGraph
from strive.record import open_recording
from strive.record.build import build_from_recording
from strive.record.detections import load_detections
from strive.record.level import estimate_levelling
from strive.record.sim import record_episode


@pytest.fixture(scope="module")
def episode() -> dict[str, Any]:
    from strive.eval.episode import run_episode
    from strive.policy import PolicyConfig
    from strive.sim.episodes import generate_episodes
    from strive.sim.procedural import generate_house
    from strive.sim.world import ground_truth_map
    from strive.vlm import make_vlm

    rng = np.random.default_rng([0, 11])
    house = generate_house(n_rooms=int(rng.integers(4, 8)), rng=rng)
    gt = ground_truth_map(house)
    ep = generate_episodes(house, rng=np.random.default_rng([0, 12]), per_category=1, gt_map=gt)[0]
    out = run_episode(
        house,
        ep,
        policy="strive",
        vlm=make_vlm("offline"),
        detector="realistic",
        seed=0,
        config=PolicyConfig(max_steps=100),
        gt_map=gt,
    )
    return {"house": house, "episode": ep, "outcome": out}


def _same_objects(live: SceneGraph, built: SceneGraph) -> None:
    live_objs = [o for o in live.objects if not o.rejected]
    assert len(built.objects) == len(live.objects)
    for o in live_objs:
        d = min(
            np.hypot(o.position[0] - b.position[0], o.position[1] - b.position[1])
            for b in built.objects
            if b.label == o.label
        )
        assert d <= 0.1


def _same_layers(live: SceneGraph, built: SceneGraph) -> None:
    """32FC1 depth and float64 poses: the very same map, hence the very same layers."""
    from shapely.geometry import Polygon

    assert np.allclose(
        [v.position for v in built.viewpoints], [v.position for v in live.viewpoints], atol=1e-9
    )
    assert [(e.a, e.b) for e in built.viewpoint_edges] == [(e.a, e.b) for e in live.viewpoint_edges]
    assert [r.id for r in built.rooms] == [r.id for r in live.rooms]
    for a, b in zip(live.rooms, built.rooms, strict=True):
        pa, pb = Polygon(a.polygon), Polygon(b.polygon)
        assert pa.intersection(pb).area / pa.union(pb).area >= 0.95
        assert b.area_m2 == a.area_m2
        assert b.polygon == a.polygon
    _same_objects(live, built)


def _close_layers(live: Any, built: Any) -> None:
    """TUM depth comes in 0.2 mm steps: a wall surface that lies on a cell edge (the simulated
    walls do) puts its hits in one cell or the next, so the map agrees up to one cell and the
    layers built on it agree up to what one cell can change."""
    from scipy.ndimage import binary_dilation

    lm, bm = live.navigator.builder.map, built.builder.map
    assert (lm.observed == bm.observed).mean() >= 0.98
    assert (lm.free == bm.free).mean() >= 0.99
    for a, b in ((lm.obstacle, bm.obstacle), (bm.obstacle, lm.obstacle)):
        near = binary_dilation(b, np.ones((3, 3), bool))
        assert (a & ~near).sum() <= 0.01 * a.sum()  # obstacles within one cell of each other
    lg, bg = live.result.graph, built.graph
    assert abs(len(bg.viewpoints) - len(lg.viewpoints)) <= 1
    assert abs(len(bg.rooms) - len(lg.rooms)) <= 1
    _same_objects(lg, bg)


@pytest.mark.parametrize("fmt", ["tum", "mcap"])
def test_recorded_episode_rebuilds_the_live_graph(
    episode: dict[str, Any], fmt: str, tmp_path: Path
) -> None:
    if fmt == "mcap":
        pytest.importorskip("rosbags")
    out = episode["outcome"]
    live = out.result.graph
    assert len(live.viewpoints) >= 3
    assert len(live.rooms) >= 2
    assert len(live.objects) >= 5
    dest = record_episode(
        tmp_path / "rec",
        house=episode["house"],
        start_xy_yaw=episode["episode"].start_xy_yaw,
        result=out.result,
        seed=0,
        detector="realistic",
        fmt=fmt,
    )
    rec = open_recording(dest)
    assert len(rec) == out.result.steps + (0 if out.result.called_stop else 1)
    lev = estimate_levelling(rec)
    assert not lev.applied  # the simulator's world is level: never tilted
    # the live object layer keeps the simulator's phrases; keep them here too (canonical=False)
    dets = load_detections(dest / "detections.jsonl", canonical=False)
    built = build_from_recording(rec, detections=dets, levelling=lev)
    assert built.keyframes_used
    if fmt == "mcap":
        _same_layers(live, built.graph)
    else:
        _close_layers(out, built)


def test_demo_record_then_build(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rec = tmp_path / "rec"
    assert (
        main(["demo", "--max-steps", "20", "--out", str(tmp_path / "demo"), "--record", str(rec)])
        == 0
    )
    assert (rec / "rgb.txt").is_file()
    assert (rec / "detections.jsonl").is_file()
    assert len((rec / "rgb.txt").read_text().splitlines()) == 2 + 21
    capsys.readouterr()
    args = [
        "build",
        str(rec),
        "--out",
        str(tmp_path / "b"),
        "--detections",
        str(rec / "detections.jsonl"),
    ]
    assert main(args) == 0
    line = capsys.readouterr().out
    assert "21 frames" in line
    assert (
        main(["demo", "--max-steps", "5", "--out", str(tmp_path / "d2"), "--record", str(rec)]) == 2
    )
    assert "--record" in capsys.readouterr().err


def test_rerun_logs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("rerun")
    rrd = tmp_path / "ep.rrd"
    # 120 steps: the default demo's first VLM decision (a verification) comes after step 90
    assert (
        main(["demo", "--max-steps", "120", "--out", str(tmp_path / "demo"), "--rerun", str(rrd)])
        == 0
    )
    data = rrd.read_bytes()
    assert data[:4] == b"RRF2"
    assert len(data) > 10_000
    for entity in (
        b"world/camera/image/rgb",
        b"world/viewpoints",
        b"world/rooms",
        b"world/objects",
        b"world/path",
        b"decisions",
    ):
        assert entity in data


def test_a_replay_that_diverges_is_an_error(episode: dict[str, Any], tmp_path: Path) -> None:
    from types import SimpleNamespace

    from strive.core.errors import InputError

    res = episode["outcome"].result
    log = [dict(r) for r in res.log]
    log[5]["x"] = float(log[5]["x"]) + 0.5  # as if the live robot had moved elsewhere
    fake = SimpleNamespace(log=log, graph=res.graph, decisions=res.decisions)
    with pytest.raises(InputError, match="left the live one at step 5"):
        record_episode(
            tmp_path / "rec",
            house=episode["house"],
            start_xy_yaw=episode["episode"].start_xy_yaw,
            result=fake,
            seed=0,
            detector="realistic",
        )
