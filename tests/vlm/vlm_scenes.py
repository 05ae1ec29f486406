"""Re-exports the shared scene of ``tests/prompt/prompt_scenes.py`` for the VLM tests."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "prompt"))

from prompt_scenes import DISTANCES, INJECTION, make_context, make_graph

__all__ = ["DISTANCES", "INJECTION", "make_context", "make_graph"]
