"""``make_vlm``: the one place the CLI turns ``--vlm/--model/--base-url`` into a VLM.

>>> type(make_vlm("offline")).__name__
'OfflineReasoner'
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any, Literal, get_args

from strive.core.checks import check_option
from strive.core.errors import ConfigurationError
from strive.protocols import VLM

__all__ = ["DEFAULT_MODELS", "VLMName", "make_vlm"]

VLMName = Literal["offline", "openai", "gemini"]

#: Model used when ``model`` is not given (configuration: recorded with every reply).
DEFAULT_MODELS: dict[str, str] = {"openai": "gpt-4o-mini", "gemini": "gemini-2.0-flash"}


def make_vlm(
    name: VLMName | str,
    *,
    model: str | None = None,
    base_url: str | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
    statistics: str | os.PathLike[str] | None = None,
    reasoner_options: Mapping[str, float | str] | None = None,
) -> VLM:
    """Build the VLM called ``name``.

    Parameters
    ----------
    name : {"offline", "openai", "gemini"}
        ``"offline"``: :class:`~strive.vlm.OfflineReasoner` (no network; ``model``,
        ``base_url`` and ``cache_dir`` are ignored). ``"openai"``:
        :class:`~strive.vlm.OpenAICompatibleVLM` (key in ``OPENAI_API_KEY``). ``"gemini"``:
        :class:`~strive.vlm.GeminiVLM` (key in ``GEMINI_API_KEY``).
    model : str, optional
        Model name; default from :data:`DEFAULT_MODELS`.
    base_url : str, optional
        API root of an OpenAI-compatible server or a Gemini endpoint.
    cache_dir : path, optional
        On-disk response cache.
    statistics : path, optional
        The offline reasoner's co-occurrence statistics file (default: the shipped one;
        ignored by the other VLMs).
    reasoner_options : mapping, optional
        Further :class:`~strive.vlm.OfflineReasoner` keyword arguments
        (:data:`~strive.vlm.offline.REASONER_OPTIONS`, e.g. ``{"room_cost_m": 2.0}``); only
        for ``"offline"``.

    Raises
    ------
    ConfigurationError
        A client's API key variable is unset (and no ``base_url`` given), or
        ``reasoner_options`` are given for a VLM other than ``"offline"``.
    MissingDependencyError
        The client's SDK is not installed (raised at the first request).
    """
    check_option(name, "name", get_args(VLMName))
    if reasoner_options and name != "offline":
        raise ConfigurationError(
            f"reasoner_options: only the offline reasoner takes them; got vlm {name!r}"
        )
    if name == "offline":
        from strive.vlm.offline import OfflineReasoner

        options: dict[str, Any] = dict(reasoner_options or {})
        return OfflineReasoner(statistics=statistics, **options)
    from strive.vlm.clients import GeminiVLM, OpenAICompatibleVLM

    chosen = model or DEFAULT_MODELS[name]
    if name == "openai":
        return OpenAICompatibleVLM(model=chosen, base_url=base_url, cache_dir=cache_dir)
    return GeminiVLM(model=chosen, base_url=base_url, cache_dir=cache_dir)
