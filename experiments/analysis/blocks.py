"""Runs of any length read per block: reward per 150,000-step block, and whether it falls.

The idea: a long run (``horde run long``: 1,500,000 steps) is ten of the paper's runs
end to end, so it is read as ten blocks of 150,000 steps, each block's reward
compared with the paper's budget. Per agent (``R`` runs):

- ``blocks``: each block's reward per run, then mean and 95% t-interval over runs;
- ``last_vs_best``: the last block minus the best earlier block (the earlier block
  with the highest mean), with a 95% percentile-bootstrap interval that resamples
  runs (each run's blocks stay together: paired by run) and chooses the best earlier
  block again in every draw, so that picking the best is part of the interval;
- ``never_unlearns``: for every block j >= 2, ``mean_j − 0.95 · max_{i<j} mean_i``
  with the same bootstrap: *met* if the interval lies at or above 0, *not met* if
  below, else *inconclusive*; the agent never unlearns when every block's test is
  met, unlearns when any is not met, and is inconclusive otherwise.

Only agents whose runs hold at least two whole blocks are read; a tail shorter than
a block is left out (and said). Nothing here re-runs anything.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from experiments.analysis.stats import BOOTSTRAP_DRAWS, BOOTSTRAP_SEED, mean_ci

BLOCK_STEPS = 150_000
"""Steps per block: the paper's budget of one run."""
KEEP_FRACTION = 0.95
"""``never_unlearns``: every block at least this share of its best earlier block."""
MET, NOT_MET, INCONCLUSIVE = "met", "not met", "inconclusive"


def block_rewards(reward: np.ndarray, block: int = BLOCK_STEPS) -> np.ndarray:
    """float64[R, B]: each run's reward in each whole block of ``block`` steps."""
    r = np.asarray(reward)
    nb = r.shape[1] // block
    return r[:, : nb * block].reshape(r.shape[0], nb, block).sum(axis=2, dtype=np.int64).astype(
        np.float64)


def _bootstrap_rows(stat, x: np.ndarray, draws: int = BOOTSTRAP_DRAWS,
                    seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """(stat(x), low, high): percentile bootstrap over the rows (runs) of x, each row whole."""
    est = float(stat(x))
    if x.shape[0] < 2:
        return est, math.nan, math.nan
    rng = np.random.Generator(np.random.PCG64(seed))
    vals = np.array([stat(x[rng.integers(0, x.shape[0], x.shape[0])]) for _ in range(draws)])
    lo, hi = np.quantile(vals, [0.025, 0.975])
    return est, float(lo), float(hi)


def against_best_earlier(b: np.ndarray, j: int, fraction: float = 1.0) -> tuple[float, float, float]:
    """``mean_j − fraction · max_{i<j} mean_i`` over runs b: float64[R, B], with its paired
    bootstrap interval (runs resampled whole, the best earlier block chosen in each draw)."""
    if j < 1:
        raise ValueError(f"block index {j} has no earlier block")

    def stat(x):
        m = x.mean(axis=0)
        return m[j] - fraction * m[:j].max()

    return _bootstrap_rows(stat, b)


def verdict(lo: float, hi: float, threshold: float = 0.0) -> str:
    """The goal ``X >= threshold`` from X's interval: met, not met or inconclusive."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return INCONCLUSIVE
    return MET if lo >= threshold else NOT_MET if hi < threshold else INCONCLUSIVE


def combine(verdicts) -> str:
    """All met: met; any not met: not met; else inconclusive."""
    vs = list(verdicts)
    if vs and all(v == MET for v in vs):
        return MET
    return NOT_MET if NOT_MET in vs else INCONCLUSIVE


def agent_blocks(reward: np.ndarray, block: int = BLOCK_STEPS) -> dict[str, Any] | None:
    """The block statistics of one agent's runs (int8[R, T]); None if fewer than 2 blocks."""
    b = block_rewards(reward, block)
    nb = b.shape[1]
    if nb < 2:
        return None
    rows = [dict(zip(("mean", "low", "high"), mean_ci(b[:, j]))) for j in range(nb)]
    means = b.mean(axis=0)
    best = int(np.argmax(means[:-1]))
    lvb = against_best_earlier(b, nb - 1)
    tests = []
    for j in range(1, nb):
        d, lo, hi = against_best_earlier(b, j, KEEP_FRACTION)
        tests.append({"block": j + 1, "estimate": d, "ci95": [lo, hi], "verdict": verdict(lo, hi)})
    return {"runs": int(b.shape[0]), "block_steps": block, "blocks": rows,
            "tail_steps": int(reward.shape[1] - nb * block),
            "best_earlier_block": best + 1,
            "last_vs_best": {"estimate": lvb[0], "ci95": [lvb[1], lvb[2]],
                             "ratio": float(means[-1] / means[best]) if means[best] else math.nan},
            "never_unlearns": {"tests": tests, "verdict": combine(t["verdict"] for t in tests)}}


def block_report(data: Mapping[str, Any], block: int = BLOCK_STEPS) -> dict[str, Any]:
    """``{agent: agent_blocks(...)}`` for every agent (AgentData) with at least two blocks."""
    out = {}
    for name, a in data.items():
        s = agent_blocks(a.reward, block)
        if s is not None:
            out[name] = s
    return out


def _n(x: float) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:,.0f}"


def to_markdown(rep: Mapping[str, Any]) -> str:
    """The block table (one row per agent) and the per-agent verdicts, as markdown."""
    if not rep:
        return ""
    nb = max(len(s["blocks"]) for s in rep.values())
    block = next(iter(rep.values()))["block_steps"]
    lines = [f"## Reward per {block:,}-step block", "",
             f"Mean over runs of the reward in each block of {block:,} steps, 95% t-interval "
             "below it; **last − best**: the last block minus the best earlier block (bootstrap "
             "over runs, paired by run, the best re-chosen in each draw); **never unlearns**: "
             f"every block >= {KEEP_FRACTION:.0%} of its best earlier block, each block's "
             "difference judged by its own interval (met / not met / inconclusive; met when "
             "all are met).", "",
             "| agent | runs | " + " | ".join(str(j + 1) for j in range(nb))
             + " | last − best | 95% CI | never unlearns |",
             "|---|---:|" + "---:|" * nb + "---:|---|---|"]
    for name, s in rep.items():
        cells = [f"{_n(r['mean'])}<br>[{_n(r['low'])}, {_n(r['high'])}]" for r in s["blocks"]]
        cells += [""] * (nb - len(cells))
        lvb = s["last_vs_best"]
        nu = s["never_unlearns"]
        failing = [str(t["block"]) for t in nu["tests"] if t["verdict"] != MET]
        why = f" (blocks {', '.join(failing)})" if failing and nu["verdict"] != MET else ""
        lines.append(f"| {name} | {s['runs']} | " + " | ".join(cells)
                     + f" | {_n(lvb['estimate'])} (block {s['best_earlier_block']}) | "
                       f"[{_n(lvb['ci95'][0])}, {_n(lvb['ci95'][1])}] | {nu['verdict']}{why} |")
    tails = {n: s["tail_steps"] for n, s in rep.items() if s["tail_steps"]}
    if tails:
        lines += ["", "Left out (shorter than a block): " + ", ".join(
            f"{n} the last {t:,} steps" for n, t in tails.items()) + "."]
    return "\n".join(lines + [""])
