"""Timing helpers of the speed benchmarks (``baselines/bench_*.py``): figures printed by scripts, never asserted."""

from __future__ import annotations

import time
from collections.abc import Callable


def rate(step: Callable[[], object], n_envs: int, seconds: float) -> float:
    """Env-steps per second of ``step`` (which advances ``n_envs`` env-steps), timed for about ``seconds`` after 3
    warm-up calls."""
    for _ in range(3):
        step()
    calls, t0 = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - t0) < seconds:
        step()
        calls += 1
    return calls * n_envs / elapsed
