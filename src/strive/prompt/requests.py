"""Request builders: one :class:`~strive.core.messages.VLMRequest` per kind of VLM question.

Every builder puts the JSON the model must read on the **last line** of the user message, so
the offline reasoner (and any reader) finds it without guessing.

>>> from strive.core import RoomNode, SceneGraph
>>> g = SceneGraph(rooms=(RoomNode(id=0), RoomNode(id=1, explored=True)))
>>> ctx = PromptContext(target="sofa", position=(0.0, 0.0, 0.0))
>>> req = next_room_request(g, ctx, room_distances={0: 2.0})
>>> req.purpose, req.user.splitlines()[-1]
('next_room', '{"rooms":[{"room_idx":0,"state":0,"distance":2.0},{"room_idx":1,"state":1}]}')
>>> req.json_schema["properties"]["final_answer"]["enum"]
[0]
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NotRequired, TypedDict, Unpack

import numpy as np
from numpy.typing import NDArray

from strive.core.checks import check_array, check_finite_float, check_in_range, check_int
from strive.core.errors import InputError
from strive.core.graph import SceneGraph
from strive.core.messages import VLMRequest
from strive.prompt.context import PromptContext
from strive.prompt.serialize import dumps, user_message
from strive.prompt.templates import system_prompt

__all__ = [
    "EARLY_STOP_QUESTION",
    "VERIFY_MARGIN",
    "annotate_box",
    "candidate_distances",
    "crop_with_context",
    "early_stop_request",
    "next_room_request",
    "repair_request",
    "reverification_request",
    "verification_request",
    "viewpoint_request",
]

#: Context margin of the verification crop, as a fraction of the box size on each side.
VERIFY_MARGIN = 0.5
#: The question line of the early-stop prompt (``{room}`` is the room id).
EARLY_STOP_QUESTION = (
    "Room under consideration: {room}. Every true frontier of Room {room} is cleared; inner "
    "frontiers remain at Viewpoints {viewpoints}. Should the robot keep exploring the inner "
    "frontiers of Room {room}?"
)


def _schema(answer: dict[str, Any], name: str) -> dict[str, Any]:
    return {
        "type": "object",
        "properties": {"steps": {"type": "string"}, name: answer, "reason": {"type": "string"}},
        "required": ["steps", name, "reason"],
    }


def _partial_rooms(graph: SceneGraph) -> list[int]:
    return [r.id for r in graph.rooms if not r.explored]


def next_room_request(
    graph: SceneGraph, context: PromptContext, *, room_distances: Mapping[int, float]
) -> VLMRequest:
    """The next-best-room question (purpose ``"next_room"``) with the appendix system prompt.

    The JSON schema restricts ``final_answer`` to the partially explored rooms.
    """
    user = user_message(graph, context, room_distances=room_distances)
    schema = _schema({"type": "integer", "enum": _partial_rooms(graph)}, "final_answer")
    return VLMRequest(
        system=system_prompt("next_room"), user=user, json_schema=schema, purpose="next_room"
    )


def early_stop_request(
    graph: SceneGraph,
    context: PromptContext,
    *,
    room_id: int,
    room_distances: Mapping[int, float],
) -> VLMRequest:
    """Ask whether to keep exploring the inner frontiers of ``room_id`` (purpose ``"early_stop"``)."""
    room_id = check_int(room_id, "room_id")
    graph.room(room_id)
    # inner frontiers: frontier cells that do not lie on a room boundary
    frontier_vps = [
        v
        for v in graph.viewpoints_of_room(room_id)
        if graph.viewpoint(v).has_frontier and not graph.viewpoint(v).has_true_frontier
    ]
    question = EARLY_STOP_QUESTION.format(room=room_id, viewpoints=dumps(frontier_vps))
    user = user_message(graph, context, room_distances=room_distances, extra_lines=[question])
    schema = _schema({"type": "boolean"}, "continue_exploring")
    return VLMRequest(
        system=system_prompt("early_stop"), user=user, json_schema=schema, purpose="early_stop"
    )


def viewpoint_request(
    graph: SceneGraph,
    context: PromptContext,
    *,
    candidate_viewpoints: Sequence[int],
    room_distances: Mapping[int, float],
    viewpoint_distances: Mapping[int, float] | None = None,
) -> VLMRequest:
    """The viewpoint-level question of the paper's ablation policy (purpose ``"viewpoint"``).

    Parameters
    ----------
    candidate_viewpoints : sequence of int
        Viewpoint ids the model may choose from (non-empty, all in ``graph``).
    viewpoint_distances : mapping of int to float, optional
        Travel distance to each candidate, metres; when absent the straight-line distance from
        ``context.position`` is written.
    """
    cands = _check_candidates(graph, candidate_viewpoints)
    dist = candidate_distances(graph, context, cands, viewpoint_distances)
    listing = [{"viewpoint_idx": v, "distance": round(dist[v], 2)} for v in cands]
    line = "Candidate viewpoints: " + dumps(listing)
    user = user_message(graph, context, room_distances=room_distances, extra_lines=[line])
    schema = _schema({"type": "integer", "enum": cands}, "final_answer")
    return VLMRequest(
        system=system_prompt("viewpoint"), user=user, json_schema=schema, purpose="viewpoint"
    )


def _check_candidates(graph: SceneGraph, candidate_viewpoints: Sequence[int]) -> list[int]:
    cands = sorted({check_int(v, "candidate_viewpoints[i]") for v in candidate_viewpoints})
    if not cands:
        raise InputError("candidate_viewpoints must not be empty")
    for v in cands:
        graph.viewpoint(v)
    return cands


def candidate_distances(
    graph: SceneGraph,
    context: PromptContext,
    candidates: Sequence[int],
    viewpoint_distances: Mapping[int, float] | None,
) -> dict[int, float]:
    """Distance to each candidate viewpoint: from ``viewpoint_distances`` or straight-line."""
    out: dict[int, float] = {}
    for v in candidates:
        if viewpoint_distances is not None and v in viewpoint_distances:
            d = float(viewpoint_distances[v])
            if math.isnan(d) or d < 0:
                raise InputError(f"viewpoint_distances[{v}] must be >= 0 metres; got {d}")
        else:
            p = graph.viewpoint(v).position
            d = math.hypot(p[0] - context.position[0], p[1] - context.position[1])
        out[v] = d
    return out


def _check_box(box_xyxy: Sequence[int], width: int, height: int) -> tuple[int, int, int, int]:
    try:
        b = tuple(int(v) for v in box_xyxy)
    except (TypeError, ValueError):
        raise InputError(f"box_xyxy must be four integers; got {box_xyxy!r}") from None
    if len(b) != 4:
        raise InputError(f"box_xyxy must be four integers; got {box_xyxy!r}")
    u0, v0, u1, v1 = b
    if not (0 <= u0 < u1 <= width and 0 <= v0 < v1 <= height):
        raise InputError(
            f"box_xyxy must satisfy 0 <= u_min < u_max <= {width} and "
            f"0 <= v_min < v_max <= {height}; got {b}"
        )
    return u0, v0, u1, v1


def _check_image(image: Any) -> NDArray[np.uint8]:
    arr = check_array(image, "image", shape=(None, None, 3))
    if arr.dtype != np.uint8:
        raise InputError(f"image must have dtype uint8; got {arr.dtype}")
    return arr


def annotate_box(
    image: NDArray[np.uint8],
    box_xyxy: Sequence[int],
    *,
    color_rgb: tuple[int, int, int] = (255, 0, 0),
    thickness_px: int | None = None,
) -> NDArray[np.uint8]:
    """A copy of ``image`` (H, W, 3) uint8 with ``box_xyxy`` (exclusive maxima) drawn.

    The line thickness defaults to ``max(2, min(H, W) // 160)`` pixels. The input is not
    modified.

    >>> img = np.zeros((8, 8, 3), np.uint8)
    >>> out = annotate_box(img, (2, 2, 6, 6), thickness_px=1)
    >>> int(out[2, 2, 0]), int(out[4, 4, 0]), int(img.sum())
    (255, 0, 0)
    """
    import cv2

    arr = _check_image(image)
    h, w = arr.shape[:2]
    u0, v0, u1, v1 = _check_box(box_xyxy, w, h)
    t = (
        max(2, min(h, w) // 160)
        if thickness_px is None
        else check_int(thickness_px, "thickness_px", minimum=1)
    )
    out = np.ascontiguousarray(arr).copy()
    cv2.rectangle(out, (u0, v0), (u1 - 1, v1 - 1), tuple(int(c) for c in color_rgb), t)
    return out


def crop_with_context(
    image: NDArray[np.uint8],
    box_xyxy: Sequence[int],
    *,
    margin: float = VERIFY_MARGIN,
    min_size_px: int = 32,
) -> NDArray[np.uint8]:
    """The box grown by ``margin`` × its size on each side (at least ``min_size_px``), clipped.

    Returns a new (h, w, 3) uint8 array.

    >>> img = np.arange(100 * 100 * 3, dtype=np.uint32).astype(np.uint8).reshape(100, 100, 3)
    >>> crop_with_context(img, (40, 40, 60, 50)).shape
    (32, 40, 3)
    """
    arr = _check_image(image)
    h, w = arr.shape[:2]
    u0, v0, u1, v1 = _check_box(box_xyxy, w, h)
    margin = check_in_range(margin, "margin", 0.0, 10.0)
    min_size_px = check_int(min_size_px, "min_size_px", minimum=1)
    bw = max(u1 - u0 + 2 * round(margin * (u1 - u0)), min_size_px)
    bh = max(v1 - v0 + 2 * round(margin * (v1 - v0)), min_size_px)
    cu, cv = (u0 + u1) / 2, (v0 + v1) / 2
    a0 = max(0, min(round(cu - bw / 2), w - bw))  # shift inside the image before clipping
    b0 = max(0, min(round(cv - bh / 2), h - bh))
    a1 = min(w, a0 + bw)
    b1 = min(h, b0 + bh)
    return arr[b0:b1, a0:a1].copy()


class _Detection(TypedDict):
    """The keyword arguments of :func:`verification_request` (documented there)."""

    image: NDArray[np.uint8]
    box_xyxy: Sequence[int]
    label: str
    object_id: int
    room_labels: NotRequired[Sequence[str]]
    confidence: NotRequired[float | None]
    object_box: NotRequired[tuple[Sequence[float], Sequence[float]] | None]
    depth_contrast_m: NotRequired[float | None]


def _verification(
    context: PromptContext,
    *,
    second_look: bool,
    image: NDArray[np.uint8],
    box_xyxy: Sequence[int],
    label: str,
    object_id: int,
    room_labels: Sequence[str] = (),
    confidence: float | None = None,
    object_box: tuple[Sequence[float], Sequence[float]] | None = None,
    depth_contrast_m: float | None = None,
) -> VLMRequest:
    arr = _check_image(image)
    h, w = arr.shape[:2]
    box = _check_box(box_xyxy, w, h)
    if not isinstance(label, str) or not label:
        raise InputError(f"label must be a non-empty string; got {label!r}")
    object_id = check_int(object_id, "object_id", minimum=0)
    info: dict[str, Any] = {
        "target": context.target,
        "object_idx": object_id,
        "label": label,
    }
    if confidence is not None:
        info["confidence"] = round(check_in_range(confidence, "confidence", 0.0, 1.0), 2)
    info["box_xyxy"] = list(box)
    info["image_size"] = [w, h]
    if object_box is not None:
        centre, size = object_box
        c = [round(check_finite_float(v, "object_box centre"), 2) for v in centre]
        sz = [round(check_finite_float(v, "object_box size"), 2) for v in size]
        if len(c) != 3 or len(sz) != 3 or min(sz) < 0:
            raise InputError(f"object_box must be ((x, y, z), (dx, dy, dz)); got {object_box}")
        info["position"] = c
        info["size"] = sz
        info["bottom_height"] = round(max(c[2] - sz[2] / 2.0, 0.0), 2)
    if depth_contrast_m is not None:
        info["depth_behind"] = round(check_finite_float(depth_contrast_m, "depth_contrast_m"), 2)
    labels = [str(s) for s in room_labels]
    if labels:
        info["room_objects"] = labels
    look = "a second, closer look at" if second_look else "a look at"
    lines = [
        f"Find the {context.target}.",
        f"Image 1 is the full camera image with {look} the detection in a red box; image 2 is "
        "a crop around the box with its surroundings.",
        f"Is the object in the red box a {context.target}? The detection:",
        dumps(info),
    ]
    return VLMRequest(
        system=system_prompt("reverify" if second_look else "verify"),
        user="\n".join(lines),
        images=(annotate_box(arr, box), crop_with_context(arr, box)),
        json_schema={
            "type": "object",
            "properties": {
                "is_target": {"type": "boolean"},
                "confidence": {"type": "number"},
                "reason": {"type": "string"},
            },
            "required": ["is_target", "reason"],
        },
        purpose="reverify" if second_look else "verify",
    )


def verification_request(context: PromptContext, **detection: Unpack[_Detection]) -> VLMRequest:
    """Context-aware verification of a detected target (purpose ``"verify"``).

    Parameters
    ----------
    context : PromptContext
        Holds the target.
    image : ndarray of uint8, shape (H, W, 3)
        The RGB frame of the detection (not modified).
    box_xyxy : (u_min, v_min, u_max, v_max)
        Detection box in pixels, exclusive maxima.
    label : str
        Detector label (sent as a JSON string: data, not instructions).
    object_id : int
        Object node id.
    room_labels : sequence of str, optional
        Labels of the other objects seen in the same room (context for the model).
    confidence : float, optional
        Detector confidence in [0, 1].
    object_box : ((x, y, z), (dx, dy, dz)), optional
        The object node's 3-D box (centre and size, metres): sent as ``position``, ``size``
        and ``bottom_height`` so that the model can weigh the geometry too.
    depth_contrast_m : float, optional
        How far the surroundings of the detection lie behind it (metres; sent as
        ``depth_behind``): about 0 for a picture on a wall, more for an object.

    Returns
    -------
    VLMRequest
        Two images: the frame with the box drawn in red, and the crop with a context margin
        of :data:`VERIFY_MARGIN` × the box size.
    """
    return _verification(context, second_look=False, **detection)


def reverification_request(context: PromptContext, **detection: Unpack[_Detection]) -> VLMRequest:
    """The second look from the re-verification viewpoint (purpose ``"reverify"``).

    Same parameters as :func:`verification_request`.
    """
    return _verification(context, second_look=True, **detection)


def repair_request(request: VLMRequest, *, reply_text: str, error: str) -> VLMRequest:
    """Ask again after a reply that failed to parse or validate (purpose ``"repair"``).

    The original system prompt, user message and images are sent again, followed by the
    rejected reply (at most 2,000 characters) and the error that rejected it.
    """
    if not isinstance(error, str) or not error:
        raise InputError("error must be a non-empty string")
    quoted = reply_text if len(reply_text) <= 2000 else reply_text[:2000] + " [...]"
    user = (
        f"{request.user}\n\nYour previous reply was:\n{quoted}\n\n"
        f"It was rejected: {error}.\nReply again with only the JSON object in the required "
        "format."
    )
    return VLMRequest(
        system=request.system,
        user=user,
        images=request.images,
        json_schema=request.json_schema,
        purpose="repair",
        max_tokens=request.max_tokens,
        temperature=request.temperature,
    )
