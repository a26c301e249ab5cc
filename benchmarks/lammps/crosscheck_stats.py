"""The cross-check's statistics: seeds are independent samples; means with their Student-t
intervals (bandsim.accuracy.mean_ci, the accuracy study's), differences of means with Welch's.
"""

from __future__ import annotations

import math

import numpy as np
from bandsim.accuracy import mean_ci

__all__ = ["mean_ci", "welch_ci", "consistent"]


def welch_ci(a, b, level=0.95):
    """(difference of means a - b, half-width of its Welch confidence interval) of the finite
    values; NaN half-width with fewer than 2 values on a side."""
    from scipy import stats

    a = np.asarray([x for x in a if np.isfinite(x)], dtype=float)
    b = np.asarray([x for x in b if np.isfinite(x)], dtype=float)
    if a.size == 0 or b.size == 0:
        return float("nan"), float("nan")
    diff = float(a.mean() - b.mean())
    if a.size < 2 or b.size < 2:
        return diff, float("nan")
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se = math.sqrt(va + vb)
    if se == 0:
        return diff, 0.0
    df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    return diff, float(stats.t.ppf(0.5 + level / 2, df) * se)


def consistent(diff, half) -> str:
    """"yes" when the interval diff +- half holds 0, "NO" when not, "n/a" when it is not defined."""
    if not np.isfinite(diff):
        return "n/a"
    if not np.isfinite(half):
        return "n/a (1 seed)"
    return "yes" if abs(diff) <= half else "NO"
