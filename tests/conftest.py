"""Shared fixtures and the Hypothesis profiles of the strive test suite.

Profiles: ``dev`` (default, Hypothesis defaults with no deadline) and ``ci`` (selected when the
environment variable ``CI`` is set, or with ``HYPOTHESIS_PROFILE=ci``): no deadline, fewer
examples, derandomised so that CI runs are reproducible.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

REPO_ROOT = Path(__file__).resolve().parents[1]

settings.register_profile(
    "ci",
    deadline=None,
    max_examples=30,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", deadline=None, max_examples=60)
settings.load_profile(
    os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev")
)


def _shared_dir() -> Path:
    env = os.environ.get("STRIVE_SHARED")
    return Path(env) if env else (REPO_ROOT / ".." / "shared").resolve()


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root (the folder holding ``pyproject.toml``)."""
    return REPO_ROOT


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The shared folder beside the repository (``$STRIVE_SHARED`` or ``<repo>/../shared``).

    Skips the test when the folder is absent.
    """
    path = _shared_dir()
    if not path.is_dir():
        pytest.skip(f"shared folder not found at {path} (set STRIVE_SHARED)")
    return path


@pytest.fixture(scope="session")
def procthor_dir(shared_dir: Path) -> Path:
    """``<shared>/data/procthor``; skips when absent."""
    path = shared_dir / "data" / "procthor"
    if not path.is_dir():
        pytest.skip(f"ProcTHOR data not found at {path}")
    return path
