"""Recovery after a swap of rewards: when a swapped run is back at its control's level.

Recovery (:func:`recovery`): on the curves averaged over runs, the first t >= 0
such that the swapped agent's mean reward over ``[swap + t, swap + t + W)``
(W = ``RECOVERY_WINDOW``) is at least ``RECOVERY_FRACTION`` of the control's over
the same window; ``inf`` ("never") if no such window fits in the run.
:func:`recovery_ci` gives it with its paired bootstrap interval. Here (not in the job
that runs the experiment) so that the analysis and the job share one definition.
"""
from __future__ import annotations

import math

import numpy as np

from experiments.analysis.stats import BOOTSTRAP_DRAWS, BOOTSTRAP_SEED

RECOVERY_WINDOW = 5_000
RECOVERY_FRACTION = 0.9
CI_STEP = 10
"""Resolution (steps) of the window starts that recovery's bootstrap draws test."""
NEVER = math.inf


# --------------------------------------------------------------------------- the measure
def recovery(swapped: np.ndarray, control: np.ndarray, swap: int,
             window: int = RECOVERY_WINDOW, fraction: float = RECOVERY_FRACTION) -> float:
    """Steps after ``swap`` until the swapped curve recovers; ``inf`` if it never does.

    swapped, control: float[T] curves (reward per step averaged over runs) of the same
    length. The first t >= 0 with ``mean(swapped[swap+t : swap+t+window]) >= fraction *
    mean(control[swap+t : swap+t+window])``; windows never reach back before the swap.
    """
    s = np.asarray(swapped, dtype=np.float64)
    c = np.asarray(control, dtype=np.float64)
    if s.shape != c.shape or s.ndim != 1:
        raise ValueError(f"swapped and control must be curves of the same length, got {s.shape}, {c.shape}")
    if isinstance(swap, bool) or not isinstance(swap, (int, np.integer)) or not 0 <= swap <= s.size:
        raise ValueError(f"swap must be a step in [0, {s.size}], got {swap!r}")
    n = s.size - swap - window + 1  # windows that fit
    if n <= 0:
        return NEVER
    cs = np.concatenate([[0.0], np.cumsum(s[swap:])])
    cc = np.concatenate([[0.0], np.cumsum(c[swap:])])
    ws = cs[window:window + n] - cs[:n]
    wc = cc[window:window + n] - cc[:n]
    hit = np.flatnonzero(ws >= fraction * wc)
    return float(hit[0]) if hit.size else NEVER


def recovery_ci(swapped: np.ndarray, control: np.ndarray, swap: int, draws: int | None = None,
                seed: int | None = None, window: int = RECOVERY_WINDOW,
                fraction: float = RECOVERY_FRACTION) -> tuple[float, float, float]:
    """(recovery, low, high): recovery of the run-averaged curves and its paired bootstrap 95% CI.

    swapped, control: reward[R, T] of the same R runs (run i of both has the same seed),
    resampled together (pairs kept). The estimate and every bootstrap draw test the same
    windows, starting every ``CI_STEP`` steps after the swap (so recovery is given at 10-step
    resolution: the first such start at or after :func:`recovery`'s exact value, which keeps
    a report of a full experiment to seconds): the estimate is the draw that takes every run
    once. ``inf`` means "never" (in that share of draws, for a bound). A first crossing is
    not a smooth statistic, so the estimate may still lie outside its percentile interval
    when resamples cross much earlier or later than the sample itself.
    """
    draws = BOOTSTRAP_DRAWS if draws is None else draws
    seed = BOOTSTRAP_SEED if seed is None else seed
    s = np.asarray(swapped)
    c = np.asarray(control)
    if s.shape != c.shape or s.ndim != 2:
        raise ValueError(f"swapped and control must be reward[runs, steps] of one shape, got {s.shape}, {c.shape}")
    r = s.shape[0]
    k = CI_STEP
    wb = -(-window // k)  # the window in blocks (rounded up)
    nb = (s.shape[1] - swap) // k
    n = nb - wb + 1  # window starts that fit
    if n <= 0:
        return NEVER, (math.nan if r < 2 else NEVER), (math.nan if r < 2 else NEVER)
    bs = s[:, swap:swap + nb * k].reshape(r, nb, k).sum(axis=2, dtype=np.int64).astype(np.float64)
    bc = c[:, swap:swap + nb * k].reshape(r, nb, k).sum(axis=2, dtype=np.int64).astype(np.float64)
    # per run, the sum over each window: a draw's window sums are their weighted mean
    cs = np.concatenate([np.zeros((r, 1)), np.cumsum(bs, axis=1)], axis=1)
    cc = np.concatenate([np.zeros((r, 1)), np.cumsum(bc, axis=1)], axis=1)
    ws = cs[:, wb:wb + n] - cs[:, :n]
    wc = fraction * (cc[:, wb:wb + n] - cc[:, :n])

    def first(wts):
        hit = np.flatnonzero(wts @ ws >= wts @ wc)
        return float(hit[0] * k) if hit.size else NEVER

    est = first(np.ones(r))
    if r < 2:
        return est, math.nan, math.nan
    rng = np.random.Generator(np.random.PCG64(seed))
    vals = np.empty(draws)
    for d in range(draws):
        vals[d] = first(np.bincount(rng.integers(0, r, r), minlength=r).astype(np.float64))
    lo, hi = np.quantile(vals, [0.025, 0.975], method="inverted_cdf")
    return est, float(lo), float(hi)
