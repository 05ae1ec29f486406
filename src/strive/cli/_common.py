"""Helpers shared by the subcommands: option sets and all-or-nothing output folders."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "POLICIES",
    "SIM_DETECTORS",
    "VLMS",
    "add_episode_options",
    "add_vlm_options",
    "staged_output",
]

#: Who answers the policy's questions (``--vlm`` of ``demo`` and ``eval``).
VLMS = ("offline", "openai", "gemini")
#: The policies of a simulated episode (``--policy`` of ``demo`` and ``eval``).
POLICIES = ("strive", "viewpoint", "frontier")
#: The simulated detector profiles (``--detector`` of ``demo`` and ``eval``).
SIM_DETECTORS = ("perfect", "realistic")


def add_vlm_options(p: Any, *, base_url_help: str) -> None:
    """``--vlm``, ``--model`` and ``--base-url``: the reasoner of a simulated episode."""
    p.add_argument(
        "--vlm",
        choices=VLMS,
        default="offline",
        help="who answers the policy's questions: offline (built-in commonsense reasoner, no "
        "API key), openai (any OpenAI-compatible server) or gemini; default offline",
    )
    p.add_argument(
        "--model", metavar="NAME", help="VLM model name (default per --vlm; recorded with results)"
    )
    p.add_argument("--base-url", metavar="URL", help=base_url_help)


def add_episode_options(p: Any, *, seed_help: str, detector_help: str, steps_help: str) -> None:
    """``--seed``, ``--detector`` (simulated) and ``--max-steps`` of a simulated episode."""
    p.add_argument("--seed", type=int, default=0, metavar="S", help=seed_help)
    p.add_argument("--detector", choices=SIM_DETECTORS, default="realistic", help=detector_help)
    p.add_argument("--max-steps", type=int, default=500, metavar="N", help=steps_help)


@contextlib.contextmanager
def staged_output(out_dir: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary folder beside ``out_dir``; on success move its files into ``out_dir``.

    On any error the temporary folder is removed and ``out_dir`` is left as it was, so a failed
    command never leaves half-written files behind.
    """
    out = Path(out_dir)
    parent = out.resolve().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=parent))
    try:
        yield tmp
        out.mkdir(parents=True, exist_ok=True)
        for f in sorted(tmp.iterdir()):
            os.replace(f, out / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
