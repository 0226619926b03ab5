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


# --------------------------------------------------------------------------- the long-run goal
ORACLE_SHARE = 0.5
"""Goal (b): the tenth block earns at least this share of the oracle's 150,000-step reward."""


def _unpaired_bootstrap(stat, a: np.ndarray, b: np.ndarray, draws: int = BOOTSTRAP_DRAWS,
                        seed: int = BOOTSTRAP_SEED) -> tuple[float, float, float]:
    """(stat(a, b), low, high): a and b resampled independently (different runs' boards)."""
    est = float(stat(a, b))
    if a.shape[0] < 2 or b.shape[0] < 2:
        return est, math.nan, math.nan
    rng = np.random.Generator(np.random.PCG64(seed))
    vals = np.array([stat(a[rng.integers(0, a.shape[0], a.shape[0])],
                          b[rng.integers(0, b.shape[0], b.shape[0])]) for _ in range(draws)])
    lo, hi = np.quantile(vals[np.isfinite(vals)], [0.025, 0.975])
    return est, float(lo), float(hi)


def long_run_goal(candidate: np.ndarray, constant: np.ndarray, oracle: np.ndarray,
                  paired: bool, block: int = BLOCK_STEPS) -> dict[str, Any]:
    """The three parts of the long-run goal for one candidate agent, each with its verdict.

    candidate: int8[R, T] with T >= 10 blocks; constant: int8[R', >= block] the best
    constant-α agent's runs (its first block is the bar); oracle: int8[R'', >= block] the
    oracle's runs (its first ``block`` steps are its 150,000-step reward). paired: the
    candidate and the constant agent share their runs' seeds (the same agent name under
    the same experiment seed), so their first blocks are compared run by run.
    (a) never unlearns (:func:`agent_blocks`); (b) mean block 10 / mean oracle >= 0.5,
    bootstrap ratio interval (independent samples); (c) first block minus the constant
    agent's >= 0 ("loses nothing"), bootstrap difference interval (paired by run when
    ``paired``); each met when its interval's lower end clears the bar.
    """
    cb = block_rewards(candidate, block)
    if cb.shape[1] < 10:
        raise ValueError(f"the goal reads ten blocks of {block:,} steps; the runs hold {cb.shape[1]}")
    nu = agent_blocks(candidate, block)["never_unlearns"]
    o = block_rewards(oracle, block)[:, 0]
    r = _unpaired_bootstrap(lambda a, b: a.mean() / b.mean(), cb[:, 9], o)
    k = block_rewards(constant, block)[:, 0]
    if paired:
        if k.shape[0] != cb.shape[0]:
            raise ValueError("paired first blocks need as many runs of both agents")
        d = _bootstrap_rows(lambda x: (x[:, 0] - x[:, 1]).mean(), np.stack([cb[:, 0], k], axis=1))
    else:
        d = _unpaired_bootstrap(lambda a, b: a.mean() - b.mean(), cb[:, 0], k)
    parts = {"never_unlearns": {"verdict": nu["verdict"], "tests": nu["tests"]},
             "tenth_block_vs_oracle": {"estimate": r[0], "ci95": [r[1], r[2]],
                                       "verdict": verdict(r[1], r[2], ORACLE_SHARE),
                                       "block10_mean": float(cb[:, 9].mean()),
                                       "oracle_mean": float(o.mean())},
             "first_block_vs_constant": {"estimate": d[0], "ci95": [d[1], d[2]],
                                         "verdict": verdict(d[1], d[2], 0.0), "paired": paired,
                                         "first_block_mean": float(cb[:, 0].mean()),
                                         "constant_mean": float(k.mean())}}
    parts["verdict"] = combine(p["verdict"] for p in parts.values() if isinstance(p, dict))
    return parts


# --------------------------------------------------------------------------- horde blocks
def _results(path):
    """(label, AgentData by name) for a results directory, or one per point of a sweep."""
    from pathlib import Path

    from experiments.analysis.report import load_results

    p = Path(path)
    if (p / "sweep.json").is_file() and not (p / "manifest.json").is_file():
        return [(f"{p.name}/{d.name}", load_results([d])) for d in sorted(p.iterdir())
                if (d / "manifest.json").is_file()]
    return [(p.name, load_results([p]))]


def compact_rows(paths, agents=None, block: int = BLOCK_STEPS) -> list[dict[str, Any]]:
    """One row per (results directory or sweep point, agent) whose runs hold two blocks or more."""
    rows = []
    for path in paths:
        for label, data in _results(path):
            for name, a in data.items():
                if agents and name not in agents:
                    continue
                s = agent_blocks(a.reward, block)
                if s is not None:
                    rows.append({"source": label, "agent": name, **s})
    return rows


def compact_markdown(rows) -> str:
    """The rows of :func:`compact_rows` as one markdown table (blocks 1, 2, 5 and the last)."""
    lines = ["| setting | agent | runs | block 1 | 2 | 5 | last | best earlier | last − best [95% CI] "
             "| never unlearns |", "|---|---|---:|---:|---:|---:|---:|---:|---|---|"]
    for r in rows:
        b = [x["mean"] for x in r["blocks"]]
        pick = [b[0], b[1] if len(b) > 1 else math.nan, b[4] if len(b) > 4 else math.nan, b[-1]]
        lvb = r["last_vs_best"]
        lines.append(f"| {r['source']} | {r['agent']} | {r['runs']} | "
                     + " | ".join(_n(v) for v in pick)
                     + f" | {_n(b[r['best_earlier_block'] - 1])} (block {r['best_earlier_block']}) | "
                       f"{_n(lvb['estimate'])} [{_n(lvb['ci95'][0])}, {_n(lvb['ci95'][1])}] | "
                       f"{r['never_unlearns']['verdict']} |")
    return "\n".join(lines)


def _agent_at(spec: str):
    """``DIR:AGENT`` -> that agent's int8[R, T] rewards and the experiment seed of DIR."""
    from experiments import store

    d, sep, agent = spec.rpartition(":")
    if not sep or not d or not agent:
        raise ValueError(f"{spec!r}: expected DIR:AGENT")
    seed = store.read_manifest(d)["config"].get("seed", 0)
    return store.load_agent(d, agent)["reward"], agent, int(seed)


def goal_markdown(g: Mapping[str, Any], names: Mapping[str, str]) -> str:
    """The goal's three rows and its verdict, as markdown."""
    t, f = g["tenth_block_vs_oracle"], g["first_block_vs_constant"]
    nu = g["never_unlearns"]
    worst = min(nu["tests"], key=lambda x: x["estimate"])
    return "\n".join([
        f"Goal for {names['candidate']} (against {names['constant']} and {names['oracle']}): "
        f"**{g['verdict']}**", "",
        "| part | estimate | 95% CI | bar | verdict |", "|---|---:|---|---:|---|",
        f"| every block >= {KEEP_FRACTION:.0%} of its best earlier block (worst: block "
        f"{worst['block']}, block − {KEEP_FRACTION:.2f} × best earlier) | {_n(worst['estimate'])} | "
        f"[{_n(worst['ci95'][0])}, {_n(worst['ci95'][1])}] | 0 | {nu['verdict']} |",
        f"| block 10 ({t['block10_mean']:,.0f}) / oracle's 150,000 steps ({t['oracle_mean']:,.0f}) | "
        f"{t['estimate']:.3f} | [{t['ci95'][0]:.3f}, {t['ci95'][1]:.3f}] | {ORACLE_SHARE} | {t['verdict']} |",
        f"| block 1 ({f['first_block_mean']:,.0f}) − {names['constant']}'s block 1 "
        f"({f['constant_mean']:,.0f}){', paired by run' if f['paired'] else ''} | {_n(f['estimate'])} | "
        f"[{_n(f['ci95'][0])}, {_n(f['ci95'][1])}] | 0 | {f['verdict']} |", ""])


def cmd_blocks(args) -> int:
    import sys

    if args.goal:
        cand, cname, cseed = _agent_at(args.goal)
        if not (args.constant and args.oracle):
            raise ValueError("--goal needs --constant DIR:AGENT and --oracle DIR:AGENT")
        const, kname, kseed = _agent_at(args.constant)
        orc, oname, _ = _agent_at(args.oracle)
        g = long_run_goal(cand, const, orc, paired=(cname == kname and cseed == kseed
                                                    and cand.shape[0] == const.shape[0]))
        sys.stdout.write(goal_markdown(g, {"candidate": args.goal, "constant": args.constant,
                                           "oracle": args.oracle}) + "\n")
        return 0
    if not args.out:
        raise ValueError("name at least one results directory (or sweep), or use --goal")
    agents = set(args.agents.split(",")) if args.agents else None
    sys.stdout.write(compact_markdown(compact_rows(args.out, agents)) + "\n")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "blocks", help="reward per 150,000-step block of long runs, across directories and sweeps",
        description="One row per results directory (or sweep point) and agent: the mean reward of "
                    "blocks 1, 2, 5 and the last, the last block minus the best earlier one (run-"
                    "paired bootstrap 95% CI) and whether the agent never unlearns (every block >= "
                    "95% of its best earlier block, each by its own CI). With --goal: the long-run "
                    "goal for one agent (docs/long-runs.md).")
    p.add_argument("out", nargs="*", metavar="OUT", help="results directories or sweeps")
    p.add_argument("--agents", metavar="A,B", help="only these agents")
    p.add_argument("--goal", metavar="DIR:AGENT", help="the candidate agent of the goal")
    p.add_argument("--constant", metavar="DIR:AGENT", help="the best constant-alpha agent (its block 1 is the bar)")
    p.add_argument("--oracle", metavar="DIR:AGENT", help="the oracle's 150,000-step runs")
    p.set_defaults(func=cmd_blocks)
