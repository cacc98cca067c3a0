"""Means with confidence intervals and paired comparisons (docs/model.md §12.3).

The interval of a mean over n replicas is Student's t interval,
``mean ± t_{(1+c)/2, n−1} · s / √n`` with s the sample standard deviation: the replicas
are independent draws of the declared perturbations. A claim "law A has the lower
error" is the paired comparison of the two laws on the same replicas: the per-replica
difference d_i = A_i − B_i, its mean and t interval; the claim holds when the whole
interval lies below zero, does not hold when it lies above, and is inconclusive when it
contains zero. One replica has no interval; its verdict is the sign of d alone and is
marked so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

HOLDS, FAILS, INCONCLUSIVE, SINGLE_HOLDS, SINGLE_FAILS = (
    "holds",
    "does not hold",
    "inconclusive",
    "holds (single run, no CI)",
    "does not hold (single run, no CI)",
)
#: The verdict of a claim no replica has a value for (no robot entered the region).
NO_DATA = "no data"
#: What every interval of the package is, for the pages and metrics.json.
METHOD = "Student's t interval of the mean over replicas (paired differences for the claims)"


@dataclass(frozen=True)
class Interval:
    """A mean over replicas and its confidence interval.

    Attributes
    ----------
    mean : float
        The sample mean (NaN without finite values).
    low, high : float
        The interval's ends (NaN with fewer than two finite values).
    n : int
        Finite values the mean is over.
    sd : float
        Sample standard deviation (NaN with fewer than two values).
    """

    mean: float
    low: float
    high: float
    n: int
    sd: float

    @property
    def half_width(self) -> float:
        """Half the interval's width (NaN without an interval)."""
        return (self.high - self.low) / 2

    def as_dict(self) -> dict[str, float | int | None]:
        """JSON-ready fields: mean, low, high, half_width, sd, n (NaN → None)."""

        def clean(v: float) -> float | None:
            return None if not math.isfinite(v) else float(v)

        return {
            "mean": clean(self.mean),
            "low": clean(self.low),
            "high": clean(self.high),
            "half_width": clean(self.half_width),
            "sd": clean(self.sd),
            "n": self.n,
        }


def mean_ci(values: np.ndarray | list[float], confidence: float = 0.95) -> Interval:
    """Mean of the finite ``values`` and its Student t interval.

    Parameters
    ----------
    values : array_like
        One value per replica; NaN (a metric a replica lacks) is left out.
    confidence : float
        Level of the interval, in (0, 1).
    """
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0, math.nan)
    mean = float(v.mean())
    if n == 1:
        return Interval(mean, math.nan, math.nan, 1, math.nan)
    sd = float(v.std(ddof=1))
    from scipy import stats  # on first use: importing scipy.stats is about a second of every start

    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sd / math.sqrt(n)
    return Interval(mean, mean - half, mean + half, n, sd)


def verdict(diff: Interval) -> str:
    """The verdict on "the difference is below zero" from its interval.

    Parameters
    ----------
    diff : Interval
        The paired difference (claimed better minus the other).
    """
    if diff.n == 0:
        return NO_DATA
    if diff.n == 1:
        return SINGLE_HOLDS if diff.mean < 0 else SINGLE_FAILS
    if diff.high < 0:
        return HOLDS
    if diff.low > 0:
        return FAILS
    return INCONCLUSIVE
