"""The claims report: the paper's claims checked against saved results.

The idea: every claim is broken into stated, testable comparisons between
agents' per-run statistics, each with a 95% interval, and a verdict follows
mechanically — a comparison "A > B" *holds* when the interval of A − B lies
above 0, *does not hold* when it lies below 0, and is *inconclusive* when it
contains 0; a claim holds when all its parts hold, does not hold when any part
does not, and is inconclusive otherwise (also when its agents are missing).
Nothing is re-run: the report reads ``OUT/<agent>/run_<i>.npz`` only, and the
bootstrap uses a fixed seed, so the report is a pure function of the files.

Statistics per agent (``R`` runs of ``T`` steps; a run's numbers first, then
mean and 95% t-interval over runs):
- ``total``: reward accumulated over the run;
- ``early_per_step``: mean reward per step over the first 10% of steps
  (learning speed "at first");
- ``last10_per_step``: mean reward per step over the last 10% of steps (the
  level reached);
- ``t50_steps``: steps until the run-averaged reward per step (blocks of T/150
  steps, moving average of 5 blocks) first reaches half its own final level
  (``last10_per_step``); interval by bootstrap over runs.

Claim 6 (moving rewards, docs/moving-rewards.md) reads a moving-rewards sweep
(``horde run moving-rewards``): its agents appear as ``<agent> (<priorities>)`` and
``<agent> (<priorities>, control)``, and recovery after the swap is measured by
experiments.jobs.moving_rewards.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from experiments import store
from experiments.analysis.ceiling import DEFINITION as CEILING_DEFINITION
from experiments.analysis.ceiling import ORACLE, format_pct, pct_of_oracle
from experiments.analysis.stats import bootstrap_ci, diff_ci, mean_ci, sum_diff_ci

EARLY_FRACTION = 0.1
LATE_FRACTION = 0.1
T50_BLOCKS = 150
T50_SMOOTH = 5
CLAIM3_MARGIN = 1.5  # "about as fast": the t50 ratio within [1/1.5, 1.5]
CLAIM5_TARGET = 3.5
CLAIM5_TOLERANCE = 0.25  # "about 3.5": within ±25%, i.e. [2.625, 4.375]
CLAIM1_NEAR_ZERO = 0.1  # Brownian "around 0": |total| <= 10% of the weakest neoRL agent's total
SINGLE = ("N10", "N30", "N50", "N70", "N90")
MULTI = "N3+N7+N23"
LAYERS = ("N3", "N7", "N23")

HOLDS, NOT_HOLDS, INCONCLUSIVE = "holds", "does not hold", "inconclusive"
NOT_ESTIMABLE = "–"
"""How the markdown shows a number the runs cannot give (NaN; null in JSON)."""


# --------------------------------------------------------------------------- data
@dataclass
class AgentData:
    """All runs of one agent: ``reward`` int8[R, T], plus where they came from."""

    name: str
    reward: np.ndarray
    source: str
    swap_rewards_at: int | None = None
    """The step the rewards swapped at in these runs (moving rewards), None: never."""
    left_out: tuple = ()
    """Run files of this agent not in ``reward``: ``(path, length)`` of each whose length is not the
    manifest's steps (experiments.store.load_agent, which names each on standard error)."""

    @property
    def runs(self) -> int:
        return int(self.reward.shape[0])

    @property
    def steps(self) -> int:
        return int(self.reward.shape[1])

    def totals(self) -> np.ndarray:
        return self.reward.sum(axis=1, dtype=np.int64).astype(np.float64)

    def window_per_step(self, start: float, stop: float) -> np.ndarray:
        """Per run: mean reward per step over steps [start*T, stop*T)."""
        a, b = int(round(start * self.steps)), max(int(round(stop * self.steps)), int(round(start * self.steps)) + 1)
        if a >= self.steps:  # runs too short for this window (--steps 1): not estimable, no numpy warning
            return np.full(self.runs, np.nan)
        return self.reward[:, a:b].mean(axis=1, dtype=np.float64)

    def early(self) -> np.ndarray:
        return self.window_per_step(0.0, EARLY_FRACTION)

    def last10(self) -> np.ndarray:
        return self.window_per_step(1.0 - LATE_FRACTION, 1.0)

    def blocks(self, n: int = T50_BLOCKS) -> np.ndarray:
        """float64[R, n]: mean reward per step in n equal blocks (the tail of T % n steps dropped)."""
        n = min(n, self.steps)
        b = self.steps // n
        return self.reward[:, : n * b].reshape(self.runs, n, b).mean(axis=2, dtype=np.float64)


def find_results(paths: Iterable[str | Path]) -> tuple[list[Path], dict[str, str]]:
    """Results directories under ``paths``, at any depth, and the directories skipped, with why.

    A path holding ``manifest.json`` is one results directory (not searched further:
    its folders are agents and figures); any other directory is searched down to
    every depth.  Skipped, and named with the reason: a sweep's folder found below a
    path (sweep.json; its points share agent names; a sweep named itself yields its
    points) and a folder of run files without a manifest.
    Hidden folders are not searched.
    """
    from experiments.jobs.moving_rewards import is_moving_sweep

    dirs: list[Path] = []
    skipped: dict[str, str] = {}
    paths = list(paths)
    moving = False
    for p in map(Path, paths):
        if not p.is_dir():
            raise ValueError(f"{p}: no such results directory")
        for root, subdirs, _ in os.walk(p):
            d = Path(root)
            subdirs.sort()
            if is_moving_sweep(d):  # read by load_results as claim 6's agents
                moving = True
                subdirs.clear()
            elif (d / store.MANIFEST).is_file():
                dirs.append(d)
                subdirs.clear()
            elif d != p and (d / "sweep.json").is_file():
                skipped[str(d)] = "a sweep (sweep.json): use `horde sweep-report`, or name one point"
                subdirs.clear()
            else:
                subdirs[:] = [s for s in subdirs if not s.startswith(".")]
                if d != p and store.list_runs(d.parent, d.name):
                    skipped[str(d.parent)] = f"run files but no {store.MANIFEST}"
    if not dirs and not moving:
        raise ValueError(f"no results directory (with {store.MANIFEST}) under {', '.join(map(str, paths))}")
    return dirs, skipped


def experiment_dirs(paths: Iterable[str | Path]) -> list[Path]:
    """Results directories under ``paths``, at any depth (see :func:`find_results`)."""
    return find_results(paths)[0]


def load_results(paths: Iterable[str | Path]) -> dict[str, AgentData]:
    """Every agent's runs from the results directories under ``paths``.

    Refuses (ValueError) to choose when two directories hold the same agent,
    naming both with their runs and steps: the report would silently mix
    experiments otherwise.  Name the directories to report instead.
    """
    from experiments.jobs.moving_rewards import find_moving, load_moving, is_moving_sweep

    paths = list(paths)
    for p in map(Path, paths):
        # A sweep's points share agent names: merging them would report the first point as "the" result.
        if (p / "sweep.json").is_file() and not (p / store.MANIFEST).is_file() and not is_moving_sweep(p):
            raise ValueError(f"{p} is a sweep (sweep.json), one experiment per grid point: use "
                             f"`horde sweep-report {p}`, or `horde report {p}/<point>` for one point")
    data: dict[str, AgentData] = {}
    clashes: dict[str, list[AgentData]] = {}
    unique = {d.resolve(): d for d in reversed(experiment_dirs(paths))}  # the first spelling kept
    for d in reversed(list(unique.values())):
        for agent in store.list_agents(d):
            loaded = store.load_agent(d, agent)
            a = AgentData(agent, loaded["reward"], str(d), left_out=tuple(loaded["left_out"]))
            if agent in data:
                clashes.setdefault(agent, [data[agent]]).append(a)
            else:
                data[agent] = a
    for d in find_moving(paths):  # moving-rewards sweeps: agents labelled by priorities, control
        for label, reward, source, swap in load_moving(d):
            a = AgentData(label, reward, source, swap)
            if label in data:
                clashes.setdefault(label, [data[label]]).append(a)
            else:
                data[label] = a
    if clashes:
        which = "; ".join(f"{name} in " + " and ".join(f"{a.source} ({a.runs} runs x {a.steps:,} steps)"
                                                        for a in found)
                          for name, found in clashes.items())
        raise ValueError(f"the same agent is in more than one results directory, so the report "
                         f"would mix experiments: {which}. Name the directories to report, each "
                         f"agent in one of them")
    return data


# --------------------------------------------------------------------------- statistics
def t50_of(blocks: np.ndarray, steps_per_block: float) -> float:
    """Steps until the mean curve of ``blocks`` (moving average) first reaches half its final level."""
    curve = blocks.mean(axis=0)
    k = min(T50_SMOOTH, curve.size)
    smooth = np.convolve(curve, np.ones(k) / k, mode="valid")  # smooth[j] ends at block j + k - 1
    final = curve[-max(1, int(round(LATE_FRACTION * curve.size))):].mean()
    if not final > 0:
        return math.nan
    hit = np.nonzero(smooth >= 0.5 * final)[0]
    return float((hit[0] + k) * steps_per_block) if hit.size else math.nan


def agent_stats(a: AgentData) -> dict[str, Any]:
    tot, early, last = mean_ci(a.totals()), mean_ci(a.early()), mean_ci(a.last10())
    blocks = a.blocks()
    spb = a.steps / blocks.shape[1]
    t50 = bootstrap_ci(lambda b: t50_of(b, spb), blocks)
    return {"runs": a.runs, "steps": a.steps, "source": a.source,
            "total_mean": tot[0], "total_ci95": [tot[1], tot[2]],
            "early_per_step": early[0], "early_ci95": [early[1], early[2]],
            "last10_per_step": last[0], "last10_ci95": [last[1], last[2]],
            "t50_steps": t50[0], "t50_ci95": [t50[1], t50[2]]}


def greater(label_a: str, a: np.ndarray, label_b: str, b: np.ndarray, what: str) -> dict[str, Any]:
    """The comparison "mean(a) > mean(b)" (Welch 95% interval of the difference) with its verdict."""
    d, lo, hi = diff_ci(a, b)
    return {"test": f"{what}: {label_a} > {label_b}", "estimate": d, "ci95": [lo, hi],
            "verdict": _interval_verdict(lo, hi, 0.0)}


def _interval_verdict(lo: float, hi: float, threshold: float) -> str:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return INCONCLUSIVE
    return HOLDS if lo > threshold else NOT_HOLDS if hi < threshold else INCONCLUSIVE


def _within_verdict(lo: float, hi: float, low: float, high: float) -> str:
    """Interval inside [low, high]: holds; disjoint from it: does not hold; else inconclusive."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return INCONCLUSIVE
    if low <= lo and hi <= high:
        return HOLDS
    if hi < low or lo > high:
        return NOT_HOLDS
    return INCONCLUSIVE


def combine(verdicts: Iterable[str]) -> str:
    vs = list(verdicts)
    if not vs:
        return INCONCLUSIVE
    if any(v == NOT_HOLDS for v in vs):
        return NOT_HOLDS
    return HOLDS if all(v == HOLDS for v in vs) else INCONCLUSIVE


def _claim(number: int, statement: str, criterion: str, tests: list[dict[str, Any]],
           verdict: str | None = None, missing: list[str] | None = None) -> dict[str, Any]:
    if missing:
        return {"claim": number, "statement": statement, "criterion": criterion, "tests": [],
                "verdict": f"{INCONCLUSIVE} (agents missing: {', '.join(missing)})"}
    return {"claim": number, "statement": statement, "criterion": criterion, "tests": tests,
            "verdict": verdict if verdict is not None else combine(t["verdict"] for t in tests)}


def _same_steps(data: dict[str, AgentData], names: Iterable[str]) -> bool:
    return len({data[n].steps for n in names}) == 1


def _steps_differ(number, statement, criterion, data, names):
    steps = ", ".join(f"{n}: {data[n].steps}" for n in names)
    return {"claim": number, "statement": statement, "criterion": criterion, "tests": [],
            "verdict": f"{INCONCLUSIVE} (runs of different lengths: {steps})"}


# --------------------------------------------------------------------------- claims
def claim1(data: dict[str, AgentData]) -> dict[str, Any]:
    statement = "Every neoRL agent accumulates far more reward than Brownian motion, which fluctuates around 0."
    others = ([n for n in data if n != "brownian" and n in SINGLE]
              or [n for n in data if n not in ("brownian", ORACLE)])  # the oracle learns nothing
    criterion = (f"for every neoRL agent X of experiment 1 (else every one present): total(X) > total(brownian) "
                 f"(Welch 95% CI of the difference above 0); and Brownian 'around 0': the 95% CI of its mean "
                 f"total lies within ±{CLAIM1_NEAR_ZERO:.0%} of the weakest neoRL agent's mean total")
    missing = [n for n in ["brownian"] if n not in data] + ([] if others else ["a neoRL agent"])
    if missing:
        return _claim(1, statement, criterion, [], missing=missing)
    if not _same_steps(data, ["brownian"] + others):
        return _steps_differ(1, statement, criterion, data, ["brownian"] + others)
    b = data["brownian"].totals()
    tests = [greater(x, data[x].totals(), "brownian", b, "total reward") for x in others]
    weakest = min(float(data[x].totals().mean()) for x in others)
    m, lo, hi = mean_ci(b)
    bound = CLAIM1_NEAR_ZERO * weakest
    far = max(abs(lo), abs(hi)) if math.isfinite(lo) else math.nan
    near = 0.0 if (math.isfinite(lo) and lo <= 0 <= hi) else min(abs(lo), abs(hi)) if math.isfinite(lo) else math.nan
    if not math.isfinite(far) or bound <= 0:
        v = INCONCLUSIVE
    else:
        v = HOLDS if far <= bound else NOT_HOLDS if near > bound else INCONCLUSIVE
    near_zero = f"|total(brownian)| <= {CLAIM1_NEAR_ZERO:.0%} of the weakest neoRL total"
    # "key": the test's name without this run's bound, the same wherever the claim is checked
    tests.append({"test": f"{near_zero} ({bound:.1f})", "key": near_zero,
                  "estimate": m, "ci95": [lo, hi], "verdict": v})
    return _claim(1, statement, criterion, tests)


def _single_present(data):
    return sorted((n for n in SINGLE if n in data), key=lambda n: int(n[1:]))


def claim2(data: dict[str, AgentData]) -> dict[str, Any]:
    statement = ("Lower resolutions learn faster at first but saturate lower; within 150,000 steps N50 scores "
                 "highest of N10 to N90.")
    criterion = ("(a) for each pair of consecutive resolutions present, early reward per step (first 10% of "
                 "steps) of the lower > the higher; (b) final level (last 10% of steps) of the lowest "
                 "resolution < that of the resolution with the highest final level; (c) total(N50) > total(X) "
                 "for every other X of N10..N90; all by Welch 95% CIs of the differences")
    present = _single_present(data)
    missing = [n for n in SINGLE if n not in data]
    if "N50" not in data or len(present) < 3:
        return _claim(2, statement, criterion, [], missing=missing)
    if not _same_steps(data, present):
        return _steps_differ(2, statement, criterion, data, present)
    tests = [greater(lo_, data[lo_].early(), hi_, data[hi_].early(), "early reward per step")
             for lo_, hi_ in zip(present, present[1:])]
    best = max(present[1:], key=lambda n: float(data[n].last10().mean()))
    tests.append(greater(best, data[best].last10(), present[0], data[present[0]].last10(),
                         "final reward per step (last 10%)"))
    tests += [greater("N50", data["N50"].totals(), x, data[x].totals(), "total reward")
              for x in present if x != "N50"]
    c = _claim(2, statement, criterion, tests)
    if missing:
        c["verdict"] += f" (partial: {', '.join(missing)} missing)"
    return c


def claim3(data: dict[str, AgentData]) -> dict[str, Any]:
    statement = "N70 (4,900 cells) learns about as fast as N10 (100 cells)."
    lo_m, hi_m = 1 / CLAIM3_MARGIN, CLAIM3_MARGIN
    criterion = (f"speed = t50, the steps until the run-averaged reward per step first reaches half of the "
                 f"agent's own final level (last 10% of steps); holds if the bootstrap 95% CI of "
                 f"t50(N70) / t50(N10) lies within [{lo_m:.2f}, {hi_m:.2f}], does not hold if it lies outside")
    missing = [n for n in ("N10", "N70") if n not in data]
    if missing:
        return _claim(3, statement, criterion, [], missing=missing)
    a, b = data["N70"], data["N10"]
    if a.steps != b.steps:
        return _steps_differ(3, statement, criterion, data, ["N70", "N10"])
    ba, bb = a.blocks(), b.blocks()
    spb = a.steps / ba.shape[1]

    def ratio(x, y):
        ty = t50_of(y, spb)
        return t50_of(x, spb) / ty if ty and math.isfinite(ty) else math.nan

    r, lo, hi = bootstrap_ci(ratio, ba, bb)
    tests = [{"test": "t50(N70) / t50(N10)", "estimate": r, "ci95": [lo, hi],
              "verdict": _within_verdict(lo, hi, lo_m, hi_m)}]
    return _claim(3, statement, criterion, tests)


def claim4(data: dict[str, AgentData]) -> dict[str, Any]:
    statement = ("The multi-resolution agent learns faster and to a higher level than any single layer, and "
                 "better than the algebraic sum of N3 + N7 + N23.")
    criterion = ("for X in N3, N7, N23: early reward per step (first 10%) of N3+N7+N23 > X and final level "
                 "(last 10%) of N3+N7+N23 > X; and total(N3+N7+N23) > total(N3) + total(N7) + total(N23); "
                 "Welch(-Satterthwaite) 95% CIs of the differences")
    names = [MULTI, *LAYERS]
    missing = [n for n in names if n not in data]
    if missing:
        return _claim(4, statement, criterion, [], missing=missing)
    if not _same_steps(data, names):
        return _steps_differ(4, statement, criterion, data, names)
    m = data[MULTI]
    tests = [greater(MULTI, m.early(), x, data[x].early(), "early reward per step") for x in LAYERS]
    tests += [greater(MULTI, m.last10(), x, data[x].last10(), "final reward per step (last 10%)") for x in LAYERS]
    d, lo, hi = sum_diff_ci(m.totals(), [data[x].totals() for x in LAYERS])
    tests.append({"test": "total reward: N3+N7+N23 > N3 + N7 + N23 (algebraic sum)", "estimate": d,
                  "ci95": [lo, hi], "verdict": _interval_verdict(lo, hi, 0.0)})
    return _claim(4, statement, criterion, tests)


def claim5(data: dict[str, AgentData]) -> dict[str, Any]:
    statement = "Multi-resolution gives about 3.5 times the reward of N7 without longer training."
    lo_t, hi_t = CLAIM5_TARGET * (1 - CLAIM5_TOLERANCE), CLAIM5_TARGET * (1 + CLAIM5_TOLERANCE)
    criterion = (f"ratio of mean totals over runs of the same length, total(N3+N7+N23) / total(N7), bootstrap "
                 f"95% CI; holds if within [{lo_t:.3g}, {hi_t:.3g}] (3.5 ± {CLAIM5_TOLERANCE:.0%}), does not "
                 f"hold if disjoint from it")
    missing = [n for n in (MULTI, "N7") if n not in data]
    if missing:
        return _claim(5, statement, criterion, [], missing=missing)
    if not _same_steps(data, [MULTI, "N7"]):
        return _steps_differ(5, statement, criterion, data, [MULTI, "N7"])
    from experiments.analysis.stats import ratio_of_means

    r, lo, hi = bootstrap_ci(ratio_of_means, data[MULTI].totals(), data["N7"].totals())
    rl, llo, lhi = bootstrap_ci(ratio_of_means, data[MULTI].last10(), data["N7"].last10())
    tests = [{"test": "total(N3+N7+N23) / total(N7)", "estimate": r, "ci95": [lo, hi],
              "verdict": _within_verdict(lo, hi, lo_t, hi_t)},
             {"test": "(for information) final level ratio, last 10% of steps", "estimate": rl,
              "ci95": [llo, lhi], "verdict": "n/a"}]
    return _claim(5, statement, criterion, tests, verdict=tests[0]["verdict"])


CLAIM6_FACTOR = 10  # "no retraining": recovery within 1/10 of the time of what cannot re-prioritise
RECOVERY_GOAL = 2_000  # the goal for learned priorities (docs/moving-rewards.md)
RECOVERY_DRAWS = 1000


def _faster_verdict(learned, other) -> str:
    """Recovery ``learned`` <= 1/CLAIM6_FACTOR of ``other`` (each (estimate, lo, hi)); holds
    too when ``other`` never recovers and ``learned`` does (a finite upper bound)."""
    _, llo, lhi = learned
    os_, olo, ohi = other
    if os_ == math.inf:
        return HOLDS if math.isfinite(lhi) else INCONCLUSIVE
    return HOLDS if lhi <= olo / CLAIM6_FACTOR else NOT_HOLDS if llo > ohi / CLAIM6_FACTOR \
        else INCONCLUSIVE


def recovery_stats(data: dict[str, AgentData], agent: str, priorities: str) -> dict[str, Any] | None:
    """Recovery (paired bootstrap CI) and reward per step after the swap of one agent and mode."""
    from experiments.jobs.moving_rewards import RECOVERY_WINDOW, agent_label, recovery_ci

    sw, ctl = data.get(agent_label(agent, priorities, False)), data.get(agent_label(agent, priorities, True))
    if sw is None or ctl is None or sw.swap_rewards_at is None or sw.reward.shape != ctl.reward.shape:
        return None
    s = sw.swap_rewards_at
    rec = recovery_ci(sw.reward, ctl.reward, s, draws=RECOVERY_DRAWS)
    first = min(s + RECOVERY_WINDOW, sw.steps)
    return {"recovery": rec, "swap": s,
            "after": mean_ci(sw.reward[:, s:].mean(axis=1, dtype=np.float64)),
            "after_control": mean_ci(ctl.reward[:, s:].mean(axis=1, dtype=np.float64)),
            "first_window": mean_ci(sw.reward[:, s:first].mean(axis=1, dtype=np.float64)),
            "first_window_control": mean_ci(ctl.reward[:, s:first].mean(axis=1, dtype=np.float64)),
            "first_window_loss": mean_ci((ctl.reward[:, s:first].mean(axis=1, dtype=np.float64)
                                          - sw.reward[:, s:first].mean(axis=1, dtype=np.float64)))}


def _at_most_verdict(lo: float, hi: float, bound: float) -> str:
    """Recovery <= bound: holds if the CI lies at or below it, does not hold if above it."""
    if not (math.isfinite(lo) or lo == math.inf) or math.isnan(hi):
        return INCONCLUSIVE
    return HOLDS if hi <= bound else NOT_HOLDS if lo > bound else INCONCLUSIVE


def _recovery_info(data: dict[str, AgentData], agent: str, priorities: str,
                   r: dict[str, Any] | None) -> list[dict[str, Any]]:
    """The information rows of one agent and mode: recovery, reward per step after the swap."""
    from experiments.jobs.moving_rewards import RECOVERY_WINDOW, agent_label

    if r is None:
        return []
    rows = [{"test": f"(for information) {agent} ({priorities}): recovery (steps)", "estimate": r["recovery"][0],
             "ci95": list(r["recovery"][1:]), "verdict": "n/a"}]
    first = min(RECOVERY_WINDOW, data[agent_label(agent, priorities, False)].steps - r["swap"])
    for key, what in (("first_window", f"first {first:,} steps after the swap"),
                      ("after", "all steps after the swap")):
        rows.append({"test": f"(for information) {agent} ({priorities}): reward per step, {what} (control: "
                             f"{r[key + '_control'][0]:.3g})",
                     "estimate": r[key][0], "ci95": list(r[key][1:]), "verdict": "n/a"})
    return rows


def claim6(data: dict[str, AgentData]) -> dict[str, Any]:
    from experiments.jobs.moving_rewards import RECOVERY_FRACTION, RECOVERY_WINDOW, agent_label, pairs

    statement = "Changing priorities during an agent's lifetime does not require retraining."
    criterion = (f"rewards swapped mid-run (moving-rewards); recovery = first t >= 0 at which the run-averaged "
                 f"reward over [swap + t, swap + t + {RECOVERY_WINDOW:,}) reaches {RECOVERY_FRACTION:.0%} of "
                 f"the control's (same seeds, no swap), 'never' if no window fits, paired bootstrap 95% CI; "
                 f"for every map set: (a) told the new priorities (oracle), the unretrained learners recover "
                 f"within {RECOVERY_GOAL:,} steps; (b) learned priorities recover in <= 1/{CLAIM6_FACTOR} of "
                 f"the time the same agent with static priorities needs (or that one never recovers); "
                 f"(c) against a learner of the reward alone, which cannot separate prediction from "
                 f"reward (the monolithic learner mono-N<k>; dqn, ppo when run): learned priorities "
                 f"recover in <= 1/{CLAIM6_FACTOR} of its time (or it never recovers and they do); "
                 f"inconclusive if it loses nothing measurable at the swap (the 95% CI of its loss over "
                 f"the first window, control minus swapped, reaches 0): then it had nothing to retrain")
    from experiments.config import agent_kind
    from experiments.jobs.moving_rewards import REWARD_LEARNERS

    found = pairs(data)
    agents = list(dict.fromkeys(a for a, _, _ in found if agent_kind(a) == "neorl"))
    if not agents:
        return _claim(6, statement, criterion, [], missing=["the moving-rewards sweep, `horde run moving-rewards`"])
    tests, info, learned = [], [], {}
    table: dict[str, dict[str, Any]] = {}  # agent -> priorities -> recovery (estimate, lo, hi), for screens
    for a in agents:
        st = {p: recovery_stats(data, a, p) for p in ("static", "oracle", "learned")}
        table[a] = {p: list(r["recovery"]) for p, r in st.items() if r is not None}
        o, lr, sc = st["oracle"], st["learned"], st["static"]
        learned[a] = lr
        if o is not None:
            _, lo, hi = o["recovery"]
            tests.append({"test": f"recovery of {a} (oracle) <= {RECOVERY_GOAL:,} steps",
                          "key": f"recovery (oracle) <= {RECOVERY_GOAL}", "estimate": o["recovery"][0],
                          "ci95": [lo, hi], "verdict": _at_most_verdict(lo, hi, RECOVERY_GOAL)})
        if lr is not None and sc is not None:
            ls, llo, lhi = lr["recovery"]
            ss = sc["recovery"][0]
            v = _faster_verdict(lr["recovery"], sc["recovery"])
            tests.append({"test": f"recovery of {a} (learned) <= 1/{CLAIM6_FACTOR} of {a} (static) "
                                  f"({'never' if ss == math.inf else f'{ss:,.0f}'})",
                          "key": f"recovery (learned) <= 1/{CLAIM6_FACTOR} recovery (static)",
                          "estimate": ls, "ci95": [llo, lhi], "verdict": v})
        for p, r in st.items():
            info += _recovery_info(data, a, p, r)
        if lr is not None:
            _, llo, lhi = lr["recovery"]
            info.append({"test": f"(goal, not the claim) {a} (learned) recovers within {RECOVERY_GOAL:,} steps: "
                                 f"{_at_most_verdict(llo, lhi, RECOVERY_GOAL)}",
                         "estimate": lr["recovery"][0], "ci95": [llo, lhi], "verdict": "n/a"})
    baselines = list(dict.fromkeys(x for x, _, _ in found if agent_kind(x) in REWARD_LEARNERS))
    for b in baselines:
        pb = next(p for x, p, _ in found if x == b)
        rb = recovery_stats(data, b, pb)
        if rb is not None:
            table[b] = {pb: list(rb["recovery"])}
        info += _recovery_info(data, b, pb, rb)
        for a in agents:
            lr = learned[a]
            if rb is None or lr is None:
                continue
            ls, llo, lhi = lr["recovery"]
            bs = rb["recovery"][0]
            v = _faster_verdict(lr["recovery"], rb["recovery"])
            # A baseline that loses nothing measurable at the swap had nothing to retrain: its
            # recovery is noise around its control, and the comparison says nothing.
            unharmed = not rb["first_window_loss"][1] > 0
            if unharmed:
                v = INCONCLUSIVE
            note = (f"; {b} loses nothing measurable at the swap (reward per step over the first window: "
                    f"{rb['first_window'][0]:.3g} vs control {rb['first_window_control'][0]:.3g}), "
                    f"so it had nothing to retrain" if unharmed else "")
            tests.append({"test": f"recovery of {a} (learned) <= 1/{CLAIM6_FACTOR} of {b} "
                                  f"({'never' if bs == math.inf else f'{bs:,.0f}'}{note})",
                          "key": f"recovery (learned) <= 1/{CLAIM6_FACTOR} recovery ({b})",
                          "estimate": ls, "ci95": [llo, lhi], "verdict": v})
    if not baselines:
        info.append({"test": f"recovery (learned) <= 1/{CLAIM6_FACTOR} of the monolithic learner's: pending "
                             f"(no {'/'.join(REWARD_LEARNERS)} runs in the experiment: add mono-N7 to "
                             f"--agents)",
                     "estimate": math.nan, "ci95": [math.nan, math.nan], "verdict": "n/a"})
    verdict = combine(t["verdict"] for t in tests)
    if not baselines and verdict == HOLDS:
        verdict = f"{HOLDS} (partial: against static priorities; the comparison with mono is pending)"
    return dict(_claim(6, statement, criterion, tests + info, verdict=verdict), recovery=table)


CLAIMS = (claim1, claim2, claim3, claim4, claim5, claim6)
CLAIM_AGENTS = {1: ("brownian", *SINGLE), 2: SINGLE, 3: ("N70", "N10"), 4: (MULTI, *LAYERS), 5: (MULTI, "N7"),
                6: ()}
"""The agents each claim is about (claim 1 falls back to every neoRL agent present)."""
PAPER_RUNS, PAPER_STEPS = 100, 150_000
"""The size of the paper's experiments: its claims are about 100 runs of 150,000 steps."""


def run_size(claim: dict[str, Any], data: dict[str, AgentData]) -> dict[str, Any]:
    """The runs behind a claim's verdict: ``{"runs_steps": {agent: [R, T]}, "size": str, "size_matches_paper": bool}``.

    A verdict from fewer than 100 runs or from runs of another length than 150,000
    steps is not the paper's claim checked at the paper's size: ``size`` says so.
    """
    names = [n for n in CLAIM_AGENTS[claim["claim"]] if n in data]
    if claim["claim"] == 6:  # the moving-rewards experiment's agents
        from experiments.jobs.moving_rewards import parse_label

        names = [n for n in data if parse_label(n)]
    if claim["claim"] == 1 and not any(n in SINGLE for n in names):
        names += [n for n in data if n not in names and n != ORACLE]
    sizes = {n: [data[n].runs, data[n].steps] for n in names}
    if not sizes:
        return {"runs_steps": {}, "size": "no runs", "size_matches_paper": False}
    kinds = sorted({tuple(v) for v in sizes.values()})
    text = (f"{kinds[0][0]} runs x {kinds[0][1]:,} steps" if len(kinds) == 1 else
            "; ".join(f"{n} {r} x {t:,}" for n, (r, t) in sizes.items()) + " (runs x steps)")
    ok = all(r >= PAPER_RUNS and t == PAPER_STEPS for r, t in kinds)
    if not ok:
        text += f"; the paper's claims are about {PAPER_RUNS} runs x {PAPER_STEPS:,} steps"
    return {"runs_steps": sizes, "size": text, "size_matches_paper": ok}


def build_report(paths: Iterable[str | Path]) -> dict[str, Any]:
    """``{"agents": {NAME: stats}, "claims": [...], "sources": {...}, "definitions": {...}}``.

    ``sources``: ``read``, the results directories found (at any depth under
    ``paths``), and ``skipped``, the directories left out with the reason.
    Each claim carries the size of the runs behind it (:func:`run_size`). With the
    oracle's runs among the directories, every agent's stats also hold
    ``pct_of_oracle`` and its 95% CI (:func:`add_pct_of_oracle`).
    """
    from experiments.jobs.moving_rewards import find_moving

    paths = list(paths)
    dirs, skipped = find_results(paths)
    data = load_results(paths)
    agents = {n: agent_stats(a) for n, a in data.items()}
    ceiling = add_pct_of_oracle(agents, data)
    report = {"agents": agents,
            "claims": [dict(c, **run_size(c, data)) for c in (claim(data) for claim in CLAIMS)],
            "sources": {"read": [str(d) for d in dirs] + [f"{d} (moving-rewards sweep)"
                                                           for d in find_moving(paths)],
                        "skipped": skipped,
                        "left_out": {str(p): f"{n:,} rewards, not the manifest's {a.steps:,} steps"
                                     for a in data.values() for p, n in a.left_out}},
            "definitions": {
                "total": "reward accumulated over a run; mean and 95% t-interval over runs",
                "early_per_step": f"mean reward per step over the first {EARLY_FRACTION:.0%} of steps",
                "last10_per_step": f"mean reward per step over the last {LATE_FRACTION:.0%} of steps",
                "t50_steps": (f"steps until the run-averaged reward per step (blocks of T/{T50_BLOCKS}, "
                              f"moving average of {T50_SMOOTH}) reaches half its final level; bootstrap CI"),
                "verdicts": "A > B holds if the 95% CI of A - B is above 0, does not hold if below, else "
                            "inconclusive; a claim holds if all its tests hold",
                "not estimable": f"{NOT_ESTIMABLE} (null in JSON): the runs cannot give the number (a CI "
                                 f"from one run, a window longer than the run, a t50 whose final level "
                                 f"is not above 0)"}}
    if ceiling:
        report["definitions"]["pct_of_oracle"] = CEILING_DEFINITION
    return report


def add_pct_of_oracle(agents: dict[str, dict[str, Any]], data: dict[str, AgentData]) -> bool:
    """With the oracle's runs among the data: each agent's ``pct_of_oracle`` and its CI
    (experiments.analysis.ceiling), for the agents whose runs are as long as the oracle's
    (None otherwise); returns whether the oracle is there."""
    oracle = data.get(ORACLE)
    if oracle is None:
        return False
    for name, a in data.items():
        if a.steps != oracle.steps:
            agents[name]["pct_of_oracle"], agents[name]["pct_of_oracle_ci95"] = None, [None, None]
            continue
        est, lo, hi = pct_of_oracle(a.totals(), oracle.totals())
        agents[name]["pct_of_oracle"], agents[name]["pct_of_oracle_ci95"] = est, [lo, hi]
    return True


# --------------------------------------------------------------------------- output
def _clean(x: Any) -> Any:
    """nan/inf -> None, numpy scalars -> Python, recursively (strict JSON)."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def to_json(report: dict[str, Any]) -> str:
    return json.dumps(_clean(report), indent=2, allow_nan=False)


def _num(x: float, digits: int = 1) -> str:
    """``digits`` decimals; per-step quantities (digits >= 4) get 3 significant digits instead."""
    if x == math.inf:
        return "never"  # a recovery that no window reaches
    if x is None or not math.isfinite(x):
        return NOT_ESTIMABLE
    return f"{x:.3g}" if digits >= 4 else f"{x:.{digits}f}"


def _ci(ci, digits=1) -> str:
    return f"[{_num(ci[0], digits)}, {_num(ci[1], digits)}]"


def to_markdown(report: dict[str, Any]) -> str:
    lines = ["# neoRL reproduction: the paper's claims against measured results", ""]
    ceiling = any("pct_of_oracle" in s for s in report["agents"].values())
    lines += ["| agent | runs | steps | total reward (mean) | 95% CI | early reward/step | final reward/step "
              "(last 10%) | 95% CI | t50 (steps) |" + (" % of oracle [95% CI] |" if ceiling else ""),
              "|---|---:|---:|---:|---|---:|---:|---|---:|" + ("---:|" if ceiling else "")]
    for name, s in report["agents"].items():
        pct = ""
        if ceiling:
            ci = s.get("pct_of_oracle_ci95") or [None, None]
            est = s.get("pct_of_oracle")
            pct = " " + (f"{NOT_ESTIMABLE} (other run length)" if est is None else format_pct(
                (est, math.nan if ci[0] is None else ci[0], math.nan if ci[1] is None else ci[1]),
                NOT_ESTIMABLE)) + " |"
        lines.append(f"| {name} | {s['runs']} | {s['steps']} | {_num(s['total_mean'])} | {_ci(s['total_ci95'])} | "
                     f"{_num(s['early_per_step'], 4)} | {_num(s['last10_per_step'], 4)} | "
                     f"{_ci(s['last10_ci95'], 4)} | {_num(s['t50_steps'], 0)} |" + pct)
    lines += ["", "Definitions: " + "; ".join(f"**{k}**: {v}" for k, v in report["definitions"].items()), ""]
    sources = report.get("sources")
    if sources:
        lines += ["Results read from: " + ", ".join(f"`{d}`" for d in sources["read"]) + "."]
        if sources["skipped"]:
            lines += ["Skipped: " + "; ".join(f"`{d}` ({why})" for d, why in sources["skipped"].items()) + "."]
        if sources.get("left_out"):
            lines += [f"Left out: {len(sources['left_out'])} incomplete run"
                      f"{'s' if len(sources['left_out']) != 1 else ''} (the same `horde run` command runs "
                      f"them again): " + "; ".join(f"`{p}` ({why})" for p, why in sources["left_out"].items())
                      + "."]
        lines += [""]
    for c in report["claims"]:
        size = f" ({c['size']})" if "size" in c else ""
        lines += [f"## Claim {c['claim']}: **{c['verdict']}**{size}", "", f"> {c['statement']}", "",
                  f"Criterion: {c['criterion']}.", ""]
        if c["tests"]:
            lines += ["| test | estimate | 95% CI | verdict |", "|---|---:|---|---|"]
            for t in c["tests"]:
                digits = (0 if "recover" in t["test"] else 4 if "per step" in t["test"] else
                          2 if "/" in t["test"] else 1)
                lines.append(f"| {t['test']} | {_num(t['estimate'], digits)} | {_ci(t['ci95'], digits)} | "
                             f"{t['verdict']} |")
            lines.append("")
    return "\n".join(lines)


def emit(text: str, output: str | Path | None) -> None:
    """Write a report to the file ``output``, or to standard output."""
    if output:
        store.check_out_file(output).write_text(text + "\n")
    else:
        sys.stdout.write(text + "\n")


def cmd_report(args: argparse.Namespace) -> int:
    if args.output:
        store.check_out_file(args.output)  # before the work, not after it
    report = build_report(args.out)
    for d, why in report["sources"]["skipped"].items():
        print(f"horde report: skipped {d}: {why}", file=sys.stderr)
    emit(to_json(report) if args.format == "json" else to_markdown(report), args.output)
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "report", help="check the paper's claims (five from its experiments, 6: moving rewards) against saved results",
        description="Read saved runs (never re-runs anything) and report, for each of the paper's claims "
                    "(1-5: its experiments; 6: moving rewards, from `horde run moving-rewards`), the measured numbers with 95% confidence intervals and a verdict: holds / does "
                    "not hold / inconclusive. Claims whose agents are missing are inconclusive.",
        epilog="OUT may be one results directory (with manifest.json) or a directory holding several "
               "at any depth (e.g. the output of `horde reproduce`); sweeps and run folders without a "
               "manifest are skipped and named (a moving-rewards sweep is read, for claim 6). Two directories holding the same agent are refused: "
               "name the ones to report. Verdict rule: a comparison A > B holds if the 95% "
               "CI of A - B lies above 0, does not hold if it lies below 0, else is inconclusive; a claim "
               "holds if all its tests hold and does not hold if any does not. Each verdict states the "
               "runs x steps behind it, flagged when not the paper's 100 x 150,000. With the oracle's "
               "runs among OUT (e.g. `horde run baselines --agents oracle`), the agents' table gets a "
               "'% of oracle' column: mean total / the oracle's mean total x 100, bootstrap 95% CI.")
    p.add_argument("out", nargs="+", metavar="OUT", help="results directory (or a parent of several)")
    p.add_argument("--format", choices=("markdown", "json"), default="markdown",
                   help="output format (default: markdown)")
    p.add_argument("--output", "-o", metavar="FILE", help="write the report to FILE instead of stdout")
    p.set_defaults(func=cmd_report)
