"""Timing helpers shared by the benchmarks."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["measure", "with_reference"]


def measure(fn: Callable[[], Any], *, repeat: int, warmup: int = 2) -> dict[str, float]:
    """Call ``fn`` ``warmup`` times untimed, then ``repeat`` times; median and p95 in ms."""
    for _ in range(warmup):
        fn()
    times = np.empty(repeat)
    for i in range(repeat):
        t0 = time.perf_counter()
        fn()
        times[i] = (time.perf_counter() - t0) * 1e3
    return {
        "median_ms": float(np.median(times)),
        "p95_ms": float(np.percentile(times, 95)),
        "repeat": repeat,
    }


def with_reference(entry: dict[str, Any], reference: dict[str, float]) -> dict[str, Any]:
    """Add ``reference_median_ms`` and ``ratio`` (= median / reference median) to ``entry``."""
    out = dict(entry)
    out["reference_median_ms"] = reference["median_ms"]
    out["ratio"] = (
        entry["median_ms"] / reference["median_ms"] if reference["median_ms"] > 0 else None
    )
    return out
