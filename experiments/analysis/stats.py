"""Small statistics for results: means with t-intervals, Welch differences, bootstrap ratios.

Numpy only (no scipy on purpose): the Student-t quantile comes from a table for
small degrees of freedom and the Cornish-Fisher expansion beyond (error below
1e-3 for df >= 10).  Every interval is a two-sided 95% interval; every
bootstrap draws from a fixed seed, so a report is a pure function of the
results on disk.  ``nan`` marks "not estimable" (e.g. a single run).
"""
from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

Z975 = 1.959963984540054
# t_{0.975, df} for df = 1..10
_T975 = (12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281)
BOOTSTRAP_SEED = 20210
BOOTSTRAP_DRAWS = 2000


def t975(df: float) -> float:
    """Two-sided 95% Student-t quantile for ``df`` degrees of freedom (nan if df < 1)."""
    if not df >= 1:
        return math.nan
    if df <= 10 and float(df).is_integer():
        return _T975[int(df) - 1]
    z = Z975
    return (z + (z ** 3 + z) / (4 * df) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * df ** 2)
            + (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / (384 * df ** 3))


def mean_ci(x: Sequence[float]) -> tuple[float, float, float]:
    """(mean, low, high): the mean and its 95% t-interval (nan bounds for fewer than 2 values)."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    m = float(x.mean())
    if x.size < 2:
        return m, math.nan, math.nan
    h = t975(x.size - 1) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return m, m - h, m + h


def diff_ci(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    """(mean(a) - mean(b), low, high) with Welch's 95% interval (independent samples)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    d = float(a.mean() - b.mean())
    if a.size < 2 or b.size < 2:
        return d, math.nan, math.nan
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se2 = va + vb
    if se2 == 0:
        return d, d, d
    df = se2 ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))
    h = t975(df) * math.sqrt(se2)
    return d, d - h, d + h


def sum_diff_ci(a: Sequence[float], parts: Sequence[Sequence[float]]) -> tuple[float, float, float]:
    """(mean(a) - Σ mean(p), low, high): Welch-Satterthwaite interval, all samples independent."""
    samples = [np.asarray(a, np.float64)] + [np.asarray(p, np.float64) for p in parts]
    d = float(samples[0].mean() - sum(p.mean() for p in samples[1:]))
    if any(s.size < 2 for s in samples):
        return d, math.nan, math.nan
    vs = [s.var(ddof=1) / s.size for s in samples]
    se2 = sum(vs)
    if se2 == 0:
        return d, d, d
    df = se2 ** 2 / sum(v ** 2 / (s.size - 1) for v, s in zip(vs, samples))
    h = t975(df) * math.sqrt(se2)
    return d, d - h, d + h


def bootstrap_ci(stat: Callable[..., float], *samples: np.ndarray, draws: int = BOOTSTRAP_DRAWS,
                 seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """(stat(samples), low, high): percentile bootstrap, resampling each sample's rows independently.

    ``stat`` takes the samples (arrays whose first axis is the run) and returns
    a float; nan draws (statistic undefined) are dropped.
    """
    samples = tuple(np.asarray(s) for s in samples)
    est = float(stat(*samples))
    if any(s.shape[0] < 2 for s in samples):
        return est, math.nan, math.nan
    rng = np.random.Generator(np.random.PCG64(seed))
    vals = np.empty(draws)
    for k in range(draws):
        vals[k] = stat(*(s[rng.integers(0, s.shape[0], s.shape[0])] for s in samples))
    vals = vals[np.isfinite(vals)]
    if vals.size < draws // 2:
        return est, math.nan, math.nan
    lo, hi = np.quantile(vals, [0.025, 0.975])
    return est, float(lo), float(hi)


def ratio_of_means(a: np.ndarray, b: np.ndarray) -> float:
    """mean(a) / mean(b), nan when mean(b) is 0."""
    mb = float(np.mean(b))
    return float(np.mean(a)) / mb if mb != 0 else math.nan
