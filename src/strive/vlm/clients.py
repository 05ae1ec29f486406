"""Real VLM clients: any OpenAI-compatible server (``openai`` SDK) and Gemini (``google-genai``).

Both share one request loop:

* **configuration is recorded**: every :class:`~strive.protocols.VLMResponse` carries the
  model that answered in ``model`` and ``provider``, the configured ``model`` and
  ``base_url``, ``attempts`` and ``cache_hit`` in ``meta``;
* **API keys** come from an environment variable named by ``api_key_env``; they are never
  logged, put in an error message or written to the cache (error texts from the SDKs are
  scrubbed of the key before use);
* **timeouts and retries**: each attempt has ``timeout_s``; HTTP 408, 409, 429 and 5xx,
  timeouts, connection errors and malformed (e.g. truncated) bodies are retried up to
  ``max_retries`` times with exponential backoff ``backoff_base_s · 2^attempt`` (capped at
  ``backoff_max_s``) times a jitter factor drawn uniformly from [0.5, 1]; a ``Retry-After``
  header (seconds or HTTP date) replaces the backoff, capped at ``retry_after_max_s``. Other
  statuses (400, 401, 403, 404 ...) fail at once. The SDKs' own retries are switched off.
  After the last attempt a :class:`~strive.core.errors.VLMError` (or
  :class:`~strive.core.errors.VLMTimeoutError`) is raised;
* **unreachable servers fail fast**: after ``max_connection_failures`` (3) consecutive
  connection failures (refused, unresolvable host ... — not timeouts or HTTP errors) across
  calls, a :class:`VLMUnreachableError` is raised at once instead of retrying every call;
  it is not a :class:`~strive.core.errors.VLMError`, so policies do not fall back on it and
  the run stops with one clear line. :func:`check_reachable` opens one TCP connection to a
  ``base_url`` to fail before any work starts;
* **rate limit**: ``rate_limit_per_s`` spaces request starts at least ``1 / rate`` seconds
  apart across all threads of the process that use the same provider and base URL;
* **cache**: with ``cache_dir``, successful replies are stored as JSON files keyed by a
  SHA-256 of provider, model, base URL, texts, image bytes, schema, max tokens and
  temperature, so a rerun costs nothing.

The SDKs are imported when the first request is sent; a missing SDK raises
:class:`~strive.core.errors.MissingDependencyError` naming the extra to install.
"""

from __future__ import annotations

import email.utils
import hashlib
import json
import logging
import math
import os
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Literal, TypedDict, Unpack

import numpy as np
from numpy.typing import NDArray

from strive.core.checks import check_int, check_option, check_positive
from strive.core.errors import (
    ConfigurationError,
    InputError,
    MissingDependencyError,
    StriveError,
    VLMError,
    VLMTimeoutError,
)
from strive.core.graph import atomic_write_text
from strive.protocols import VLMRequest, VLMResponse

__all__ = [
    "RETRY_STATUSES",
    "GeminiVLM",
    "OpenAICompatibleVLM",
    "RateLimiter",
    "ResponseCache",
    "VLMUnreachableError",
    "check_reachable",
    "encode_png",
    "request_key",
    "shared_rate_limiter",
]

logger = logging.getLogger(__name__)


class VLMUnreachableError(StriveError, ConnectionError):
    """The VLM server cannot be reached at all (not a :class:`VLMError`: no fallback)."""


def check_reachable(base_url: str, *, provider: str = "vlm", timeout_s: float = 3.0) -> None:
    """Open (and close) one TCP connection to the host and port of ``base_url``.

    Raises
    ------
    VLMUnreachableError
        The connection is refused, times out or the host does not resolve.
    InputError
        ``base_url`` is not an ``http(s)://host[:port]`` URL.
    """
    import socket
    from urllib.parse import urlsplit

    parts = urlsplit(base_url)
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise InputError(f"base_url must be an http(s)://host[:port] URL; got {base_url!r}")
    port = parts.port or (443 if parts.scheme == "https" else 80)
    try:
        with socket.create_connection((parts.hostname, port), timeout=timeout_s):
            pass
    except OSError as exc:
        raise VLMUnreachableError(
            f"{provider} server at {base_url} cannot be reached ({exc.strerror or exc}); "
            "is it running?"
        ) from None


#: HTTP statuses that are retried (plus every 5xx).
RETRY_STATUSES = frozenset({408, 409, 429})

_ResponseFormat = Literal["text", "json_object", "json_schema"]


def encode_png(image: NDArray[np.uint8]) -> bytes:
    """PNG bytes of an RGB uint8 image (H, W, 3)."""
    import cv2

    arr = np.asarray(image)
    if arr.dtype != np.uint8 or arr.ndim != 3 or arr.shape[2] != 3:
        raise InputError(f"images must be uint8 arrays of shape (H, W, 3); got {arr.shape}")
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(arr[:, :, ::-1]))
    if not ok:
        raise InputError("images: PNG encoding failed")
    return bytes(buf.tobytes())


def request_key(provider: str, model: str, base_url: str | None, request: VLMRequest) -> str:
    """SHA-256 hex key of everything that determines a reply (never the API key)."""
    h = hashlib.sha256()
    head = {
        "v": 1,
        "provider": provider,
        "model": model,
        "base_url": base_url,
        "system": request.system,
        "user": request.user,
        "json_schema": request.json_schema,
        "max_tokens": request.max_tokens,
        "temperature": request.temperature,
    }
    h.update(json.dumps(head, sort_keys=True, default=str).encode())
    for im in request.images:
        arr = np.ascontiguousarray(im)
        h.update(str(arr.shape).encode())
        h.update(arr.tobytes())
    return h.hexdigest()


class ResponseCache:
    """Replies on disk, one JSON file per request key (``<dir>/<key[:2]>/<key>.json``)."""

    def __init__(self, cache_dir: str | os.PathLike[str]) -> None:
        self.dir = Path(cache_dir)

    def _path(self, key: str) -> Path:
        return self.dir / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict[str, Any] | None:
        """The stored record, or ``None`` (a corrupt file counts as a miss)."""
        try:
            data = json.loads(self._path(key).read_text("utf-8"))
        except (OSError, json.JSONDecodeError):
            return None
        return data if isinstance(data, dict) and isinstance(data.get("text"), str) else None

    def put(self, key: str, record: Mapping[str, Any]) -> None:
        """Store ``record`` atomically."""
        atomic_write_text(self._path(key), json.dumps(dict(record), sort_keys=True))


class RateLimiter:
    """Spaces calls at least ``1 / rate_per_s`` seconds apart; thread-safe.

    Parameters
    ----------
    rate_per_s : float
        Maximum request starts per second.
    clock, sleep : callable, optional
        Monotonic clock and sleep function (injectable for tests).
    """

    def __init__(
        self,
        rate_per_s: float,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.interval_s = 1.0 / check_positive(rate_per_s, "rate_per_s")
        self._clock = clock
        self._sleep = sleep
        self._lock = threading.Lock()
        self._next = -math.inf

    def acquire(self) -> float:
        """Wait for the next slot; returns the seconds waited."""
        with self._lock:
            now = self._clock()
            start = max(now, self._next)
            self._next = start + self.interval_s
        wait = start - now
        if wait > 0:
            self._sleep(wait)
        return wait


_LIMITERS: dict[tuple[str, str, float], RateLimiter] = {}
_LIMITERS_LOCK = threading.Lock()


def shared_rate_limiter(provider: str, base_url: str | None, rate_per_s: float) -> RateLimiter:
    """The process-wide limiter for ``(provider, base_url, rate)``, created on first use."""
    key = (provider, base_url or "", float(rate_per_s))
    with _LIMITERS_LOCK:
        lim = _LIMITERS.get(key)
        if lim is None:
            lim = _LIMITERS[key] = RateLimiter(rate_per_s)
        return lim


@dataclass(frozen=True)
class _Reply:
    text: str
    prompt_tokens: int | None
    completion_tokens: int | None
    model: str


@dataclass(frozen=True)
class _Failure:
    kind: Literal["status", "timeout", "connection", "malformed"]
    message: str
    status: int | None = None
    retry_after_s: float | None = None

    @property
    def retryable(self) -> bool:
        if self.kind != "status":
            return True
        return self.status is not None and (self.status in RETRY_STATUSES or self.status >= 500)


def _json_or_none(text: str) -> Any:
    """The reply decoded as JSON when it is exactly JSON, else ``None`` (parsing is lenient
    later, in :func:`strive.prompt.parse_reply`)."""
    try:
        return json.loads(text)
    except (json.JSONDecodeError, TypeError):
        return None


def _without_integer_enums(schema: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of ``schema`` without ``enum`` on integer properties (Gemini's schema subset
    only takes string enums); the answer is still checked after parsing."""
    out: dict[str, Any] = {}
    for k, v in schema.items():
        if isinstance(v, Mapping):
            v = _without_integer_enums(v)
        out[k] = v
    if out.get("type") == "integer":
        out.pop("enum", None)
    return out


class _Malformed(Exception):
    """The server answered 2xx with a body we cannot use."""


def _retry_after(headers: Any) -> float | None:
    if headers is None:
        return None
    try:
        value = headers.get("retry-after") or headers.get("Retry-After")
    except (AttributeError, TypeError):
        return None
    if not value:
        return None
    value = str(value).strip()
    try:
        return max(0.0, float(value))
    except ValueError:
        pass
    try:
        when = email.utils.parsedate_to_datetime(value)
    except (TypeError, ValueError):
        return None
    return max(0.0, when.timestamp() - time.time())


def _status_failure(status: int, response: Any) -> _Failure:
    """An HTTP error status, with the server's ``Retry-After`` when ``response`` has one."""
    return _Failure(
        "status",
        f"HTTP {status}",
        status=status,
        retry_after_s=_retry_after(getattr(response, "headers", None)),
    )


def _transport_failure(exc: BaseException) -> _Failure | None:
    """Timeouts and connection errors of httpx/httpx2/stdlib, by class."""
    for modname in ("httpx", "httpx2"):
        try:
            mod = __import__(modname)
        except ImportError:
            continue
        if isinstance(exc, mod.TimeoutException):
            return _Failure("timeout", "request timed out")
        if isinstance(exc, mod.TransportError):
            return _Failure("connection", f"connection error ({type(exc).__name__})")
    if isinstance(exc, TimeoutError):
        return _Failure("timeout", "request timed out")
    if isinstance(exc, ConnectionError):
        return _Failure("connection", f"connection error ({type(exc).__name__})")
    if isinstance(exc, json.JSONDecodeError | _Malformed):
        return _Failure("malformed", f"malformed response body ({exc})")
    return None


class _ClientOptions(TypedDict, total=False):
    """The keyword options every HTTP client takes (defaults in :class:`_Client`)."""

    base_url: str | None
    timeout_s: float
    max_retries: int
    rate_limit_per_s: float | None
    cache_dir: str | os.PathLike[str] | None
    backoff_base_s: float
    backoff_max_s: float
    retry_after_max_s: float
    sleep: Callable[[float], None]
    rng: np.random.Generator | None


class _Client:
    """Shared request loop of the HTTP clients (see the module docstring)."""

    provider = "abstract"
    extra = "vlm"
    #: Where the SDK's response object keeps the usage record, the prompt and completion token
    #: counts in it, and the model name (read by :meth:`_reply`).
    _reply_fields: ClassVar[tuple[str, str, str, str]]

    def __init__(
        self,
        *,
        model: str,
        api_key_env: str,
        base_url: str | None = None,
        timeout_s: float = 60.0,
        max_retries: int = 5,
        rate_limit_per_s: float | None = None,
        cache_dir: str | os.PathLike[str] | None = None,
        backoff_base_s: float = 1.0,
        backoff_max_s: float = 30.0,
        retry_after_max_s: float = 60.0,
        sleep: Callable[[float], None] = time.sleep,
        rng: np.random.Generator | None = None,
    ) -> None:
        if not isinstance(model, str) or not model.strip():
            raise InputError(f"model must be a non-empty string; got {model!r}")
        self.model = model
        self.base_url = base_url
        self.api_key_env = api_key_env
        key = os.environ.get(api_key_env, "")
        if not key and base_url is None:
            raise ConfigurationError(
                f"{self.provider}: set the environment variable {api_key_env} to the API key "
                "(or pass base_url for a local server that needs none)"
            )
        self._api_key = key or "not-needed"
        self.timeout_s = check_positive(timeout_s, "timeout_s")
        self.max_retries = check_int(max_retries, "max_retries", minimum=0)
        self.backoff_base_s = check_positive(backoff_base_s, "backoff_base_s", allow_zero=True)
        self.backoff_max_s = check_positive(backoff_max_s, "backoff_max_s", allow_zero=True)
        self.retry_after_max_s = check_positive(
            retry_after_max_s, "retry_after_max_s", allow_zero=True
        )
        self._sleep = sleep
        self._rng = rng if rng is not None else np.random.default_rng()
        self._limiter = (
            None
            if rate_limit_per_s is None
            else shared_rate_limiter(self.provider, base_url, rate_limit_per_s)
        )
        self._cache = None if cache_dir is None else ResponseCache(cache_dir)
        self.max_connection_failures = 3
        self._connection_failures = 0
        self._sdk: Any = None
        self._sdk_lock = threading.Lock()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(model={self.model!r}, base_url={self.base_url!r})"

    # to implement -----------------------------------------------------------------------
    def _make_sdk(self) -> Any:
        raise NotImplementedError

    def _send(self, sdk: Any, request: VLMRequest) -> _Reply:
        raise NotImplementedError

    def _classify(self, exc: BaseException) -> _Failure | None:
        raise NotImplementedError

    # shared -----------------------------------------------------------------------------
    def _reply(self, resp: Any, text: str) -> _Reply:
        """``text`` with the token counts and model name of ``resp`` (``None`` where absent)."""
        usage_field, prompt_field, completion_field, model_field = self._reply_fields
        usage = getattr(resp, usage_field, None)
        return _Reply(
            text=text,
            prompt_tokens=getattr(usage, prompt_field, None),
            completion_tokens=getattr(usage, completion_field, None),
            model=str(getattr(resp, model_field, "") or self.model),
        )

    def _scrub(self, text: str) -> str:
        key = self._api_key
        if key and key != "not-needed" and len(key) >= 4:
            text = text.replace(key, "***")
        return text[:500]

    def _get_sdk(self) -> Any:
        with self._sdk_lock:
            if self._sdk is None:
                self._sdk = self._make_sdk()
            return self._sdk

    def _meta(self, **extra: Any) -> dict[str, Any]:
        return {"provider": self.provider, "model": self.model, "base_url": self.base_url, **extra}

    def _backoff(self, attempt: int, failure: _Failure) -> float:
        if failure.retry_after_s is not None:
            return min(failure.retry_after_s, self.retry_after_max_s)
        raw = min(self.backoff_max_s, self.backoff_base_s * 2.0**attempt)
        return float(raw * self._rng.uniform(0.5, 1.0))

    def complete(self, request: VLMRequest) -> VLMResponse:
        """Send ``request``; raise :class:`VLMError` once retries are spent."""
        key = None
        if self._cache is not None:
            key = request_key(self.provider, self.model, self.base_url, request)
            hit = self._cache.get(key)
            if hit is not None:
                return VLMResponse(
                    text=hit["text"],
                    parsed=_json_or_none(hit["text"]),
                    prompt_tokens=int(hit.get("prompt_tokens", 0)),
                    completion_tokens=int(hit.get("completion_tokens", 0)),
                    latency_s=0.0,
                    model=str(hit.get("model", self.model)),
                    meta=self._meta(
                        attempts=0, cache_hit=True, estimated_tokens=hit.get("estimated", False)
                    ),
                )
        sdk = self._get_sdk()
        t0 = time.perf_counter()
        history: list[str] = []
        for attempt in range(self.max_retries + 1):
            if self._limiter is not None:
                self._limiter.acquire()
            try:
                reply = self._send(sdk, request)
            except Exception as exc:
                failure = self._classify(exc)
                if failure is None:
                    failure = _transport_failure(exc)
                if failure is None:
                    raise VLMError(
                        f"{self.provider} model {self.model!r} at {self.base_url or 'default'}: "
                        f"unexpected {type(exc).__name__}: {self._scrub(str(exc))}"
                    ) from None
                failure = _Failure(
                    failure.kind,
                    self._scrub(failure.message),
                    failure.status,
                    failure.retry_after_s,
                )
                history.append(failure.message)
                if failure.kind == "connection":
                    self._connection_failures += 1
                    if self._connection_failures >= self.max_connection_failures:
                        raise VLMUnreachableError(
                            f"{self.provider} server at {self.base_url or 'default'} cannot be "
                            f"reached: {failure.message} ({self._connection_failures} "
                            "consecutive connection failures); is it running?"
                        ) from None
                else:
                    self._connection_failures = 0
                last = attempt == self.max_retries
                if not failure.retryable or last:
                    where = f"{self.provider} model {self.model!r} at {self.base_url or 'default'}"
                    tries = f"after {attempt + 1} attempt{'s' if attempt else ''}"
                    cls = VLMTimeoutError if failure.kind == "timeout" else VLMError
                    raise cls(f"{where}: {failure.message} ({tries})") from None
                delay = self._backoff(attempt, failure)
                logger.warning(
                    "%s %s: %s; retry %d/%d in %.2f s",
                    self.provider,
                    self.model,
                    failure.message,
                    attempt + 1,
                    self.max_retries,
                    delay,
                )
                self._sleep(delay)
                continue
            break
        self._connection_failures = 0
        latency = time.perf_counter() - t0
        estimated = reply.prompt_tokens is None or reply.completion_tokens is None
        from strive.vlm.offline import IMAGE_TOKENS, estimate_tokens

        prompt_tokens = (
            reply.prompt_tokens
            if reply.prompt_tokens is not None
            else estimate_tokens(request.system + request.user) + IMAGE_TOKENS * len(request.images)
        )
        completion_tokens = (
            reply.completion_tokens
            if reply.completion_tokens is not None
            else estimate_tokens(reply.text)
        )
        if self._cache is not None and key is not None:
            self._cache.put(
                key,
                {
                    "text": reply.text,
                    "prompt_tokens": prompt_tokens,
                    "completion_tokens": completion_tokens,
                    "model": reply.model,
                    "estimated": estimated,
                },
            )
        return VLMResponse(
            text=reply.text,
            parsed=_json_or_none(reply.text),
            prompt_tokens=int(prompt_tokens),
            completion_tokens=int(completion_tokens),
            latency_s=latency,
            model=reply.model or self.model,
            meta=self._meta(
                attempts=len(history) + 1,
                retried=list(history),
                cache_hit=False,
                estimated_tokens=estimated,
            ),
        )


class OpenAICompatibleVLM(_Client):
    """A VLM behind the OpenAI chat-completions API (OpenAI, Gemini's OpenAI endpoint, vLLM,
    Ollama, ... via ``base_url``).

    Parameters
    ----------
    model : str
        Model name (recorded with every reply; names get retired, so pin it in configs).
    base_url : str, optional
        API root such as ``"http://localhost:11434/v1"``; ``None`` is api.openai.com.
    api_key_env : str, optional
        Environment variable holding the key (may be unset when ``base_url`` is given).
    timeout_s : float, optional
        Per-attempt timeout, seconds.
    max_retries : int, optional
        Retries after the first attempt.
    rate_limit_per_s : float, optional
        Process-wide request starts per second for this base URL.
    cache_dir : path, optional
        Folder of the on-disk response cache.
    response_format : {"json_schema", "json_object", "text"}, optional
        How a request's ``json_schema`` is passed on (``"text"``: not at all).
    max_tokens_param : {"max_tokens", "max_completion_tokens"}, optional
        Name of the completion budget field (newer OpenAI reasoning models need the latter).
    backoff_base_s, backoff_max_s, retry_after_max_s : float, optional
        Retry timing (see the module docstring).
    sleep : callable, optional
        Sleep function (tests inject a fast one).
    rng : numpy.random.Generator, optional
        Jitter source.
    """

    provider = "openai"
    extra = "openai"
    _reply_fields = ("usage", "prompt_tokens", "completion_tokens", "model")

    def __init__(
        self,
        *,
        model: str,
        api_key_env: str = "OPENAI_API_KEY",
        response_format: _ResponseFormat = "json_schema",
        max_tokens_param: Literal["max_tokens", "max_completion_tokens"] = "max_tokens",
        **options: Unpack[_ClientOptions],
    ) -> None:
        super().__init__(model=model, api_key_env=api_key_env, **options)
        self.response_format = check_option(
            response_format, "response_format", ("text", "json_object", "json_schema")
        )
        self.max_tokens_param = check_option(
            max_tokens_param, "max_tokens_param", ("max_tokens", "max_completion_tokens")
        )

    def _make_sdk(self) -> Any:
        try:
            import openai
        except ImportError:
            raise MissingDependencyError(
                'the OpenAI-compatible client needs the openai SDK: pip install "strive[openai]"'
            ) from None
        return openai.OpenAI(
            api_key=self._api_key, base_url=self.base_url, timeout=self.timeout_s, max_retries=0
        )

    def _send(self, sdk: Any, request: VLMRequest) -> _Reply:
        import base64

        parts: list[dict[str, Any]] = [{"type": "text", "text": request.user}]
        for im in request.images:
            b64 = base64.b64encode(encode_png(im)).decode("ascii")
            parts.append(
                {"type": "image_url", "image_url": {"url": f"data:image/png;base64,{b64}"}}
            )
        kwargs: dict[str, Any] = {
            "model": self.model,
            "messages": [
                {"role": "system", "content": request.system},
                {"role": "user", "content": parts if request.images else request.user},
            ],
            "temperature": request.temperature,
            self.max_tokens_param: request.max_tokens,
        }
        if request.json_schema is not None and self.response_format == "json_schema":
            kwargs["response_format"] = {
                "type": "json_schema",
                "json_schema": {"name": request.purpose, "schema": dict(request.json_schema)},
            }
        elif request.json_schema is not None and self.response_format == "json_object":
            kwargs["response_format"] = {"type": "json_object"}
        resp = sdk.chat.completions.create(**kwargs)
        choices = getattr(resp, "choices", None)
        if not choices:
            raise _Malformed("no choices in the reply")
        return self._reply(resp, choices[0].message.content or "")

    def _classify(self, exc: BaseException) -> _Failure | None:
        import openai

        if isinstance(exc, openai.APIStatusError):
            return _status_failure(exc.status_code, exc.response)
        if isinstance(exc, openai.APITimeoutError):
            return _Failure("timeout", "request timed out")
        if isinstance(exc, openai.APIConnectionError):
            return _Failure("connection", "connection error (no complete response)")
        if isinstance(exc, openai.APIResponseValidationError):
            return _Failure("malformed", "malformed response body")
        return None


class GeminiVLM(_Client):
    """Gemini through the ``google-genai`` SDK (``generateContent``).

    Same parameters as :class:`OpenAICompatibleVLM` (without ``response_format`` and
    ``max_tokens_param``); ``base_url`` goes to the SDK's ``http_options`` (tests point it at
    127.0.0.1). A request's ``json_schema`` is sent as ``response_json_schema`` with
    ``response_mime_type="application/json"`` unless ``structured_output=False``.
    """

    provider = "gemini"
    extra = "gemini"
    _reply_fields = (
        "usage_metadata",
        "prompt_token_count",
        "candidates_token_count",
        "model_version",
    )

    def __init__(
        self,
        *,
        model: str = "gemini-2.0-flash",
        api_key_env: str = "GEMINI_API_KEY",
        structured_output: bool = True,
        **options: Unpack[_ClientOptions],
    ) -> None:
        super().__init__(model=model, api_key_env=api_key_env, **options)
        self.structured_output = bool(structured_output)

    def _make_sdk(self) -> Any:
        try:
            from google import genai
            from google.genai import types
        except ImportError:
            raise MissingDependencyError(
                'the Gemini client needs the google-genai SDK: pip install "strive[gemini]"'
            ) from None
        options = types.HttpOptions(
            base_url=self.base_url, timeout=int(self.timeout_s * 1000), retry_options=None
        )
        return genai.Client(api_key=self._api_key, http_options=options)

    def _send(self, sdk: Any, request: VLMRequest) -> _Reply:
        from google.genai import types

        parts = [types.Part.from_text(text=request.user)]
        parts += [
            types.Part.from_bytes(data=encode_png(im), mime_type="image/png")
            for im in request.images
        ]
        config: dict[str, Any] = {
            "system_instruction": request.system,
            "temperature": request.temperature,
            "max_output_tokens": request.max_tokens,
        }
        if request.json_schema is not None and self.structured_output:
            config["response_mime_type"] = "application/json"
            config["response_json_schema"] = _without_integer_enums(request.json_schema)
        resp = sdk.models.generate_content(
            model=self.model,
            contents=[types.Content(role="user", parts=parts)],
            config=types.GenerateContentConfig(**config),
        )
        if not getattr(resp, "candidates", None):
            raise _Malformed("no candidates in the reply")
        try:
            text = resp.text or ""
        except (ValueError, AttributeError) as exc:
            raise _Malformed(f"reply has no text ({exc})") from None
        return self._reply(resp, text)

    def _classify(self, exc: BaseException) -> _Failure | None:
        from google.genai import errors

        if isinstance(exc, errors.APIError):
            code = int(exc.code) if exc.code else None
            if code is None:
                return _Failure("malformed", "malformed response body")
            return _status_failure(code, exc.response)
        return None
