"""``make_vlm``: the one place the CLI turns ``--vlm/--model/--base-url`` into a VLM.

>>> type(make_vlm("offline")).__name__
'OfflineReasoner'
"""

from __future__ import annotations

import os
from typing import Literal, get_args

from strive.core.checks import check_option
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

    Raises
    ------
    ConfigurationError
        A client's API key variable is unset (and no ``base_url`` given).
    MissingDependencyError
        The client's SDK is not installed (raised at the first request).
    """
    check_option(name, "name", get_args(VLMName))
    if name == "offline":
        from strive.vlm.offline import OfflineReasoner

        return OfflineReasoner(statistics=statistics)
    from strive.vlm.clients import GeminiVLM, OpenAICompatibleVLM

    chosen = model or DEFAULT_MODELS[name]
    if name == "openai":
        return OpenAICompatibleVLM(model=chosen, base_url=base_url, cache_dir=cache_dir)
    return GeminiVLM(model=chosen, base_url=base_url, cache_dir=cache_dir)
