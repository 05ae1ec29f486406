"""Evaluation: episode runner, metrics (SR, SPL, SoftSPL, DTG, bootstrap intervals, exact
McNemar) and the local/Ray harness with ablations and paired statistics."""

from strive.eval.episode import DETECTOR_PROFILES, DetectorProfile, EpisodeOutcome, run_episode
from strive.eval.metrics import aggregate, bootstrap_ci, mcnemar_exact, soft_spl, spl, success
from strive.eval.runner import (
    ABLATIONS,
    BACKENDS,
    Ablation,
    Backend,
    EpisodeSpec,
    EvalConfig,
    HouseSource,
    StoredEpisode,
    ablation_config,
    load_records,
    make_episode_specs,
    paired_statistics,
    run_evaluation,
    stored_episode,
    summarize,
)

__all__ = [
    "ABLATIONS",
    "BACKENDS",
    "DETECTOR_PROFILES",
    "Ablation",
    "Backend",
    "DetectorProfile",
    "EpisodeOutcome",
    "EpisodeSpec",
    "EvalConfig",
    "HouseSource",
    "StoredEpisode",
    "ablation_config",
    "aggregate",
    "bootstrap_ci",
    "load_records",
    "make_episode_specs",
    "mcnemar_exact",
    "paired_statistics",
    "run_episode",
    "run_evaluation",
    "soft_spl",
    "spl",
    "stored_episode",
    "success",
    "summarize",
]
