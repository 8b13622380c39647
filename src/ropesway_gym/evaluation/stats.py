"""Statistics over episodes and over training runs: the mean and its 95% interval over episodes (numpy and scipy),
and the aggregates over runs of Agarwal et al. (2021, "Deep RL at the edge of the statistical precipice"; the
``rliable`` library, the ``baselines`` extra): the interquartile mean, stratified-bootstrap intervals and the
probability of improvement. The one place the project computes them.

>>> m, lo, hi = mean_interval([1.0, 2.0, 3.0])
>>> round(m, 3), round(lo, 3), round(hi, 3)
(2.0, -0.484, 4.484)
>>> mean_interval([5.0])
(5.0, nan, nan)
>>> x = np.array([[1.0], [2.0], [3.0]])
>>> probability_of_improvement(x, x), probability_of_improvement(x + 10, x)
(0.5, 1.0)
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

#: Bootstrap replications of the intervals over runs (:func:`interval`), unless told otherwise.
REPS = 2000


def mean_interval(values: ArrayLike) -> tuple[float, float, float]:
    """Mean and 95% Student-t interval over episodes or runs; one value has no interval (NaN bounds)."""
    v = np.asarray(values, dtype=float)
    m = float(v.mean())
    if v.size < 2:
        return m, float("nan"), float("nan")
    half = float(stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size))
    return m, m - half, m + half


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """``rliable.metrics.probability_of_improvement`` of runs ``x`` over runs ``y`` (each ``(runs, tasks)``):
    ``P(X > Y)`` per task, ties counted one half (the Mann-Whitney U statistic over ``n_x n_y``), averaged over
    tasks, by one array comparison instead of a scipy test per task: the bootstrap calls it ``reps`` times per pair
    (``tests/test_learned_study.py`` checks they agree)."""
    gt = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    eq = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(gt + 0.5 * eq))


def aggregates(x: np.ndarray) -> np.ndarray:
    """The interquartile mean, the mean and the median of scores ``(runs, tasks)``, all tasks pooled (rliable's)."""
    from rliable import metrics as rm

    return np.array([rm.aggregate_iqm(x), rm.aggregate_mean(x), rm.aggregate_median(x)])


def iqm_per_column(x: np.ndarray) -> np.ndarray:
    """The IQM over runs of each entry of the last axis (a task, or a validation point)."""
    from rliable import metrics as rm

    return np.array([rm.aggregate_iqm(x[..., j]) for j in range(x.shape[-1])])


def interval(
    score_dict: dict[str, Any], func: Callable[..., Any], reps: int = REPS
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """rliable's stratified-bootstrap point estimates and 95% percentile intervals of ``func`` over the runs of each
    entry of ``score_dict`` (an array ``(runs, tasks)``, or a tuple of them for a function of several), ``reps``
    replications, seeded: the same scores give the same intervals every time.

    rliable 1.2 draws its resampling indices from numpy's global generator (``np.random.choice`` in
    ``StratifiedBootstrap.update_indices``) whatever ``random_state`` says, so the global state is seeded here for
    the call and put back after it."""
    from rliable import library as rly

    if not (isinstance(reps, int) and reps >= 1):
        raise ValueError(f"reps={reps!r} is not allowed: reps must be an integer >= 1")
    state = np.random.get_state()  # noqa: NPY002  (the legacy global generator is the one rliable draws from)
    np.random.seed(0)  # noqa: NPY002
    try:
        with warnings.catch_warnings():  # arch's notice that random_state will give way to a Generator
            warnings.simplefilter("ignore", FutureWarning)
            return rly.get_interval_estimates(score_dict, func, reps=reps, random_state=np.random.RandomState(0))
    finally:
        np.random.set_state(state)  # noqa: NPY002
