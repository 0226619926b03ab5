"""Two agents compared by the 95% CI of their own difference and ratio (``horde compare``).

The one idea: a difference between two agents (or one agent at two settings) is judged
by the bootstrap interval of the difference itself, never by whether two intervals
overlap. Each side is ``DIR:AGENT``, the runs of one agent in one results directory.
The runs are paired (resampled together, run i with run i) when both sides played the
same seeds run by run — one agent at two points of a sweep, whose seeds are common
random numbers — and resampled independently otherwise (two agents: ``run_seed(S, A,
i)`` depends on the agent, so they never play the same boards).

Measures per run: ``total`` (reward over the run), ``first10k`` / ``first30k`` (reward
earned in the first 10,000 / 30,000 steps: how fast an agent learns at first, which an
agent that learns nothing cannot win) and ``final`` (reward per step over the last 10%).
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from experiments import store
from experiments.analysis.stats import BOOTSTRAP_DRAWS, BOOTSTRAP_SEED, bootstrap_ci, mean_ci

MEASURES = {
    "total": "total reward",
    "first10k": "reward in the first 10,000 steps",
    "first30k": "reward in the first 30,000 steps",
    "final": "reward per step, last 10% of the run",
}


def measure(reward: np.ndarray, name: str) -> np.ndarray:
    """float64[R]: the measure ``name`` (a key of MEASURES, or ``window:START:STOP``: the reward
    earned in steps [START, STOP)) of each run of reward[R, T]."""
    r = np.asarray(reward)
    if name.startswith("window:"):
        start, stop = _window(name)
        if stop > r.shape[1]:
            raise ValueError(f"{name}: the runs have {r.shape[1]:,} steps, fewer than {stop:,}")
        return r[:, start:stop].sum(axis=1, dtype=np.int64).astype(np.float64)
    if name == "total":
        return r.sum(axis=1, dtype=np.int64).astype(np.float64)
    if name in ("first10k", "first30k"):
        n = 10_000 if name == "first10k" else 30_000
        if r.shape[1] < n:
            raise ValueError(f"{name}: the runs have {r.shape[1]:,} steps, fewer than {n:,}")
        return r[:, :n].sum(axis=1, dtype=np.int64).astype(np.float64)
    if name == "final":
        k = max(1, int(round(0.1 * r.shape[1])))
        return r[:, -k:].mean(axis=1, dtype=np.float64)
    raise ValueError(f"unknown measure {name!r}: choose one of {', '.join(MEASURES)}")


def _window(name: str) -> tuple[int, int]:
    try:
        _, a, b = name.split(":")
        start, stop = int(a), int(b)
    except ValueError:
        raise ValueError(f"{name!r}: expected window:START:STOP, e.g. window:75000:77000") from None
    if not 0 <= start < stop:
        raise ValueError(f"{name!r}: need 0 <= START < STOP")
    return start, stop


def describe(name: str) -> str:
    if name.startswith("window:"):
        start, stop = _window(name)
        return f"reward in steps [{start:,}, {stop:,})"
    return MEASURES[name]


@dataclass
class Side:
    """One side of a comparison: an agent's runs in one results directory."""

    label: str
    reward: np.ndarray
    seeds: np.ndarray


def load_side(spec: str) -> Side:
    """``DIR:AGENT`` -> its runs (the agent's name may hold ':' only after the first one)."""
    d, sep, agent = str(spec).partition(":")
    if not sep or not d or not agent:
        raise ValueError(f"{spec!r}: expected DIR:AGENT, e.g. results/modalities:N7v3")
    if not (Path(d) / store.MANIFEST).is_file():
        raise ValueError(f"{d}: not a results directory (no {store.MANIFEST}); name a results "
                         "directory or one point of a sweep")
    runs = store.load_agent(d, agent)
    order = np.argsort(runs["run"])
    return Side(f"{agent} ({d})", runs["reward"][order], np.asarray(runs["seed"])[order])


def paired(a: Side, b: Side) -> bool:
    """Whether run i of a and run i of b played the same seed, for every i."""
    return a.seeds.shape == b.seeds.shape and bool(np.array_equal(a.seeds, b.seeds))


def compare(a: Side, b: Side, name: str = "total", draws: int = BOOTSTRAP_DRAWS,
            seed: int = BOOTSTRAP_SEED) -> dict[str, Any]:
    """Means, difference a - b and ratio a / b of the measure, each with its 95% CI."""
    xa, xb = measure(a.reward, name), measure(b.reward, name)
    pair = paired(a, b)
    if pair:
        both = np.c_[xa, xb]
        diff = bootstrap_ci(lambda x: x[:, 0].mean() - x[:, 1].mean(), both, draws=draws, seed=seed)
        ratio = bootstrap_ci(lambda x: _ratio(x[:, 0], x[:, 1]), both, draws=draws, seed=seed)
    else:
        diff = bootstrap_ci(lambda x, y: x.mean() - y.mean(), xa, xb, draws=draws, seed=seed)
        ratio = bootstrap_ci(_ratio, xa, xb, draws=draws, seed=seed)
    return {"measure": name, "a": a.label, "b": b.label, "paired": pair,
            "mean_a": mean_ci(xa), "mean_b": mean_ci(xb), "runs": (xa.size, xb.size),
            "difference": diff, "ratio": ratio, "verdict": _verdict(diff)}


def _ratio(x: np.ndarray, y: np.ndarray) -> float:
    my = float(np.mean(y))
    return float(np.mean(x)) / my if my != 0 else math.nan


def _verdict(diff) -> str:
    _, lo, hi = diff
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "not estimable"
    return "a > b" if lo > 0 else "a < b" if hi < 0 else "no difference measurable"


def goal(lo: float, hi: float, g: float) -> str:
    """A goal "X >= g" by X's interval: met (lo >= g), not met (hi < g), else inconclusive."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return "inconclusive"
    return "met" if lo >= g else "not met" if hi < g else "inconclusive"


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "nan"
    return f"{x:,.1f}" if abs(x) >= 10 else f"{x:.4g}"


def format_result(r: dict[str, Any], ratio_goal: float | None = None) -> str:
    ma, mb, (d, dlo, dhi), (q, qlo, qhi) = r["mean_a"], r["mean_b"], r["difference"], r["ratio"]
    how = "paired bootstrap (same seeds run by run)" if r["paired"] else "unpaired bootstrap"
    lines = [f"{describe(r['measure'])}:",
             f"  a = {r['a']}: {_fmt(ma[0])} [{_fmt(ma[1])}, {_fmt(ma[2])}] ({r['runs'][0]} runs)",
             f"  b = {r['b']}: {_fmt(mb[0])} [{_fmt(mb[1])}, {_fmt(mb[2])}] ({r['runs'][1]} runs)",
             f"  a - b = {_fmt(d)} [{_fmt(dlo)}, {_fmt(dhi)}] ({how}): {r['verdict']}",
             f"  a / b = {q:.3f} [{qlo:.3f}, {qhi:.3f}]"]
    if ratio_goal is not None:
        lines.append(f"  goal a / b >= {ratio_goal:g}: {goal(qlo, qhi, ratio_goal)}")
    return "\n".join(lines)


def recovery_of(swapped: Side, control: Side, swap: int) -> dict[str, Any]:
    """Recovery of ``swapped`` against ``control`` after a swap at step ``swap``, with its
    paired bootstrap CI (``experiments.analysis.recovery``; the two must share their seeds)."""
    from experiments.analysis.recovery import RECOVERY_FRACTION, RECOVERY_WINDOW, recovery_ci

    if not paired(swapped, control):
        raise ValueError(f"--recovery compares a run with its own control: {swapped.label} and "
                         f"{control.label} did not play the same seeds run by run")
    est, lo, hi = recovery_ci(swapped.reward, control.reward, swap)
    return {"swap": swap, "recovery": (est, lo, hi), "window": RECOVERY_WINDOW,
            "fraction": RECOVERY_FRACTION}


def _steps(x: float) -> str:
    return "never" if x == math.inf else "nan" if not math.isfinite(x) else f"{x:,.0f}"


def cmd_compare(args: argparse.Namespace) -> int:
    a, b = load_side(args.a), load_side(args.b)
    for name in args.measure:
        print(format_result(compare(a, b, name), args.ratio_goal))
    if args.recovery is not None:
        r = recovery_of(a, b, args.recovery)
        est, lo, hi = r["recovery"]
        print(f"recovery of a against its control b after the swap at {args.recovery:,} (first "
              f"window of {r['window']:,} steps at >= {r['fraction']:.0%} of b's, starts every 10 "
              f"steps): {_steps(est)} [{_steps(lo)}, {_steps(hi)}] (paired bootstrap)")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "compare", help="two agents' difference and ratio, each with its own 95% CI",
        description="Compare agent a with agent b (each DIR:AGENT, an agent's runs in a results "
                    "directory or a sweep point): their means, the difference a - b and the ratio "
                    "a / b, each with a percentile bootstrap 95% interval of its own. Runs are "
                    "paired when both sides played the same seeds run by run (one agent at two "
                    "sweep points), unpaired otherwise (two agents never share boards).")
    p.add_argument("a", metavar="DIR:AGENT")
    p.add_argument("b", metavar="DIR:AGENT")
    p.add_argument("--measure", action="append", choices=list(MEASURES), default=None,
                   help="per-run measure (repeatable; default total): " +
                        "; ".join(f"{k}: {v}" for k, v in MEASURES.items()).replace("%", "%%"))
    p.add_argument("--window", action="append", default=[], metavar="START:STOP",
                   help="also the reward earned in steps [START, STOP) (repeatable), e.g. "
                        "75000:77000 for the first 2,000 steps after a swap at 75,000")
    p.add_argument("--recovery", type=int, default=None, metavar="SWAP",
                   help="a is a swapped run and b its control (same seeds): steps after the swap "
                        "at step SWAP until a's reward over a 5,000-step window is 90%% of b's, "
                        "with its paired bootstrap 95%% CI")
    p.add_argument("--ratio-goal", type=float, default=None, metavar="G",
                   help="also judge the goal a / b >= G by the ratio's CI (met when its lower end "
                        "is >= G, not met when its upper end is < G, else inconclusive)")
    p.set_defaults(func=lambda args: cmd_compare(_defaults(args)))


def _defaults(args):
    windows = [f"window:{w}" for w in args.window]
    for w in windows:
        _window(w)
    if not args.measure:
        args.measure = [] if windows else ["total"]
    args.measure = list(args.measure) + windows
    return args
