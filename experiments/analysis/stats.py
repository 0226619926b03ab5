"""Small statistics for results: means with t-intervals, differences and ratios with their own
intervals, goals judged by intervals, and times to a level with censoring (Kaplan-Meier).

Numpy only (no scipy on purpose): the Student-t quantile comes from a table for
small degrees of freedom and the Cornish-Fisher expansion beyond (error below
1e-3 for df >= 10).  Every interval is a two-sided 95% interval; every
bootstrap draws from a fixed seed, so a report is a pure function of the
results on disk.  ``nan`` marks "not estimable" (e.g. a single run); ``inf`` a
time that is never reached (a Kaplan-Meier median above the follow-up).

Two samples are *paired* when their i-th values come from runs that share their
random streams (the same run seeds): the bootstrap then resamples run indices
jointly.  Otherwise they are resampled independently (*unpaired*).  A
difference between two agents is judged by the interval of the difference
itself, never by whether the two agents' own intervals overlap.
"""
from __future__ import annotations

import math
from typing import Any, Callable, Sequence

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


# --------------------------------------------------------------------------- bootstrap, general
def percentile_interval(vals: np.ndarray, draws: int | None = None) -> tuple[float, float]:
    """(low, high): the 2.5% and 97.5% percentiles of bootstrap values.

    nan values (statistic undefined in that resample) are dropped; +-inf are kept
    (a time never reached is a value, not a failure), and then order statistics
    are taken (no interpolation towards an infinity).  nan bounds when fewer than
    half of ``draws`` (default: ``vals.size``) values remain.
    """
    vals = np.asarray(vals, dtype=np.float64)
    n = vals.size if draws is None else draws
    vals = vals[~np.isnan(vals)]
    if vals.size == 0 or vals.size < n // 2:
        return math.nan, math.nan
    method = "linear" if np.isfinite(vals).all() else "inverted_cdf"
    lo, hi = np.quantile(vals, [0.025, 0.975], method=method)
    return float(lo), float(hi)


def bootstrap_values(stat: Callable[..., float], *samples, groups: Sequence[Any] | None = None,
                     paired: bool = False, draws: int = BOOTSTRAP_DRAWS,
                     seed: int = BOOTSTRAP_SEED) -> tuple[float, np.ndarray]:
    """(stat(samples), values of stat over ``draws`` resamples).

    Each sample is an array whose first axis is the run.  Samples with the same
    entry in ``groups`` are paired: one draw of run indices serves them all (they
    must have the same number of runs); samples in different groups are resampled
    independently.  ``paired=True`` puts every sample in one group; the default
    (no groups) resamples every sample independently.  An empty array of values
    when some group has fewer than 2 runs.
    """
    samples = tuple(np.asarray(s) for s in samples)
    if paired:
        groups = [0] * len(samples)
    elif groups is None:
        groups = list(range(len(samples)))
    if len(groups) != len(samples):
        raise ValueError(f"groups: {len(groups)} entries for {len(samples)} samples")
    sizes: dict[Any, int] = {}
    for s, g in zip(samples, groups):
        if sizes.setdefault(g, s.shape[0]) != s.shape[0]:
            raise ValueError(f"paired samples (group {g!r}) must have as many runs each, got "
                             f"{sizes[g]} and {s.shape[0]}")
    est = float(stat(*samples))
    if any(n < 2 for n in sizes.values()):
        return est, np.empty(0)
    rng = np.random.Generator(np.random.PCG64(seed))
    order = list(dict.fromkeys(groups))
    vals = np.empty(draws)
    for k in range(draws):
        idx = {g: rng.integers(0, sizes[g], sizes[g]) for g in order}
        vals[k] = stat(*(s[idx[g]] for s, g in zip(samples, groups)))
    return est, vals


def bootstrap_interval(stat: Callable[..., float], *samples, groups: Sequence[Any] | None = None,
                       paired: bool = False, draws: int = BOOTSTRAP_DRAWS,
                       seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """(stat(samples), low, high): percentile bootstrap (:func:`bootstrap_values`), infinities kept."""
    est, vals = bootstrap_values(stat, *samples, groups=groups, paired=paired, draws=draws, seed=seed)
    if vals.size == 0:
        return est, math.nan, math.nan
    return (est, *percentile_interval(vals, draws))


# --------------------------------------------------------------------------- differences and ratios
def _mean_draws(a: np.ndarray, b: np.ndarray, paired: bool, draws: int,
                seed: int) -> tuple[np.ndarray, np.ndarray] | None:
    """Bootstrap means of a and b (paired: the same run indices for both); None if a sample has < 2 runs."""
    if paired and a.size != b.size:
        raise ValueError(f"paired samples must have as many runs each, got {a.size} and {b.size}")
    if a.size < 2 or b.size < 2:
        return None
    rng = np.random.Generator(np.random.PCG64(seed))
    ia = rng.integers(0, a.size, (draws, a.size))
    ib = ia if paired else rng.integers(0, b.size, (draws, b.size))
    return a[ia].mean(axis=1), b[ib].mean(axis=1)


def bootstrap_diff_ci(a: Sequence[float], b: Sequence[float], *, paired: bool = False,
                      draws: int = BOOTSTRAP_DRAWS, seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """(mean(a) - mean(b), low, high): percentile bootstrap 95% interval of the difference itself.

    ``paired``: a[i] and b[i] come from runs sharing their random streams; run
    indices are resampled jointly (then a and b need as many runs).  Unpaired:
    each sample is resampled on its own.
    """
    a, b = np.asarray(a, np.float64).ravel(), np.asarray(b, np.float64).ravel()
    if a.size == 0 or b.size == 0:
        return math.nan, math.nan, math.nan
    est = float(a.mean() - b.mean())
    m = _mean_draws(a, b, paired, draws, seed)
    if m is None:
        return est, math.nan, math.nan
    return (est, *percentile_interval(m[0] - m[1]))


def bootstrap_ratio_ci(a: Sequence[float], b: Sequence[float], *, paired: bool = False,
                       draws: int = BOOTSTRAP_DRAWS, seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """(mean(a) / mean(b), low, high): percentile bootstrap 95% interval of the ratio of means.

    Pairing as in :func:`bootstrap_diff_ci`.  Resamples where mean(b) is 0 are
    dropped; nan throughout when mean(b) is 0.
    """
    a, b = np.asarray(a, np.float64).ravel(), np.asarray(b, np.float64).ravel()
    if a.size == 0 or b.size == 0:
        return math.nan, math.nan, math.nan
    est = ratio_of_means(a, b)
    m = _mean_draws(a, b, paired, draws, seed)
    if m is None or not math.isfinite(est):
        return est, math.nan, math.nan
    ma, mb = m
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(mb != 0, ma / np.where(mb != 0, mb, 1.0), np.nan)
    return (est, *percentile_interval(r))


# --------------------------------------------------------------------------- goals
MET, NOT_MET, GOAL_INCONCLUSIVE = "met", "not met", "inconclusive"


def goal_verdict(lo: float, hi: float, goal: float, *, at_least: bool = True) -> str:
    """A goal judged by the 95% interval [lo, hi] of its quantity X.

    ``at_least`` (X >= goal): *met* when lo >= goal, *not met* when hi < goal;
    otherwise (X <= goal): met when hi <= goal, not met when lo > goal.  Anything
    else, and an interval that is not known (nan), is *inconclusive*.  The point
    estimate never decides: an estimate above the goal with the interval's lower
    end below it is inconclusive.
    """
    if math.isnan(lo) or math.isnan(hi):
        return GOAL_INCONCLUSIVE
    if at_least:
        return MET if lo >= goal else NOT_MET if hi < goal else GOAL_INCONCLUSIVE
    return MET if hi <= goal else NOT_MET if lo > goal else GOAL_INCONCLUSIVE


# --------------------------------------------------------------------------- times to a level (censored)
def time_to_level(reward: np.ndarray, level: float, window: int, every: int = 1000) -> tuple[np.ndarray, np.ndarray]:
    """Per run: the first step at which the run's reward rate reaches ``level``, and whether it did.

    reward: [R, T] rewards per step.  The rate at step t (t = every, 2 every, ...,
    up to T) is the reward of steps [t - window, t) divided by ``window``; steps
    before 0 count as paying 0, so the measure has no floor at ``window`` and
    a run cannot reach the level early on a few lucky steps (it must earn
    ``level * window`` in at most ``window`` steps).  Returns (times, reached):
    times float64[R] is the first such t, or the last evaluated step for a run that
    never reaches the level (right-censored there: reached False).
    """
    reward = np.asarray(reward)
    if reward.ndim != 2:
        raise ValueError(f"reward must be [runs, steps], got shape {reward.shape}")
    if window < 1 or every < 1:
        raise ValueError(f"window and every must be >= 1, got window={window}, every={every}")
    runs, steps = reward.shape
    ends = np.arange(every, steps + 1, every)
    if ends.size == 0:
        return np.zeros(runs), np.zeros(runs, dtype=bool)
    c = np.zeros((runs, steps + 1), dtype=np.int64)
    np.cumsum(reward, axis=1, dtype=np.int64, out=c[:, 1:])
    rate = (c[:, ends] - c[:, np.maximum(ends - window, 0)]) / float(window)
    hit = rate >= level
    reached = hit.any(axis=1)
    first = np.argmax(hit, axis=1)
    times = np.where(reached, ends[first], ends[-1]).astype(np.float64)
    return times, reached


def kaplan_meier(times: Sequence[float], reached: Sequence[bool]) -> tuple[np.ndarray, np.ndarray]:
    """(t, S): the Kaplan-Meier estimate of P(time > t) just after each distinct event time t.

    times[i] is when run i reached the level (reached[i] True) or when it was
    last seen without reaching it (right-censored, reached[i] False).  At a time
    with both, the censored runs count as still at risk (censoring after events).
    """
    t = np.asarray(times, np.float64).ravel()
    e = np.asarray(reached, bool).ravel()
    if t.size != e.size:
        raise ValueError(f"times and reached differ in length: {t.size} and {e.size}")
    ev = np.unique(t[e])
    if ev.size == 0:
        return ev, np.ones(0)
    ts = np.sort(t)
    at_risk = ts.size - np.searchsorted(ts, ev, side="left")
    events = np.bincount(np.searchsorted(ev, t[e]), minlength=ev.size)
    return ev, np.cumprod(1.0 - events / at_risk)


def km_median(times: Sequence[float], reached: Sequence[bool]) -> float:
    """The Kaplan-Meier median: the first event time at which S drops to 0.5 or below; inf if it never does.

    inf means: fewer than half the runs are known to reach the level within
    their follow-up.  nan for no runs.
    """
    if np.asarray(times).size == 0:
        return math.nan
    t, s = kaplan_meier(times, reached)
    below = np.nonzero(s <= 0.5)[0]
    return float(t[below[0]]) if below.size else math.inf


def km_median_ci(times: Sequence[float], reached: Sequence[bool], *, draws: int = BOOTSTRAP_DRAWS,
                 seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """(median, low, high): :func:`km_median` with a bootstrap 95% interval over runs (inf kept)."""
    t = np.asarray(times, np.float64).ravel()
    e = np.asarray(reached, bool).ravel()
    return bootstrap_interval(lambda x: km_median(x[:, 0], x[:, 1] > 0), np.column_stack([t, e]),
                              draws=draws, seed=seed)


def km_median_ratio(a: np.ndarray, b: np.ndarray) -> float:
    """km_median(a) / km_median(b) of two [R, 2] arrays (time, reached): inf when only a never reaches
    half, nan when neither median is finite or b's is 0."""
    ma, mb = km_median(a[:, 0], a[:, 1] > 0), km_median(b[:, 0], b[:, 1] > 0)
    if math.isinf(ma) and math.isinf(mb) or mb == 0 or math.isnan(ma) or math.isnan(mb):
        return math.nan
    return 0.0 if math.isinf(mb) else ma / mb
