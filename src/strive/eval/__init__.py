"""Evaluation: episode runner, metrics (SR, SPL, SoftSPL, DTG) and the local/Ray harness."""

from strive.eval.episode import DETECTOR_PROFILES, DetectorProfile, EpisodeOutcome, run_episode
from strive.eval.metrics import aggregate, soft_spl, spl, success
from strive.eval.runner import (
    BACKENDS,
    Backend,
    EpisodeSpec,
    EvalConfig,
    HouseSource,
    load_records,
    make_episode_specs,
    run_evaluation,
    summarize,
)

__all__ = [
    "BACKENDS",
    "DETECTOR_PROFILES",
    "Backend",
    "DetectorProfile",
    "EpisodeOutcome",
    "EpisodeSpec",
    "EvalConfig",
    "HouseSource",
    "aggregate",
    "load_records",
    "make_episode_specs",
    "run_episode",
    "run_evaluation",
    "soft_spl",
    "spl",
    "success",
    "summarize",
]
