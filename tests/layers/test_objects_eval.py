"""The object-layer quality script (scripts/eval_objects.py) on a small procedural house."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "eval_objects.py"


@pytest.mark.skipif(not SCRIPT.exists(), reason="scripts/ not shipped")
@pytest.mark.parametrize("profile", ["perfect", "realistic"])
def test_look_around_walk_scores_the_layer(profile: str) -> None:
    from strive.sim.procedural import generate_house

    ns = runpy.run_path(str(SCRIPT), run_name="eval_objects")
    house = generate_house(n_rooms=2, rng=np.random.default_rng(3))
    row = ns["evaluate_house"](house, profile, per_room=1, seed=0)
    assert row["frames"] == 12 * row["positions"]
    assert row["instances_detectable"] > 0
    summary = ns["summarise"]([row])
    assert 0.0 <= summary["missed"] <= 1.0
    assert summary["nodes_per_instance"] >= 1.0
    if profile == "perfect":
        assert summary["duplication"] <= 0.25
        assert summary["centre_error_median_m"] <= 0.15
