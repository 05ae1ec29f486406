"""ROS bags (ROS 2 folders, bare ``.mcap`` files, ROS 1 ``.bag``) through the ``rosbags`` library.

No ROS install is needed: ``pip install 'strive[ros]'``. A frame is a colour image
(``sensor_msgs/Image`` rgb8/bgr8/rgba8/bgra8/mono8, or ``sensor_msgs/CompressedImage`` jpeg/png)
with the depth image nearest in time within ``max_dt_s`` (``16UC1``/``mono16`` millimetres or
``32FC1`` metres; 0, 65535 and NaN mean no measurement) and a camera pose at the colour stamp:

- from ``pose_topic`` (``geometry_msgs/PoseStamped`` or ``nav_msgs/Odometry`` of the camera
  optical frame in the world frame), interpolated within ``max_pose_dt_s``; or
- from ``/tf`` and ``/tf_static``: the transform from ``camera_frame`` (default: the colour
  images' ``header.frame_id``, normally the optical frame) to ``world_frame`` (default ``map``,
  else ``odom``, else the root of the tree), each dynamic link interpolated at the stamp.

Intrinsics come from ``camera_info_topic`` (``sensor_msgs/CameraInfo``; default: the one in the
depth topic's namespace, else the colour topic's, else the only one) or ``camera_file``.
Topics are found by type when not given; a missing or ambiguous one is an error that lists the
topics the bag has. Frame indices for ``--detections`` count colour messages from 0.

:func:`write_rosbag` writes frames as a ROS 2 bag with MCAP storage (standard message types)
that :func:`read_rosbag` reads back; strive's keyframes travel on ``/strive/keyframe``
(``std_msgs/Header``).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from strive.core.camera import CameraIntrinsics
from strive.core.errors import FileFormatError, MissingDependencyError
from strive.core.pose import Pose3D
from strive.record.frames import (
    RecordedFrame,
    Recording,
    _FrameRef,
    associate_stamps,
    depth_from_raw,
    depth_to_raw,
    interpolate_pose,
    load_camera_file,
    no_frames_error,
)

__all__ = [
    "DEFAULT_TOPICS",
    "is_rosbag",
    "read_rosbag",
    "write_rosbag",
]

#: Topics :func:`write_rosbag` writes.
DEFAULT_TOPICS = {
    "rgb": "/camera/color/image_raw",
    "depth": "/camera/depth/image_raw",
    "camera_info": "/camera/color/camera_info",
    "pose": "/camera/pose",
    "keyframe": "/strive/keyframe",
}
_IMAGE = "sensor_msgs/msg/Image"
_COMPRESSED = "sensor_msgs/msg/CompressedImage"
_INFO = "sensor_msgs/msg/CameraInfo"
_POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "nav_msgs/msg/Odometry")
_TF = "tf2_msgs/msg/TFMessage"
_COLOR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8", "8uc3", "8uc1")
_DEPTH_ENCODINGS = ("16uc1", "mono16", "32fc1")


def _rosbags() -> Any:
    try:
        import rosbags.highlevel
        import rosbags.typesys
    except ImportError:
        raise MissingDependencyError(
            "reading or writing ROS bags needs rosbags: pip install 'strive[ros]'"
        ) from None
    return rosbags


def is_rosbag(path: str | os.PathLike[str]) -> bool:
    """True for a ``.bag`` or ``.mcap`` file or a ROS 2 bag folder (``metadata.yaml``)."""
    p = Path(path)
    if p.is_file():
        return p.suffix.lower() in (".bag", ".mcap", ".db3")
    return p.is_dir() and (p / "metadata.yaml").is_file()


def _stamp(msg: Any) -> float:
    st = msg.header.stamp if hasattr(msg, "header") else msg.stamp
    sec = getattr(st, "sec", getattr(st, "secs", 0))
    ns = getattr(st, "nanosec", getattr(st, "nsecs", 0))
    return float(sec) + 1e-9 * float(ns)


def _topics_line(conns: Sequence[Any]) -> str:
    items = sorted({f"{c.topic} ({c.msgtype.replace('/msg/', '/')})" for c in conns})
    return ", ".join(items) if items else "none"


def _pick(
    conns: Sequence[Any],
    given: str | None,
    types: Sequence[str],
    what: str,
    option: str,
    source: str,
    *,
    prefer: Any = None,
) -> Any:
    if given is not None:
        hits = [c for c in conns if c.topic == given]
        if not hits:
            raise FileFormatError(
                f"{source}: {option} {given} is not in the bag; topics: {_topics_line(conns)}"
            )
        if hits[0].msgtype not in types:
            raise FileFormatError(
                f"{source}: {option} {given} has type {hits[0].msgtype}; expected "
                + " or ".join(types)
            )
        return hits[0]
    cands = [c for c in conns if c.msgtype in types]
    if prefer is not None:
        cands = [c for c in cands if prefer(c)]
    uniq = {c.topic: c for c in cands}
    if len(uniq) == 1:
        return next(iter(uniq.values()))
    if not uniq:
        raise FileFormatError(
            f"{source}: no {what} topic; give {option}; topics: {_topics_line(conns)}"
        )
    raise FileFormatError(
        f"{source}: several {what} topics ({', '.join(sorted(uniq))}); give {option}"
    )


def _quat_wxyz(o: Any) -> tuple[float, float, float, float]:
    return (float(o.w), float(o.x), float(o.y), float(o.z))


def _decode_color(msg: Any, msgtype: str, source: str) -> NDArray[np.uint8]:
    import cv2

    if msgtype == _COMPRESSED:
        buf = np.frombuffer(bytes(msg.data), dtype=np.uint8)
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        if img is None:
            raise FileFormatError(
                f"{source}: compressed colour image ({msg.format}) cannot be decoded"
            )
        return np.ascontiguousarray(img[..., ::-1])
    enc = str(msg.encoding).lower()
    if enc not in _COLOR_ENCODINGS:
        raise FileFormatError(
            f"{source}: colour encoding {msg.encoding!r} unsupported; supported: "
            + ", ".join(_COLOR_ENCODINGS)
        )
    ch = 1 if enc in ("mono8", "8uc1") else (4 if enc in ("rgba8", "bgra8") else 3)
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if raw.size < h * step or step < w * ch:
        raise FileFormatError(f"{source}: colour image data is shorter than height x step")
    img = raw[: h * step].reshape(h, step)[:, : w * ch].reshape(h, w, ch)
    if ch == 1:
        img = np.repeat(img, 3, axis=2)
    elif enc.startswith("bgr"):
        img = img[..., [2, 1, 0]]
    else:
        img = img[..., :3]
    return np.ascontiguousarray(img)


def _decode_depth(msg: Any, msgtype: str, source: str) -> NDArray[np.float32]:
    if msgtype != _IMAGE:
        raise FileFormatError(
            f"{source}: depth must be a raw sensor_msgs/Image (16UC1 or 32FC1); compressed depth is unsupported"
        )
    enc = str(msg.encoding).lower()
    if enc not in _DEPTH_ENCODINGS:
        raise FileFormatError(
            f"{source}: depth encoding {msg.encoding!r} unsupported; supported: 16UC1, mono16, 32FC1"
        )
    dtype = np.dtype(np.float32 if enc == "32fc1" else np.uint16)
    dtype = dtype.newbyteorder(">" if int(msg.is_bigendian) else "<")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if raw.size < h * step or step < w * dtype.itemsize:
        raise FileFormatError(f"{source}: depth image data is shorter than height x step")
    rows = raw[: h * step].reshape(h, step)[:, : w * dtype.itemsize]
    img = np.ascontiguousarray(rows).view(dtype).reshape(h, w).astype(dtype.newbyteorder("="))
    return depth_from_raw(img, units_per_m=1000.0)


class _TfTree:
    """``/tf`` and ``/tf_static`` links, child -> parent, with time series for dynamic links."""

    def __init__(self) -> None:
        self.parent: dict[str, str] = {}
        self.static: dict[str, Pose3D] = {}
        self.series: dict[str, list[tuple[float, tuple[float, ...], tuple[float, ...]]]] = {}
        self._arrays: dict[
            str, tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
        ] = {}

    def add(self, msg: Any, *, static: bool) -> None:
        for tr in msg.transforms:
            child = str(tr.child_frame_id).lstrip("/")
            parent = str(tr.header.frame_id).lstrip("/")
            self.parent[child] = parent
            t = tr.transform.translation
            pos = (float(t.x), float(t.y), float(t.z))
            q = _quat_wxyz(tr.transform.rotation)
            if static:
                self.static[child] = Pose3D(position=pos, quaternion=q)
            else:
                self.series.setdefault(child, []).append((_stamp(tr), pos, q))

    def frames(self) -> set[str]:
        return set(self.parent) | set(self.parent.values())

    def _link(self, child: str, t: float, gap: float) -> Pose3D | None:
        if child in self.static:
            return self.static[child]
        if child not in self._arrays:
            s = sorted(self.series[child], key=lambda e: e[0])
            self._arrays[child] = (
                np.array([e[0] for e in s], dtype=np.float64),
                np.array([e[1] for e in s], dtype=np.float64).reshape(-1, 3),
                np.array([e[2] for e in s], dtype=np.float64).reshape(-1, 4),
            )
        st, sp, sq = self._arrays[child]
        return interpolate_pose(st, sp, sq, t, max_gap_s=gap)

    def _chain(self, frame: str) -> list[str]:
        out = [frame]
        while out[-1] in self.parent and len(out) < 1000:
            out.append(self.parent[out[-1]])
        return out

    def lookup(self, world: str, camera: str, t: float, gap: float) -> Pose3D | None:
        """``camera2world`` at ``t`` or None when a dynamic link has no sample close enough."""
        up_c, up_w = self._chain(camera), self._chain(world)
        common = next((f for f in up_c if f in up_w), None)
        if common is None:
            return None

        def to_ancestor(chain: list[str]) -> Pose3D | None:
            pose = Pose3D()
            for f in chain:
                if f == common:
                    return pose
                link = self._link(f, t, gap)
                if link is None:
                    return None
                pose = link.compose(pose)
            return pose

        c2a = to_ancestor(up_c)
        w2a = to_ancestor(up_w)
        if c2a is None or w2a is None:
            return None
        return w2a.inverse().compose(c2a)

    def root(self) -> str | None:
        roots = sorted({p for p in self.parent.values() if p not in self.parent})
        return roots[0] if roots else None


def read_rosbag(
    path: str | os.PathLike[str],
    *,
    rgb_topic: str | None = None,
    depth_topic: str | None = None,
    camera_info_topic: str | None = None,
    pose_topic: str | None = None,
    world_frame: str | None = None,
    camera_frame: str | None = None,
    camera_file: str | os.PathLike[str] | None = None,
    max_dt_s: float = 0.02,
    max_pose_dt_s: float = 0.1,
) -> Recording:
    """Open a ROS 1 or ROS 2 bag or an ``.mcap`` file (see the module docstring).

    Returns
    -------
    Recording
        Frames decoded on iteration (one pass over the bag each time).
    """
    rb = _rosbags()
    src = Path(path)
    if not src.exists():
        raise FileFormatError(f"{src}: no such file or folder")
    source = str(src)
    typestore = rb.typesys.get_typestore(rb.typesys.Stores.ROS2_HUMBLE)
    try:
        reader = rb.highlevel.AnyReader([src], default_typestore=typestore)
        reader.open()
    except Exception as exc:  # rosbags raises its own error types for broken bags
        raise FileFormatError(f"{source}: cannot open as a ROS bag ({exc})") from None
    try:
        conns = list(reader.connections)
        images = (_IMAGE, _COMPRESSED)
        rgb_c = _pick(
            conns,
            rgb_topic,
            images,
            "colour image",
            "--rgb-topic",
            source,
            prefer=lambda c: "depth" not in c.topic.lower(),
        )
        depth_c = _pick(
            conns,
            depth_topic,
            (_IMAGE,),
            "depth image",
            "--depth-topic",
            source,
            prefer=lambda c: "depth" in c.topic.lower(),
        )
        info_c = None
        if camera_file is None:
            infos = [c for c in conns if c.msgtype == _INFO]
            if camera_info_topic is None and infos:
                for ns_topic in (depth_c.topic, rgb_c.topic):
                    ns = ns_topic.rsplit("/", 1)[0]
                    near = [c for c in infos if c.topic.rsplit("/", 1)[0] == ns]
                    if near:
                        info_c = near[0]
                        break
            if info_c is None:
                info_c = _pick(
                    conns,
                    camera_info_topic,
                    (_INFO,),
                    "camera_info",
                    "--camera-info-topic (or --camera FILE)",
                    source,
                )
        pose_c = None
        tf_cs = [c for c in conns if c.msgtype == _TF and c.topic in ("/tf", "/tf_static")]
        if pose_topic is not None or not tf_cs:
            try:
                pose_c = _pick(
                    conns, pose_topic, _POSE_TYPES, "camera pose", "--pose-topic", source
                )
            except FileFormatError as exc:
                if pose_topic is None:
                    raise FileFormatError(
                        f"{source}: no camera pose: give --pose-topic (PoseStamped or Odometry) "
                        f"or record /tf; topics: {_topics_line(conns)}"
                    ) from None
                raise exc
        key_cs = [c for c in conns if c.topic == DEFAULT_TOPICS["keyframe"]]

        # pass 1: stamps, poses, intrinsics
        wanted = [
            rgb_c,
            depth_c,
            *([info_c] if info_c else []),
            *([pose_c] if pose_c else []),
            *tf_cs,
            *key_cs,
        ]
        rgb_t: list[float] = []
        depth_t: list[float] = []
        pose_rows: list[
            tuple[float, tuple[float, float, float], tuple[float, float, float, float]]
        ] = []
        tf = _TfTree()
        cam: CameraIntrinsics | None = load_camera_file(camera_file) if camera_file else None
        image_frame: str | None = None
        keyframe_stamps: list[float] = []
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.id == rgb_c.id:
                rgb_t.append(_stamp(msg))
                if image_frame is None:
                    image_frame = str(msg.header.frame_id).lstrip("/")
            elif conn.id == depth_c.id:
                depth_t.append(_stamp(msg))
            elif info_c is not None and conn.id == info_c.id:
                if cam is None:
                    k = getattr(msg, "k", getattr(msg, "K", None))
                    k = [float(v) for v in np.asarray(k).ravel()]
                    if len(k) != 9 or k[0] <= 0 or k[4] <= 0:
                        raise FileFormatError(f"{source}: {conn.topic} has no valid K matrix")
                    cam = CameraIntrinsics(
                        width=int(msg.width),
                        height=int(msg.height),
                        fx=k[0],
                        fy=k[4],
                        cx=k[2],
                        cy=k[5],
                    )
            elif pose_c is not None and conn.id == pose_c.id:
                p = msg.pose.pose if conn.msgtype == _POSE_TYPES[1] else msg.pose
                pose_rows.append(
                    (
                        _stamp(msg),
                        (float(p.position.x), float(p.position.y), float(p.position.z)),
                        _quat_wxyz(p.orientation),
                    )
                )
            elif conn.msgtype == _TF:
                tf.add(msg, static=conn.topic == "/tf_static")
            elif conn in key_cs:
                keyframe_stamps.append(_stamp(msg))
        if cam is None:
            raise FileFormatError(
                f"{source}: {info_c.topic if info_c else 'camera_info'}: no message"
            )
        info: dict[str, Any] = {
            "rgb_topic": rgb_c.topic,
            "depth_topic": depth_c.topic,
            "camera_info_topic": info_c.topic if info_c else None,
        }
        poses: list[Pose3D | None]
        if pose_c is not None:
            info["pose_topic"] = pose_c.topic
            pose_rows.sort(key=lambda r: r[0])
            pt = np.array([r[0] for r in pose_rows])
            pp = np.array([r[1] for r in pose_rows]).reshape(-1, 3)
            pq = np.array([r[2] for r in pose_rows]).reshape(-1, 4)
            poses = [interpolate_pose(pt, pp, pq, t, max_gap_s=max_pose_dt_s) for t in rgb_t]
        else:
            frames_known = tf.frames()
            cam_frame = (camera_frame or image_frame or "").lstrip("/")
            if world_frame is not None:
                world = world_frame.lstrip("/")
            else:
                world = (
                    next((f for f in ("map", "odom") if f in frames_known), None) or tf.root() or ""
                )
            for name, opt in ((cam_frame, "--camera-frame"), (world, "--world-frame")):
                if name not in frames_known:
                    raise FileFormatError(
                        f"{source}: frame {name!r} ({opt}) is not in /tf; frames: "
                        + (", ".join(sorted(frames_known)) or "none")
                    )
            info.update(world_frame=world, camera_frame=cam_frame)
            poses = [tf.lookup(world, cam_frame, t, max_pose_dt_s) for t in rgb_t]
        dt = np.array(depth_t)
        order = np.argsort(dt, kind="stable")
        match = associate_stamps(np.array(rgb_t), dt[order], max_dt_s=max_dt_s)
        refs: list[_FrameRef] = []
        skipped = {"no_depth": 0, "no_pose": 0}
        for i, t in enumerate(rgb_t):
            if match[i] < 0:
                skipped["no_depth"] += 1
                continue
            pose = poses[i]
            if pose is None:
                skipped["no_pose"] += 1
                continue
            refs.append(_FrameRef(i, t, pose, int(order[match[i]])))
        if not refs:
            raise no_frames_error(source, skipped)
        keyframes = None
        if key_cs:
            kidx = associate_stamps(np.array(keyframe_stamps), np.array(rgb_t), max_dt_s=1e-6)
            keyframes = tuple(sorted({int(k) for k in kidx if k >= 0}))
    finally:
        reader.close()

    def iterate(only: set[int] | None = None) -> Iterator[RecordedFrame]:
        chosen = refs if only is None else [r for r in refs if r.index in only]
        need_depth = {r.payload: r for r in chosen}
        by_rgb = {r.index: r for r in chosen}
        pending_rgb: dict[int, NDArray[np.uint8]] = {}
        pending_depth: dict[int, NDArray[np.float32]] = {}
        depth_for = {r.index: r.payload for r in chosen}
        waiting: dict[int, list[int]] = {}  # depth index -> rgb indices
        for r in chosen:
            waiting.setdefault(r.payload, []).append(r.index)
        i_rgb = i_depth = -1
        with rb.highlevel.AnyReader([src], default_typestore=typestore) as rd:
            conn_rgb = [c for c in rd.connections if c.topic == rgb_c.topic]
            conn_depth = [c for c in rd.connections if c.topic == depth_c.topic]
            ids_rgb = {c.id for c in conn_rgb}
            for conn, _, raw in rd.messages(connections=conn_rgb + conn_depth):
                if conn.id in ids_rgb:
                    i_rgb += 1
                    if i_rgb not in by_rgb:
                        continue
                    msg = rd.deserialize(raw, conn.msgtype)
                    pending_rgb[i_rgb] = _decode_color(msg, conn.msgtype, source)
                    ready = [i_rgb] if depth_for[i_rgb] in pending_depth else []
                else:
                    i_depth += 1
                    if i_depth not in need_depth:
                        continue
                    msg = rd.deserialize(raw, conn.msgtype)
                    pending_depth[i_depth] = _decode_depth(msg, conn.msgtype, source)
                    ready = [k for k in waiting[i_depth] if k in pending_rgb]
                for k in sorted(ready):
                    ref = by_rgb[k]
                    d_idx = ref.payload
                    yield RecordedFrame(
                        k, ref.stamp_s, pending_rgb.pop(k), pending_depth[d_idx], ref.camera2world
                    )
                    waiting[d_idx].remove(k)
                    if not waiting[d_idx]:
                        pending_depth.pop(d_idx, None)

    def decode(ref: _FrameRef) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
        for f in iterate({ref.index}):
            if f.index == ref.index:
                return f.rgb, f.depth
        raise FileFormatError(f"{source}: frame {ref.index} not found")  # pragma: no cover

    info["frames_on_topic"] = len(rgb_t)
    return Recording(
        source=source,
        kind="rosbag",
        intrinsics=cam,
        refs=refs,
        decode=decode,
        skipped=skipped,
        keyframes=keyframes,
        info=info,
        iterate=iterate,
    )


def _image_msg(image_type: Any, header: Any, data: NDArray[Any], encoding: str) -> Any:
    """A ``sensor_msgs/Image`` of the C-contiguous little-endian ``data`` (rows, cols[, 3])."""
    return image_type(
        header=header,
        height=data.shape[0],
        width=data.shape[1],
        encoding=encoding,
        is_bigendian=0,
        step=data.strides[0],
        data=data.view(np.uint8).ravel(),
    )


def write_rosbag(
    path: str | os.PathLike[str],
    frames: Iterable[RecordedFrame],
    *,
    intrinsics: CameraIntrinsics,
    keyframes: Iterable[int] | None = None,
    world_frame: str = "map",
    camera_frame: str = "camera_color_optical_frame",
    depth_encoding: str = "32FC1",
) -> Path:
    """Write frames as a ROS 2 bag folder with MCAP storage (standard message types).

    Topics: :data:`DEFAULT_TOPICS` (colour ``rgb8``, depth ``32FC1`` metres or ``16UC1``
    millimetres, ``CameraInfo``, ``PoseStamped`` of the optical frame in ``world_frame``, and
    ``/strive/keyframe`` headers at the keyframes' stamps). ``path`` must not exist yet.
    """
    rb = _rosbags()
    from rosbags.rosbag2 import StoragePlugin, Writer

    ts = rb.typesys.get_typestore(rb.typesys.Stores.ROS2_HUMBLE)
    T = ts.types
    Header = T["std_msgs/msg/Header"]
    Time = T["builtin_interfaces/msg/Time"]
    Image = T[_IMAGE]
    Info = T[_INFO]
    RoI = T["sensor_msgs/msg/RegionOfInterest"]
    PoseStamped = T["geometry_msgs/msg/PoseStamped"]
    Pose = T["geometry_msgs/msg/Pose"]
    Point = T["geometry_msgs/msg/Point"]
    Quat = T["geometry_msgs/msg/Quaternion"]
    enc = depth_encoding.upper()
    if enc not in ("32FC1", "16UC1"):
        raise FileFormatError(
            f"depth_encoding must be one of '32FC1', '16UC1'; got {depth_encoding!r}"
        )
    keys = set(keyframes) if keyframes is not None else set()
    cam = intrinsics
    k = np.array([cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0])
    p_mat = np.array([cam.fx, 0.0, cam.cx, 0.0, 0.0, cam.fy, cam.cy, 0.0, 0.0, 0.0, 1.0, 0.0])
    out = Path(path)
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c_rgb = w.add_connection(DEFAULT_TOPICS["rgb"], _IMAGE, typestore=ts)
        c_depth = w.add_connection(DEFAULT_TOPICS["depth"], _IMAGE, typestore=ts)
        c_info = w.add_connection(DEFAULT_TOPICS["camera_info"], _INFO, typestore=ts)
        c_pose = w.add_connection(
            DEFAULT_TOPICS["pose"], "geometry_msgs/msg/PoseStamped", typestore=ts
        )
        c_key = w.add_connection(DEFAULT_TOPICS["keyframe"], "std_msgs/msg/Header", typestore=ts)
        for f in frames:
            ns = int(round(f.stamp_s * 1e9))
            stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
            hdr = Header(stamp=stamp, frame_id=camera_frame)
            rgb = _image_msg(Image, hdr, np.ascontiguousarray(f.rgb, dtype=np.uint8), "rgb8")
            if enc == "32FC1":
                d = np.ascontiguousarray(f.depth, dtype="<f4")
            else:
                d = np.ascontiguousarray(depth_to_raw(f.depth, units_per_m=1000.0), dtype="<u2")
            dmsg = _image_msg(Image, hdr, d, "32FC1" if enc == "32FC1" else "16UC1")
            info = Info(
                header=hdr,
                height=cam.height,
                width=cam.width,
                distortion_model="plumb_bob",
                d=np.zeros(5),
                k=k,
                r=np.eye(3).ravel(),
                p=p_mat,
                binning_x=0,
                binning_y=0,
                roi=RoI(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False),
            )
            pos = f.camera2world.position
            qw, qx, qy, qz = f.camera2world.quaternion
            pose = PoseStamped(
                header=Header(stamp=stamp, frame_id=world_frame),
                pose=Pose(
                    position=Point(x=pos[0], y=pos[1], z=pos[2]),
                    orientation=Quat(x=qx, y=qy, z=qz, w=qw),
                ),
            )
            w.write(c_pose, ns, ts.serialize_cdr(pose, "geometry_msgs/msg/PoseStamped"))
            w.write(c_info, ns, ts.serialize_cdr(info, _INFO))
            w.write(c_depth, ns, ts.serialize_cdr(dmsg, _IMAGE))
            w.write(c_rgb, ns, ts.serialize_cdr(rgb, _IMAGE))
            if f.index in keys:
                w.write(
                    c_key,
                    ns,
                    ts.serialize_cdr(
                        Header(stamp=stamp, frame_id="keyframe"), "std_msgs/msg/Header"
                    ),
                )
    return out
