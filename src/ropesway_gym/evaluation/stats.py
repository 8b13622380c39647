"""Statistics over episodes: the mean and its 95% interval. numpy and scipy only.

>>> m, lo, hi = mean_interval([1.0, 2.0, 3.0])
>>> round(m, 3), round(lo, 3), round(hi, 3)
(2.0, -0.484, 4.484)
>>> mean_interval([5.0])
(5.0, nan, nan)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats


def mean_interval(values: ArrayLike) -> tuple[float, float, float]:
    """Mean and 95% Student-t interval over episodes or runs; one value has no interval (NaN bounds)."""
    v = np.asarray(values, dtype=float)
    m = float(v.mean())
    if v.size < 2:
        return m, float("nan"), float("nan")
    half = float(stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size))
    return m, m - half, m + half
