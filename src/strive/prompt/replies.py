"""Reply models and a tolerant parser for what VLMs actually send back.

:func:`parse_reply` finds the JSON object in a reply (inside a code fence, after or before
prose, with single quotes or Python literals), normalises key spellings (``"Final Answer"``,
``finalAnswer``) and validates it with a pydantic model. Integer answers may arrive as
``"Room 3"``, ``"3"`` or ``3.0``; booleans as ``"yes"``/``"no"``. Anything it cannot read
raises :class:`~strive.core.errors.VLMResponseError` with a message fit to quote back to the
model in a repair request.

>>> parse_reply('Sure!\\n```json\\n{"steps": "...", "final_answer": "Room 3", "reason": "x"}\\n```',
...             RoomChoiceReply).final_answer
3
>>> parse_reply("{'is_target': 'yes', 'reason': 'looks like a bed'}", VerificationReply).is_target
True
"""

from __future__ import annotations

import ast
import json
import re
from typing import Annotated, Any, TypeVar

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
)

from strive.core.errors import VLMResponseError

__all__ = [
    "EarlyStopReply",
    "ReplyModel",
    "RoomChoiceReply",
    "VerificationReply",
    "ViewpointChoiceReply",
    "extract_json_object",
    "parse_reply",
]

_INT_IN_TEXT = re.compile(r"-?\d+")
_TRUE = {"true", "yes", "y", "1", "continue", "accept", "accepted"}
_FALSE = {"false", "no", "n", "0", "stop", "reject", "rejected"}


def _to_int(v: Any) -> Any:
    if isinstance(v, bool):
        raise ValueError("must be an integer id, not a boolean")
    if isinstance(v, float) and v.is_integer():
        return int(v)
    if isinstance(v, str):
        found = _INT_IN_TEXT.findall(v)
        if len(found) == 1:
            return int(found[0])
        if len(found) > 1:
            raise ValueError(f"final_answer {v!r} names more than one number")
    if isinstance(v, list) and len(v) == 1:
        return _to_int(v[0])
    return v


def _to_bool(v: Any) -> Any:
    if isinstance(v, str):
        word = v.strip().strip(".!").lower()
        if word in _TRUE:
            return True
        if word in _FALSE:
            return False
    return v


def _to_text(v: Any) -> Any:
    if isinstance(v, list):
        return "\n".join(str(s) for s in v)
    if isinstance(v, dict):
        return json.dumps(v, ensure_ascii=False)
    return v


#: The lenient field types of the replies: what the model wrote, converted before validation.
_Text = Annotated[str, BeforeValidator(_to_text)]
_Index = Annotated[int, BeforeValidator(_to_int)]
_YesNo = Annotated[bool, BeforeValidator(_to_bool)]


class ReplyModel(BaseModel):
    """Base of the reply models: unknown keys are ignored, ``steps``/``reason`` become text."""

    model_config = ConfigDict(frozen=True, extra="ignore")

    steps: _Text = ""
    reason: _Text = ""


class _IndexChoiceReply(ReplyModel):
    """A reply whose ``final_answer`` is the index of one of the listed candidates."""

    final_answer: _Index


class RoomChoiceReply(_IndexChoiceReply):
    """Next-best-room reply: ``final_answer`` is a ``room_idx``."""


class ViewpointChoiceReply(_IndexChoiceReply):
    """Viewpoint-level policy reply: ``final_answer`` is a ``viewpoint_idx``."""


class EarlyStopReply(ReplyModel):
    """Early-stop reply: keep exploring the room's inner frontiers (``True``) or stop."""

    continue_exploring: _YesNo


class VerificationReply(ReplyModel):
    """Verification reply: the boxed object is (``True``) or is not the target."""

    is_target: _YesNo
    confidence: float | None = Field(default=None, ge=0.0, le=1.0)

    @field_validator("confidence", mode="before")
    @classmethod
    def _conf(cls, v: Any) -> Any:
        if isinstance(v, str):
            try:
                x = float(v.strip().rstrip("%"))
            except ValueError:
                return None
            return x / 100 if v.strip().endswith("%") or x > 1 else x
        if isinstance(v, int | float) and not isinstance(v, bool) and 1 < v <= 100:
            return v / 100
        return v


R = TypeVar("R", bound=ReplyModel)

_FENCE = re.compile(r"```[a-zA-Z0-9_-]*\s*\n?(.*?)```", re.DOTALL)

_ALIASES = {
    "finalanswer": "final_answer",
    "answer": "final_answer",
    "room": "final_answer",
    "room_idx": "final_answer",
    "viewpoint_idx": "final_answer",
    "istarget": "is_target",
    "continueexploring": "continue_exploring",
    "continue": "continue_exploring",
    "explore": "continue_exploring",
}


def _norm_key(key: str) -> str:
    k = re.sub(r"[\s\-]+", "_", key.strip().strip("`'\"").lower())
    return _ALIASES.get(k, _ALIASES.get(k.replace("_", ""), k))


def _python_literal(text: str) -> Any:
    fixed = re.sub(r"\btrue\b", "True", text)
    fixed = re.sub(r"\bfalse\b", "False", fixed)
    fixed = re.sub(r"\bnull\b", "None", fixed)
    return ast.literal_eval(fixed)


def _objects_in(text: str) -> list[dict[str, Any]]:
    """Every top-level ``{...}`` in ``text`` that decodes as JSON or a Python dict literal."""
    found: list[dict[str, Any]] = []
    decoder = json.JSONDecoder()
    i = text.find("{")
    while i != -1:
        value: Any = None
        end = -1
        try:
            value, end = decoder.raw_decode(text, i)
        except json.JSONDecodeError:
            close = _matching_brace(text, i)
            if close != -1:
                try:
                    value = _python_literal(text[i : close + 1])
                    end = close + 1
                except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
                    value = None
        if isinstance(value, dict):
            found.append(value)
            i = text.find("{", end)
        else:
            i = text.find("{", i + 1)
    return found


def _matching_brace(text: str, start: int) -> int:
    depth = 0
    quote: str | None = None
    escaped = False
    for j in range(start, len(text)):
        c = text[j]
        if quote:
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
            if depth == 0:
                return j
    return -1


def extract_json_object(text: str) -> dict[str, Any]:
    """The JSON object in a reply, keys normalised to snake case.

    Code fences are tried first, then the whole text; when several objects appear, the last
    one that decodes wins (models often restate the answer at the end).

    Raises
    ------
    VLMResponseError
        No JSON object could be decoded.
    """
    if not isinstance(text, str):
        raise VLMResponseError(f"reply must be text; got {type(text).__name__}")
    candidates: list[dict[str, Any]] = []
    for block in _FENCE.findall(text):
        candidates.extend(_objects_in(block))
    if not candidates:
        candidates = _objects_in(text)
    if not candidates:
        snippet = text.strip().replace("\n", " ")[:80]
        raise VLMResponseError(f"the reply contains no JSON object (it starts {snippet!r})")
    out: dict[str, Any] = {}
    raw = candidates[-1]
    for k, v in raw.items():  # exact spellings first, aliases only fill gaps
        if _norm_key(str(k)) == str(k):
            out[str(k)] = v
    for k, v in raw.items():
        out.setdefault(_norm_key(str(k)), v)
    return out


def parse_reply(text: str, model: type[R]) -> R:
    """Decode ``text`` into ``model`` (a :class:`ReplyModel` subclass).

    Raises
    ------
    VLMResponseError
        The reply has no JSON object, or the object lacks a required field or has a value of
        the wrong kind; the message names the field.
    """
    data = extract_json_object(text)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        parts = []
        for err in exc.errors()[:3]:
            where = ".".join(str(p) for p in err["loc"]) or "reply"
            msg = "is missing" if err["type"] == "missing" else err["msg"]
            parts.append(f"field {where!r} {msg}")
        raise VLMResponseError("; ".join(parts)) from None
