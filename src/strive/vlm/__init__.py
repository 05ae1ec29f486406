"""VLMs for strive: the offline reasoner (default), real clients, and the decision functions.

``strive.vlm`` imports :mod:`strive.prompt`, :mod:`strive.core` and :mod:`strive.protocols`
only; the SDKs of the clients load on first use.
"""

from strive.vlm.clients import (
    RETRY_STATUSES,
    GeminiVLM,
    OpenAICompatibleVLM,
    RateLimiter,
    ResponseCache,
    request_key,
    shared_rate_limiter,
)
from strive.vlm.decide import (
    Decision,
    choose_next_room,
    choose_viewpoint,
    decide_early_stop,
    request_record,
    response_record,
    verify_target,
)
from strive.vlm.factory import DEFAULT_MODELS, VLMName, make_vlm
from strive.vlm.offline import CHARS_PER_TOKEN, IMAGE_TOKENS, OfflineReasoner, estimate_tokens
from strive.vlm.stats import CooccurrenceStats, normalize_label, same_label

__all__ = [
    "CHARS_PER_TOKEN",
    "DEFAULT_MODELS",
    "IMAGE_TOKENS",
    "RETRY_STATUSES",
    "CooccurrenceStats",
    "Decision",
    "GeminiVLM",
    "OfflineReasoner",
    "OpenAICompatibleVLM",
    "RateLimiter",
    "ResponseCache",
    "VLMName",
    "choose_next_room",
    "choose_viewpoint",
    "decide_early_stop",
    "estimate_tokens",
    "make_vlm",
    "normalize_label",
    "request_key",
    "request_record",
    "response_record",
    "same_label",
    "shared_rate_limiter",
    "verify_target",
]
