"""The ceiling: an agent's reward as a percentage of the oracle's, with its bootstrap CI.

One definition for every report: % of oracle = mean total reward of the agent's runs /
mean total reward of the oracle's runs × 100 (the oracle, envs.waterworld.oracle, is
the controller that knows the board: docs/baselines.md, "The ceiling"). The 95%
interval is the percentile bootstrap of that ratio, resampling the agent's runs and
the oracle's independently (``stats.bootstrap_ci`` with ``ratio_of_means``): unpaired,
because run i of two agents has two different seeds (``run_seed(S, A, i)``), so they
do not play the same boards. Only runs of the same length are compared.
"""
from __future__ import annotations

import math

import numpy as np

from experiments.analysis.stats import bootstrap_ci, ratio_of_means

ORACLE = "oracle"
"""The agent name of the ceiling (experiments.config.ORACLE)."""
DEFINITION = ("mean total reward of the agent / mean total reward of the oracle (the controller "
              "that knows the board) x 100, runs of the same length; 95% CI: bootstrap of the ratio, "
              "the two agents' runs resampled independently (they play different seeds)")


def pct_of_oracle(totals, oracle_totals) -> tuple[float, float, float]:
    """(percent, low, high): 100 · mean(totals) / mean(oracle_totals) and its bootstrap 95% CI."""
    a = np.asarray(totals, dtype=np.float64)
    b = np.asarray(oracle_totals, dtype=np.float64)
    if a.size == 0 or b.size == 0:
        return math.nan, math.nan, math.nan
    est, lo, hi = bootstrap_ci(ratio_of_means, a, b)
    return 100.0 * est, 100.0 * lo, 100.0 * hi


def format_pct(pct: tuple[float, float, float], missing: str = "n/a") -> str:
    """``21.4% [20.6, 22.2]``; ``missing`` when not estimable; no interval from a single run."""
    est, lo, hi = pct
    if not math.isfinite(est):
        return missing
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{est:.1f}%"
    return f"{est:.1f}% [{lo:.1f}, {hi:.1f}]"
