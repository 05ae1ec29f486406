"""The offline reasoner: answers the paper's prompts from the JSON in their text, no network.

It reads only what a real VLM would read: the system prompt and the user text (it is never
handed the graph). It finds the scene JSON line, the target (``Find the <target>.``) and the
question lines the request builders write, applies the co-occurrence statistics of
:mod:`strive.vlm.stats`, and replies in the paper's JSON format. It cannot see pixels: for
verification it judges only from the detector label, its confidence and the labels of the other
objects in the room that the prompt lists.

Rules (all documented in docs/vlm.md):

* **next room**: for each partially explored room, ``p`` = noisy-or of ``P(target | labels
  seen in the room)`` and the best confidence of a non-rejected object labelled as the target
  there; ``score = p / (distance + room_cost_m)`` (probability of success per metre, with
  ``room_cost_m`` the cost of exploring a room once there); the best score wins, ties by
  distance, then id. Rooms without a distance score 0.
* **early stop**: keep exploring the room iff it still has viewpoints with frontiers and the
  target, not seen in the explored part, still hides behind the occlusions with probability
  ``p h / (p h + 1 - p) >= continue_threshold`` (``p = P(target | labels in the room)``,
  ``h = inner_hidden_share``).
* **verification**: reject unless the label names the target; on the second look (from the
  re-verification viewpoint) reject a detection that is still flat and hangs on a wall (thinner
  than 0.1 m, bottom above 1.0 m) unless the target can be such a thing (a TV, a picture ...);
  else accept iff ``sigmoid(logit(c) + w (logit(P(target | room labels)) − logit(P(target))))``
  reaches ``accept_threshold`` (``c`` the confidence sent, 0.5 when not sent; ``P(target)``
  the label-free rate; ``w = context_weight``): the room raises or lowers the detection's odds,
  it never accepts a weak detection on its own.
* **viewpoint**: ``score = p / (distance + 1 m)`` with ``p`` from the labels seen from the
  viewpoint and in its room, halved when the viewpoint has no frontier.

With ``temperature > 0`` in the request and an ``rng``, log-scores get Gumbel noise times the
temperature (sampling instead of argmax); otherwise the reasoner is deterministic.

>>> from strive.core import RoomNode, SceneGraph
>>> from strive.prompt import PromptContext, next_room_request
>>> g = SceneGraph(rooms=(RoomNode(id=0), RoomNode(id=1)))
>>> req = next_room_request(g, PromptContext(target="bed", position=(0, 0, 0)),
...                         room_distances={0: 9.0, 1: 2.0})
>>> reply = OfflineReasoner().complete(req)
>>> reply.parsed["final_answer"], reply.meta["estimated_tokens"]
(1, True)
"""

from __future__ import annotations

import json
import math
import os
import re
import time
from collections.abc import Iterable, Mapping
from typing import Any, Literal

import numpy as np

from strive.core.checks import check_in_range, check_option, check_positive
from strive.core.errors import InputError, VLMResponseError
from strive.prompt.templates import TEMPLATE_NAMES, system_prompt
from strive.protocols import VLMRequest, VLMResponse
from strive.vlm.stats import CooccurrenceStats, same_label

__all__ = [
    "CHARS_PER_TOKEN",
    "IMAGE_TOKENS",
    "REASONER_OPTIONS",
    "OfflineReasoner",
    "estimate_tokens",
    "parse_reasoner_options",
]

#: Characters per token of :func:`estimate_tokens` (the usual rule of thumb for English/JSON).
CHARS_PER_TOKEN = 4
#: Tokens counted per image (Gemini's fixed cost for an image up to 384 px; a round figure).
IMAGE_TOKENS = 258

_TARGET = re.compile(r"^Find the (.+)\.$", re.MULTILINE)
_IN_ROOM = re.compile(r"in Room (\d+)\.")
_ROOM_Q = re.compile(r"^Room under consideration: (\d+)\.", re.MULTILINE)
_CANDIDATES = "Candidate viewpoints: "


def estimate_tokens(text: str) -> int:
    """Estimated token count: ``ceil(len(text) / 4)`` characters (0 for empty text).

    >>> estimate_tokens(""), estimate_tokens("abcd"), estimate_tokens("abcde")
    (0, 1, 2)
    """
    return -(-len(text) // CHARS_PER_TOKEN)


def _json_lines(text: str) -> Iterable[dict[str, Any]]:
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("{") and s.endswith("}"):
            try:
                value = json.loads(s)
            except json.JSONDecodeError:
                continue
            if isinstance(value, dict):
                yield value


def _find_scene(text: str) -> dict[str, Any]:
    for value in _json_lines(text):
        if value.keys() <= {"objects", "viewpoints", "rooms"}:
            return value
    raise VLMResponseError("offline reasoner: the request carries no scene JSON line")


def _find_detection(text: str) -> dict[str, Any]:
    for value in _json_lines(text):
        if "label" in value and "box_xyxy" in value:
            return value
    raise VLMResponseError("offline reasoner: the request carries no detection JSON line")


class _Scene:
    """Index of the prompt JSON (what the model was sent, not the graph)."""

    def __init__(self, data: Mapping[str, Any]) -> None:
        self.objects = {int(o["object_idx"]): o for o in data.get("objects", [])}
        self.viewpoints = {int(v["viewpoint_idx"]): v for v in data.get("viewpoints", [])}
        self.rooms = {int(r["room_idx"]): r for r in data.get("rooms", [])}
        self.room_of_vp = {
            int(v): rid for rid, r in self.rooms.items() for v in r.get("viewpoints", [])
        }

    def objects_of_viewpoints(self, vps: Iterable[int]) -> list[Mapping[str, Any]]:
        ids: set[int] = set()
        for v in vps:
            vp = self.viewpoints.get(int(v))
            if vp is None:
                continue
            for o in vp.get("objects", []):
                if isinstance(o, Mapping):  # the nested variant
                    ids.add(int(o["object_idx"]))
                    self.objects.setdefault(int(o["object_idx"]), o)
                else:
                    ids.add(int(o))
        return [self.objects[i] for i in sorted(ids) if i in self.objects]

    def room_objects(self, room_id: int) -> list[Mapping[str, Any]]:
        return self.objects_of_viewpoints(self.rooms.get(room_id, {}).get("viewpoints", []))


def _labels(objects: Iterable[Mapping[str, Any]]) -> list[str]:
    return [str(o.get("class", "")) for o in objects if o.get("class")]


def _confidences(objects: Iterable[Mapping[str, Any]]) -> list[float]:
    """The confidence of each object :func:`_labels` lists (1.0 where none was sent)."""
    return [float(o.get("confidence", 1.0)) for o in objects if o.get("class")]


def _target_conf(objects: Iterable[Mapping[str, Any]], target: str) -> float:
    best = 0.0
    for o in objects:
        if not o.get("rejected") and same_label(str(o.get("class", "")), target):
            best = max(best, float(o.get("confidence", 0.0)))
    return best


def _logit(p: float) -> float:
    q = min(max(float(p), 0.01), 0.99)
    return math.log(q / (1.0 - q))


def _sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x))


def _noisy_or(a: float, b: float) -> float:
    return 1.0 - (1.0 - a) * (1.0 - b)


#: Labels of things that may be flat and hang on a wall (the geometric check lets them pass).
FLAT_WALL_LABELS = frozenset(
    {
        "tv_monitor",
        "television",
        "tv",
        "monitor",
        "painting",
        "picture",
        "poster",
        "mirror",
        "clock",
        "wall clock",
        "whiteboard",
        "window",
        "curtain",
        "towel",
        "shelf",
    }
)

#: A detection thinner than this (horizontal extent, metres) ...
FLAT_MAX_DEPTH_M = 0.1
#: ... whose lowest point is higher than this above the floor counts as a flat wall object:
#: pictures hang at eye level, while furniture tops (tables, counters) end at about 1 m.
FLAT_MIN_BOTTOM_M = 1.0
#: Surroundings closer behind a detection than this (metres) make it coplanar with them.
COPLANAR_M = 0.05


def _flat_on_wall(det: Mapping[str, Any]) -> tuple[float, float] | None:
    """``(depth, bottom height)`` when the detection's 3-D box is flat and wall-mounted."""
    size = det.get("size")
    bottom = det.get("bottom_height")
    if not isinstance(size, list) or len(size) != 3 or not isinstance(bottom, int | float):
        return None
    try:
        depth = min(float(size[0]), float(size[1]))
    except (TypeError, ValueError):
        return None
    if depth < FLAT_MAX_DEPTH_M and float(bottom) > FLAT_MIN_BOTTOM_M:
        return depth, float(bottom)
    return None


class OfflineReasoner:
    """A :class:`~strive.protocols.VLM` that reasons from co-occurrence statistics.

    Parameters
    ----------
    statistics : path, optional
        A statistics file written by ``scripts/build_cooccurrence.py``; default: the one
        shipped in the package.
    rng : numpy.random.Generator, optional
        Source of the Gumbel noise used when a request has ``temperature > 0``; without it the
        reasoner is deterministic at every temperature.
    room_cost_m : float, optional
        Cost of exploring a room once reached, metres (next-room score denominator).
    continue_threshold : float, optional
        Early stop: keep exploring the inner frontiers when the probability that the target
        hides behind them reaches this: ``p h / (p h + 1 - p)`` with ``p = P(target | room
        labels)`` and ``h = inner_hidden_share``.
    accept_threshold : float, optional
        Verification: accept when the context-adjusted confidence reaches this.
    inner_hidden_share : float, optional
        Share of a room that its inner frontiers (occlusions behind furniture) can hide.
    context_weight : float, optional
        Verification: weight of the room context on the log-odds of the confidence.
    evidence : {"labels", "confidence"}, optional
        How the labels of a room's objects count for ``P(target | labels)`` (next room, early
        stop, viewpoint): ``"labels"`` (default) every known label at full weight;
        ``"confidence"`` each label weighted by its object's detection confidence
        (:meth:`~strive.vlm.stats.CooccurrenceStats.room_type_posterior`), so that one weak
        detection cannot decide what a room is.
    """

    model = "strive-offline"

    def __init__(
        self,
        *,
        statistics: str | os.PathLike[str] | None = None,
        rng: np.random.Generator | None = None,
        room_cost_m: float = 3.0,
        continue_threshold: float = 0.5,
        accept_threshold: float = 0.6,
        inner_hidden_share: float = 0.2,
        context_weight: float = 0.5,
        evidence: Literal["labels", "confidence"] = "labels",
    ) -> None:
        self.stats = CooccurrenceStats.load(statistics)
        self.rng = rng
        self.room_cost_m = check_positive(room_cost_m, "room_cost_m", allow_zero=True)
        self.continue_threshold = check_in_range(continue_threshold, "continue_threshold", 0, 1)
        self.accept_threshold = check_in_range(accept_threshold, "accept_threshold", 0, 1)
        self.inner_hidden_share = check_in_range(inner_hidden_share, "inner_hidden_share", 0, 1)
        self.context_weight = check_positive(context_weight, "context_weight", allow_zero=True)
        self.evidence = check_option(evidence, "evidence", ("labels", "confidence"))
        self._kinds = {system_prompt(n): n for n in TEMPLATE_NAMES}

    # dispatch ---------------------------------------------------------------------------
    def _kind(self, request: VLMRequest) -> str:
        if request.purpose in ("verify", "reverify"):
            return "verify"
        if request.purpose in TEMPLATE_NAMES:
            return request.purpose
        kind = self._kinds.get(request.system)
        if kind is not None:
            return "verify" if kind == "reverify" else kind
        if '"box_xyxy"' in request.user:
            return "verify"
        if _CANDIDATES in request.user:
            return "viewpoint"
        if _ROOM_Q.search(request.user):
            return "early_stop"
        return "next_room"

    def complete(self, request: VLMRequest) -> VLMResponse:
        """Answer ``request`` in the paper's JSON format; tokens are estimated (``meta``).

        Raises
        ------
        VLMResponseError
            The request text lacks what the question needs (no scene JSON, no target).
        """
        t0 = time.perf_counter()
        found = _TARGET.search(request.user)
        if found is None:
            raise VLMResponseError("offline reasoner: the request has no 'Find the <target>.' line")
        target = found.group(1)
        kind = self._kind(request)
        temperature = max(0.0, float(request.temperature))
        try:
            if kind == "verify":
                parsed = self._verify(target, _find_detection(request.user))
            else:
                scene = _Scene(_find_scene(request.user))
                if kind == "early_stop":
                    parsed = self._early_stop(target, scene, request.user)
                elif kind == "viewpoint":
                    parsed = self._viewpoint(target, scene, request.user, temperature)
                else:
                    parsed = self._next_room(target, scene, temperature)
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            if isinstance(exc, VLMResponseError):
                raise
            raise VLMResponseError(
                f"offline reasoner: malformed {kind} request JSON ({type(exc).__name__}: {exc})"
            ) from None
        text = json.dumps(parsed, ensure_ascii=True)
        prompt = estimate_tokens(request.system) + estimate_tokens(request.user)
        prompt += IMAGE_TOKENS * len(request.images)
        return VLMResponse(
            text=text,
            parsed=parsed,
            prompt_tokens=prompt,
            completion_tokens=estimate_tokens(text),
            latency_s=time.perf_counter() - t0,
            model=self.model,
            meta={"provider": "offline", "estimated_tokens": True, "kind": kind},
        )

    # scoring ----------------------------------------------------------------------------
    def _p_objects(self, target: str, objects: list[Mapping[str, Any]]) -> float:
        """``P(target | the objects' labels)``, weighted as ``evidence`` says."""
        weights = _confidences(objects) if self.evidence == "confidence" else None
        return self.stats.target_probability(target, _labels(objects), weights)

    def _pick(self, scores: Mapping[int, float], tiebreak: Mapping[int, float], t: float) -> int:
        keys = sorted(scores)
        if t > 0 and self.rng is not None:
            noise = self.rng.gumbel(size=len(keys))
            noisy = {
                k: math.log(max(scores[k], 1e-12)) + t * float(n)
                for k, n in zip(keys, noise, strict=True)
            }
            return max(keys, key=lambda k: (noisy[k], -tiebreak.get(k, math.inf), -k))
        return max(keys, key=lambda k: (scores[k], -tiebreak.get(k, math.inf), -k))

    def _next_room(self, target: str, scene: _Scene, temperature: float) -> dict[str, Any]:
        partial = sorted(r for r, room in scene.rooms.items() if not room.get("state"))
        if not partial:
            raise VLMResponseError("offline reasoner: no partially explored room in the JSON")
        scores: dict[int, float] = {}
        dist: dict[int, float] = {}
        steps = []
        for rid in partial:
            objs = scene.room_objects(rid)
            labels = _labels(objs)
            p = _noisy_or(self._p_objects(target, objs), _target_conf(objs, target))
            d = float(scene.rooms[rid].get("distance", math.inf))
            dist[rid] = d
            scores[rid] = p / (d + self.room_cost_m) if math.isfinite(d) else 0.0
            seen = ", ".join(sorted(set(labels))[:6]) or "nothing yet"
            steps.append(
                f"Room {rid}: P({target})={p:.2f} given {seen}; distance {d:.2f} m; "
                f"score {scores[rid]:.3f}."
            )
        best = self._pick(scores, dist, temperature)
        return {
            "steps": " ".join(steps),
            "final_answer": best,
            "reason": f"Room {best} has the best chance of containing the {target} per metre "
            "of travel.",
        }

    def _early_stop(self, target: str, scene: _Scene, user: str) -> dict[str, Any]:
        found = _ROOM_Q.search(user)
        if found is None:
            raise VLMResponseError("offline reasoner: the early-stop request names no room")
        rid = int(found.group(1))
        objs = scene.room_objects(rid)
        labels = _labels(objs)
        p = self._p_objects(target, objs)
        vps = scene.rooms.get(rid, {}).get("viewpoints", [])
        frontier = any(scene.viewpoints.get(int(v), {}).get("has_frontier") for v in vps)
        # The target has not been seen in the explored part of the room: it is still there
        # only if it hides behind the occlusions, a small share h of the room.
        h = self.inner_hidden_share
        posterior = p * h / (p * h + (1.0 - p)) if p < 1.0 else 1.0
        keep = frontier and posterior >= self.continue_threshold
        seen = ", ".join(sorted(set(labels))[:8]) or "nothing"
        return {
            "steps": f"Room {rid} shows {seen}; P({target} in the room)={p:.2f}; not seen so "
            f"far, so P(hidden behind the inner frontiers)={posterior:.2f}; "
            f"inner frontiers left: {'yes' if frontier else 'no'}.",
            "continue_exploring": keep,
            "reason": (
                f"A {target} is likely hidden in Room {rid}."
                if keep
                else f"A {target} is unlikely behind the remaining occlusions of Room {rid}."
            ),
        }

    def _verify(self, target: str, det: Mapping[str, Any]) -> dict[str, Any]:
        label = str(det.get("label", ""))
        if not same_label(label, target):
            return {
                "is_target": False,
                "confidence": 0.9,
                "reason": f"The detector label {label!r} does not name the {target}.",
            }
        # A picture is flat, hangs on a wall and is coplanar with the wall around it. The 3-D
        # box of one sighting may hold a single face of a real object, so the shape test needs
        # the depth of the surroundings too.
        behind = det.get("depth_behind")
        coplanar = isinstance(behind, int | float) and abs(float(behind)) < COPLANAR_M
        flat = _flat_on_wall(det) if coplanar else None
        if flat is not None and not any(same_label(target, f) for f in FLAT_WALL_LABELS):
            return {
                "is_target": False,
                "confidence": 0.8,
                "reason": f"The detection is flat ({flat[0]:.2f} m deep) and hangs "
                f"{flat[1]:.2f} m above the floor: more likely a picture of a {target}.",
            }
        conf = float(det.get("confidence", 0.5))
        room = [str(s) for s in det.get("room_objects", [])]
        others = [s for s in room if not same_label(s, target)]
        p_ctx = self.stats.target_probability(target, others)
        p_base = self.stats.target_probability(target, [])
        # the room shifts the detection's odds by how much it raises or lowers the target's
        # chance against a room of which nothing is known (half weight: context is weak)
        shift = self.context_weight * (_logit(p_ctx) - _logit(p_base))
        support = _sigmoid(_logit(conf) + shift)
        ok = support >= self.accept_threshold
        return {
            "is_target": ok,
            "confidence": round(support if ok else 1.0 - support, 2),
            "reason": f"Detector confidence {conf:.2f} and room context P={p_ctx:.2f} give "
            f"support {support:.2f} ({'>=' if ok else '<'} {self.accept_threshold:.2f}).",
        }

    def _viewpoint(
        self, target: str, scene: _Scene, user: str, temperature: float
    ) -> dict[str, Any]:
        listing: list[dict[str, Any]] = []
        for line in user.splitlines():
            if line.startswith(_CANDIDATES):
                listing = json.loads(line[len(_CANDIDATES) :])
                break
        if not listing:
            raise VLMResponseError("offline reasoner: the viewpoint request lists no candidates")
        scores: dict[int, float] = {}
        dist: dict[int, float] = {}
        for item in listing:
            v = int(item["viewpoint_idx"])
            d = float(item.get("distance", math.inf))
            dist[v] = d
            objs = scene.objects_of_viewpoints([v])
            rid = scene.room_of_vp.get(v)
            if rid is not None:
                objs = objs + scene.room_objects(rid)
            p = _noisy_or(self._p_objects(target, objs), _target_conf(objs, target))
            if not scene.viewpoints.get(v, {}).get("has_frontier", True):
                p *= 0.5
            scores[v] = p / (d + 1.0) if math.isfinite(d) else 0.0
        best = self._pick(scores, dist, temperature)
        return {
            "steps": " ".join(f"Viewpoint {v}: score {s:.3f}." for v, s in sorted(scores.items())),
            "final_answer": best,
            "reason": f"Viewpoint {best} best trades the chance of seeing the {target} "
            "against travel.",
        }


#: The :class:`OfflineReasoner` parameters a run may set by name (``strive eval
#: --reasoner-option NAME=VALUE``), with the type of their value.
REASONER_OPTIONS: dict[str, type] = {
    "room_cost_m": float,
    "continue_threshold": float,
    "accept_threshold": float,
    "inner_hidden_share": float,
    "context_weight": float,
    "evidence": str,
}


def parse_reasoner_options(items: Iterable[str]) -> dict[str, float | str]:
    """``NAME=VALUE`` strings to :class:`OfflineReasoner` keyword arguments, checked.

    >>> parse_reasoner_options(["room_cost_m=2", "evidence=confidence"])
    {'room_cost_m': 2.0, 'evidence': 'confidence'}

    Raises
    ------
    InputError
        An item is not ``NAME=VALUE``, names no :data:`REASONER_OPTIONS` entry or repeats
        one, or its value is not a number where one is needed or out of the parameter's range
        (the message names the parameter).
    """
    out: dict[str, float | str] = {}
    for item in items:
        name, sep, value = str(item).partition("=")
        name = name.strip()
        if not sep or not name:
            raise InputError(f"reasoner option {item!r}: expected NAME=VALUE")
        kind = REASONER_OPTIONS.get(name)
        if kind is None:
            raise InputError(
                f"reasoner option {name!r}: not an offline reasoner parameter "
                f"(one of {', '.join(REASONER_OPTIONS)})"
            )
        if name in out:
            raise InputError(f"reasoner option {name!r}: given twice")
        if kind is float:
            try:
                out[name] = float(value)
            except ValueError:
                raise InputError(
                    f"reasoner option {name}: expected a number; got {value!r}"
                ) from None
        else:
            out[name] = value.strip()
    checked: dict[str, Any] = out
    try:
        OfflineReasoner(**checked)  # its range checks name the parameter
    except InputError as exc:
        raise InputError(f"reasoner option {exc}") from None
    return out
