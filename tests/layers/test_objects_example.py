"""The custom-detector example in examples/ runs offline and produces merged object nodes."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "custom_detector.py"


@pytest.mark.skipif(not EXAMPLE.exists(), reason="examples/ not shipped")
def test_custom_detector_example_runs() -> None:
    ns = runpy.run_path(str(EXAMPLE), run_name="example")
    result = ns["main"]()
    assert [(n["id"], n["label"]) for n in result["nodes"]] == [(0, "chair"), (1, "plant")]
    assert result["last_update"]["updated"] == (0, 1)  # the second frame merged
    assert result["nodes"][0]["position"][0] == pytest.approx(2.0, abs=0.05)
    # the GroundingDINO + SAM skeleton degrades to a clear message when the packages are absent
    assert result["grounded_sam"] == "available" or "pip install" in result["grounded_sam"]
