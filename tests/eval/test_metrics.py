"""Habitat-style metrics."""

from __future__ import annotations

import math

import pytest

from strive.core import InputError
from strive.eval import aggregate, soft_spl, spl, success


def test_success_needs_stop_inside_the_goal_region() -> None:
    assert success(called_stop=True, distance_to_goal_m=0.0)
    assert not success(called_stop=False, distance_to_goal_m=0.0)
    assert not success(called_stop=True, distance_to_goal_m=0.4)


def test_spl_and_soft_spl_values() -> None:
    assert spl(success=True, shortest_path_m=3.0, path_length_m=6.0) == 0.5
    assert spl(success=True, shortest_path_m=3.0, path_length_m=2.0) == 1.0
    assert spl(success=False, shortest_path_m=3.0, path_length_m=3.0) == 0.0
    assert (
        soft_spl(shortest_path_m=4.0, path_length_m=4.0, start_distance_m=4.0, final_distance_m=2.0)
        == 0.5
    )
    assert (
        soft_spl(shortest_path_m=4.0, path_length_m=4.0, start_distance_m=4.0, final_distance_m=9.0)
        == 0.0
    )
    assert (
        soft_spl(
            shortest_path_m=4.0, path_length_m=4.0, start_distance_m=4.0, final_distance_m=math.inf
        )
        == 0.0
    )


def test_negative_lengths_are_named() -> None:
    with pytest.raises(InputError, match="path_length_m must be >= 0"):
        spl(success=True, shortest_path_m=1.0, path_length_m=-1.0)


def test_aggregate_means_and_rates() -> None:
    rows = [
        {
            "success": True,
            "spl": 0.5,
            "soft_spl": 0.6,
            "dtg_m": 0.0,
            "vlm_calls": 2,
            "prompt_tokens": 100,
            "completion_tokens": 10,
            "seconds": 1.0,
            "steps": 50,
        },
        {
            "success": False,
            "spl": 0.0,
            "soft_spl": 0.2,
            "dtg_m": 3.0,
            "vlm_calls": 4,
            "prompt_tokens": 300,
            "completion_tokens": 30,
            "seconds": 3.0,
            "steps": 500,
        },
    ]
    s = aggregate(rows)
    assert s["episodes"] == 2
    assert s["success_rate"] == 0.5
    assert s["spl"] == 0.25
    assert s["dtg_m"] == 1.5
    assert s["prompt_tokens_per_episode"] == 200
    assert aggregate([])["episodes"] == 0
