"""Tolerant parsing of VLM replies."""

from __future__ import annotations

import contextlib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from strive.core import VLMResponseError
from strive.prompt import (
    EarlyStopReply,
    RoomChoiceReply,
    VerificationReply,
    ViewpointChoiceReply,
    extract_json_object,
    parse_reply,
)


@pytest.mark.parametrize(
    ("text", "answer"),
    [
        ('{"steps": "a", "final_answer": 3, "reason": "r"}', 3),
        ('```json\n{"steps": "a", "final_answer": 3, "reason": "r"}\n```', 3),
        ('```\n{"final_answer": 3}\n```\nI picked room 3 because ...', 3),
        ('Let me think. {"final_answer": "Room 3", "reason": "x"} That is all.', 3),
        ("{'steps': ['a', 'b'], 'final_answer': 3, 'reason': 'r'}", 3),
        ('{"Final Answer": "3"}', 3),
        ('{"finalAnswer": 3.0}', 3),
        ('{"final_answer": [3]}', 3),
        ('{"draft": {"final_answer": 1}} and finally {"final_answer": 3}', 3),
        ('{"final_answer": 3, "answer": 9}', 3),
    ],
)
def test_room_choice_variants(text: str, answer: int) -> None:
    assert parse_reply(text, RoomChoiceReply).final_answer == answer


def test_steps_list_becomes_text() -> None:
    reply = parse_reply('{"steps": ["one", "two"], "final_answer": 1}', RoomChoiceReply)
    assert reply.steps == "one\ntwo"
    assert reply.reason == ""


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("I would go to the kitchen.", "contains no JSON object"),
        ('{"steps": "x", "reason": "y"}', "field 'final_answer' is missing"),
        ('{"final_answer": "the bedroom"}', "final_answer"),
        ('{"final_answer": "room 2 or room 3"}', "more than one number"),
        ('{"final_answer": true}', "final_answer"),
        ('{"final_answer": 3', "contains no JSON object"),
    ],
)
def test_room_choice_errors(text: str, match: str) -> None:
    with pytest.raises(VLMResponseError, match=match):
        parse_reply(text, RoomChoiceReply)


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ('{"continue_exploring": false, "reason": "x"}', False),
        ('{"continue_exploring": "Yes"}', True),
        ('{"Continue Exploring": "no."}', False),
        ("{'continue_exploring': True}", True),
    ],
)
def test_early_stop(text: str, value: bool) -> None:
    assert parse_reply(text, EarlyStopReply).continue_exploring is value


def test_early_stop_missing() -> None:
    with pytest.raises(VLMResponseError, match="continue_exploring"):
        parse_reply('{"reason": "x"}', EarlyStopReply)


@pytest.mark.parametrize(
    ("text", "is_target", "confidence"),
    [
        ('{"is_target": true, "confidence": 0.8, "reason": "a bed"}', True, 0.8),
        ('{"is_target": "no", "confidence": "85%"}', False, 0.85),
        ('{"is_target": false, "confidence": 90}', False, 0.9),
        ('{"is_target": true}', True, None),
    ],
)
def test_verification(text: str, is_target: bool, confidence: float | None) -> None:
    reply = parse_reply(text, VerificationReply)
    assert reply.is_target is is_target
    assert reply.confidence == confidence


def test_viewpoint_choice() -> None:
    assert parse_reply('{"viewpoint_idx": "Viewpoint 12"}', ViewpointChoiceReply).final_answer == 12


def test_extract_rejects_non_text() -> None:
    with pytest.raises(VLMResponseError, match="reply must be text"):
        extract_json_object(None)  # type: ignore[arg-type]


def test_braces_inside_strings() -> None:
    text = 'Reply: {"reason": "a } brace", "final_answer": 2}'
    assert parse_reply(text, RoomChoiceReply).final_answer == 2


@given(st.text(max_size=200))
def test_any_text_parses_or_raises_the_documented_error(text: str) -> None:
    for model in (RoomChoiceReply, EarlyStopReply, VerificationReply, ViewpointChoiceReply):
        with contextlib.suppress(VLMResponseError):
            parse_reply(text, model)


@given(st.integers(-(10**6), 10**6), st.sampled_from(["{0}", '"{0}"', '"Room {0}"', "{0}.0"]))
def test_integer_spellings(n: int, spelling: str) -> None:
    text = '{"final_answer": ' + spelling.format(n) + "}"
    assert parse_reply(text, RoomChoiceReply).final_answer == n
