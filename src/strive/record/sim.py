"""Record a simulated episode as a TUM folder or a ROS 2 MCAP bag (``strive demo --record``).

The episode is replayed action by action on a fresh :class:`~strive.sim.robot.SimRobot` and
:class:`~strive.sim.detector.SimDetector` seeded as :func:`strive.eval.run_episode` seeds them,
so the frames, the believed poses and the detections are the ones the policy saw. The
recording holds, per frame, colour, depth and the believed camera pose; ``detections.jsonl``
(the ``--detections`` format) holds the detections the policy used; the keyframes are the
frames at which the agent refreshed its scene graph and added viewpoints, or made a VLM
decision, so that ``strive build`` refreshes where the agent did.
"""

from __future__ import annotations

import itertools
import json
import logging
import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np

from strive.core.checks import check_option
from strive.core.errors import InputError
from strive.protocols import Detection
from strive.record.detections import detections_to_json
from strive.record.frames import RecordedFrame

__all__ = [
    "RECORD_FORMATS",
    "RecordFormat",
    "add_record_options",
    "episode_keyframes",
    "episode_recording",
    "record_demo",
    "record_episode",
    "replay_episode",
]

logger = logging.getLogger(__name__)

RecordFormat = Literal["tum", "mcap"]
"""Recording formats: ``"tum"``, a TUM RGB-D folder (``rgb.txt``, ``depth.txt``,
``groundtruth.txt`` and the images); ``"mcap"``, a ROS 2 bag folder with one ``.mcap`` file."""
RECORD_FORMATS: tuple[RecordFormat, ...] = get_args(RecordFormat)
#: Seconds between recorded frames (a virtual 10 Hz clock starting at 1 s).
FRAME_PERIOD_S = 0.1


def replay_episode(
    house: Any,
    *,
    start_xy_yaw: tuple[float, float, float],
    actions: Sequence[str],
    seed: int,
    detector: str,
    vocabulary: Sequence[str] | None = None,
) -> Iterator[tuple[RecordedFrame, list[Detection], Any]]:
    """Replay ``actions`` from the start pose; yield ``(frame, detections, observation)``.

    One frame per observation: the start and every action but ``stop``.
    """
    from strive.sim.detector import SIM_VOCABULARY, SimDetector
    from strive.sim.robot import SimRobot

    x, y, yaw = start_xy_yaw
    robot = SimRobot(
        house, start_xy=(x, y), start_yaw_rad=yaw, rng=np.random.default_rng([seed, 2])
    )
    det = SimDetector(house, profile=detector, rng=np.random.default_rng([seed, 1]))  # type: ignore[arg-type]
    vocab = tuple(SIM_VOCABULARY if vocabulary is None else vocabulary)

    def frame() -> tuple[RecordedFrame, list[Detection], Any]:
        obs = robot.observe()
        dets = list(det.detect(obs, vocabulary=vocab))
        f = RecordedFrame(
            obs.step,
            1.0 + FRAME_PERIOD_S * obs.step,
            obs.rgb,
            obs.depth.astype(np.float32),
            obs.camera2world,
        )
        return f, dets, obs

    yield frame()
    for a in actions:
        robot.act(a)  # type: ignore[arg-type]
        if a == "stop":
            break
        yield frame()


def _check_replay(f: RecordedFrame, log: Sequence[Mapping[str, Any]]) -> None:
    """The replayed pose of frame k must be the pose the live log holds before action k."""
    k = f.index
    if k >= len(log):
        return
    row = log[k]
    x, y = f.camera2world.xy
    if abs(x - float(row["x"])) > 2e-3 or abs(y - float(row["y"])) > 2e-3:
        raise InputError(
            f"the replayed episode left the live one at step {k} ({x:.3f}, {y:.3f}) vs "
            f"({row['x']}, {row['y']}): the simulator was not set up as run_episode sets it up"
        )


def episode_keyframes(result: Any) -> list[int]:
    """Steps at which the agent refreshed its graph and something came of it.

    The creation steps of the viewpoints Alg. 1 added (the start viewpoint, added without a
    refresh, is left out), the steps of the VLM decisions and the step of the final graph.
    """
    graph = result.graph
    steps = (
        {int(v.created_step) for v in graph.viewpoints if v.id != 0} if graph is not None else set()
    )
    steps |= {int(d["step"]) for d in result.decisions if "step" in d}
    if graph is not None:
        steps.add(int(graph.step))  # the refresh that made the final graph
    return sorted(steps)


def record_episode(
    out: str | os.PathLike[str],
    *,
    house: Any,
    start_xy_yaw: tuple[float, float, float],
    result: Any,
    seed: int,
    detector: str,
    fmt: RecordFormat = "tum",
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """Write a simulated episode as a recording in folder ``out`` (created; must not exist).

    Parameters
    ----------
    out : path
        New folder: a TUM folder (``fmt="tum"``) or a ROS 2 bag folder with one ``.mcap``
        (``fmt="mcap"``); ``detections.jsonl`` is written into it in both cases.
    house : House
        The episode's house.
    start_xy_yaw : (x, y, yaw)
        The start pose.
    result : NavigationResult
        The policy's result (its ``log`` gives the actions, its graph and decisions the
        keyframes).
    seed : int
        The episode seed given to :func:`strive.eval.run_episode`.
    detector : {"perfect", "realistic"}
        The detector profile of the episode.
    fmt : {"tum", "mcap"}
        Recording format.
    extra : mapping, optional
        Added to ``strive.json`` of a TUM folder (e.g. the episode id).

    Returns
    -------
    Path
        ``out``.
    """
    check_option(fmt, "record_format", RECORD_FORMATS)
    dest = Path(out)
    if dest.exists() and any(dest.iterdir()):
        raise InputError(f"--record {dest}: exists and is not empty")
    if dest.exists():
        dest.rmdir()
    actions = [str(r["action"]) for r in result.log]
    keys = episode_keyframes(result)
    det_lines: list[dict[str, Any]] = []
    replay = replay_episode(
        house, start_xy_yaw=start_xy_yaw, actions=actions, seed=seed, detector=detector
    )
    first = next(replay)
    intrinsics = first[2].intrinsics
    count = 0

    def frames() -> Iterator[RecordedFrame]:
        nonlocal count
        for f, dets, _ in itertools.chain([first], replay):
            _check_replay(f, result.log)
            det_lines.append(detections_to_json(dets, frame=f.index, stamp_s=f.stamp_s))
            count += 1
            yield f

    if fmt == "tum":
        from strive.record.tum import write_tum

        write_tum(dest, frames(), intrinsics=intrinsics, keyframes=keys)
        if extra:
            meta = dest / "strive.json"
            doc = json.loads(meta.read_text(encoding="utf-8"))
            doc.update(dict(extra))
            meta.write_text(json.dumps(doc) + "\n", encoding="utf-8")
    else:
        from strive.record.rosbag import write_rosbag

        write_rosbag(dest, frames(), intrinsics=intrinsics, keyframes=keys)
    with (dest / "detections.jsonl").open("w", encoding="utf-8") as fh:
        for line in det_lines:
            fh.write(json.dumps(line) + "\n")
    logger.info("recorded %d frames (%d keyframes) to %s", count, len(keys), dest)
    return dest


def add_record_options(parser: Any) -> None:
    """Add ``--record DIR``, ``--record-format tum|mcap`` and ``--rerun FILE.rrd`` to a parser."""
    parser.add_argument(
        "--record",
        metavar="DIR",
        help="also write the episode as a recording (frames, believed poses, detections)",
    )
    parser.add_argument(
        "--record-format", choices=RECORD_FORMATS, default="tum", help="recording format (tum)"
    )
    parser.add_argument("--rerun", metavar="FILE.rrd", help="also log the episode to a Rerun file")


def episode_recording(
    house: Any,
    *,
    start_xy_yaw: tuple[float, float, float],
    result: Any,
    seed: int,
    detector: str,
) -> tuple[Any, list[dict[str, Any]]]:
    """The replayed episode as an in-memory :class:`~strive.record.frames.Recording`.

    Returns the recording (decoded on iteration, keyframes set) and a list that fills with
    the detections of each frame as JSON lines while it is iterated.
    """
    from strive.record.frames import Recording, _FrameRef

    actions = [str(r["action"]) for r in result.log]
    probe = next(
        replay_episode(house, start_xy_yaw=start_xy_yaw, actions=[], seed=seed, detector=detector)
    )
    intrinsics = probe[2].intrinsics
    lines: list[dict[str, Any]] = []
    dets_by_frame: dict[int, list[Detection]] = {}

    def iterate(only: set[int] | None = None) -> Iterator[RecordedFrame]:
        lines.clear()
        for f, dets, _ in replay_episode(
            house, start_xy_yaw=start_xy_yaw, actions=actions, seed=seed, detector=detector
        ):
            _check_replay(f, result.log)
            lines.append(detections_to_json(dets, frame=f.index, stamp_s=f.stamp_s))
            dets_by_frame.clear()
            dets_by_frame[f.index] = dets
            yield f

    n = 1 + sum(1 for a in actions if a != "stop")
    refs = [_FrameRef(i, 1.0 + FRAME_PERIOD_S * i, probe[0].camera2world, None) for i in range(n)]
    rec = Recording(
        source="simulated episode",
        kind="sim",
        intrinsics=intrinsics,
        refs=refs,
        decode=lambda ref: (_ for _ in ()).throw(InputError("decode by index is not supported")),
        keyframes=tuple(episode_keyframes(result)),
        iterate=iterate,
        info={"detections": dets_by_frame},
    )
    return rec, lines


def record_demo(args: Any, *, house: Any, episode: Any, outcome: Any) -> None:
    """``strive demo --record/--rerun``: write the recording and/or the Rerun log of an episode."""
    if not getattr(args, "record", None) and not getattr(args, "rerun", None):
        return
    sx, sy, syaw = (float(v) for v in episode.start_xy_yaw)
    start = (sx, sy, syaw)
    if args.record:
        import shutil
        import tempfile

        dest = Path(args.record)
        if dest.exists() and (not dest.is_dir() or any(dest.iterdir())):
            raise InputError(f"--record {dest}: exists and is not an empty folder")
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", dir=dest.parent))
        try:
            record_episode(
                tmp / "rec",
                house=house,
                start_xy_yaw=start,
                result=outcome.result,
                seed=args.seed,
                detector=args.detector,
                fmt=args.record_format,
                extra={"episode_id": episode.episode_id, "target": episode.object_category},
            )
            if dest.exists():
                dest.rmdir()
            os.replace(tmp / "rec", dest)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    if args.rerun:
        from strive.record.build import build_from_recording
        from strive.record.rerun import RerunLog

        rec, _ = episode_recording(
            house,
            start_xy_yaw=start,
            result=outcome.result,
            seed=args.seed,
            detector=args.detector,
        )
        dets = rec.info["detections"]
        log = RerunLog(args.rerun, application="strive demo")
        log.log_decisions(outcome.result.decisions)
        res = build_from_recording(rec, detector=_Replayed(dets), on_frame=log.on_frame)
        log.log_final(res)
        log.close()


class _Replayed:
    """A detector that returns the replayed detections of the current frame."""

    def __init__(self, by_frame: Mapping[int, list[Detection]]) -> None:
        self._by_frame = by_frame

    def detect(self, observation: Any, *, vocabulary: Sequence[str]) -> list[Detection]:
        return list(self._by_frame.get(int(observation.step), []))
