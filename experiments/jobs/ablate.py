"""The ablation: every candidate cause of the gap to the paper, one at a time, then in pairs.

Layout of an ablation directory OUT::

    OUT/ablate.json                       the causes, the shared settings, the pair chosen
    OUT/<cause>/single-res/, multi-res/   one normal results directory per cause and experiment
    OUT/ablate-report.md, .json, .png     the table and figure (`horde ablate-report OUT`)

A cause is a text: ``baseline`` (the paper's setting as implemented), one run
parameter changed (``frame_skip=2``, ``fps=41.667``, ``learn_on=cell_change``,
``reward_win=0``), an agent transform named in :data:`AGENT_TRANSFORMS`
(``velocity``: place x velocity maps in place of place maps), or several joined
by ``+`` (``fps=41.667+learn_on=cell_change``). Each cause is both experiments'
agents with those changes; the paper's five claims are then checked on them by
``experiments.analysis.report``'s own claim functions, per decision (the paper's time
steps) and again at equal game time (each cause's runs cut to the baseline's
game seconds), so that no cause wins by playing longer.

The work is ``horde sweep``'s: each (cause, experiment) is a point handed to
``sweep.plan`` and all runs of all causes go through one ``batch.dispatch``
(one Ray task pool, resumable, run i of agent A seeded by (S, A, i) under
every cause: common random numbers). The pair stage needs the single causes'
results: it picks the two causes that move most claims and runs their
combination (a second dispatch), with :data:`EXTRA_COMBINATIONS`.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
import textwrap
import time
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from experiments import store
from experiments.jobs import batch, sweep
from experiments.config import (GROUPS, PRESETS, ExperimentConfig, RunConfig, diff_configs, parse_set,
                                parse_value, validate)

ABLATE_FILE = "ablate.json"
REPORT_STEM = "ablate-report"
FIGURE_NAME = "ablate.png"
EXPERIMENTS = ("single-res", "multi-res")
BASELINE = "baseline"
DEFAULT_RUNS = 20
# Not the baselines' groups (mono, dqn, ppo): the ablation runs the paper's agents only
# (brownian and place maps), so a baseline's setting would change no run.
CAUSE_KEYS = tuple(f.name for f in fields(RunConfig) if f.name not in ("agent", "steps", *GROUPS))

# The candidate causes (issue 12): (cause, what it tests, in the default list).
CAUSES: tuple[tuple[str, str, bool], ...] = (
    ("frame_skip=2", "PLE's frame_skip: one decision held for 2 frames", True),
    ("frame_skip=3", "one decision held for 3 frames", True),
    ("fps=41.667", "dt = 24 ms, the paper's mean frame time bound (150,000 steps in under an hour)", True),
    ("fps=33.333", "dt = 30 ms", True),
    ("fps=25", "dt = 40 ms", True),
    ("learn_on=cell_change", "learners learn only when the body's cell in their map changed", True),
    ("reward_win=0", "no win bonus", True),
    # Place x velocity maps (docs/modalities.md); N90v3's tables are 9.4 GB, so Ray runs
    # few of them at once (each task declares its tables' memory).
    ("velocity", "place x velocity maps (N<n>v3) in place of place maps (N<n>)", True),
)
DEFAULT_CAUSES = tuple(c for c, _, on in CAUSES if on)
# Combinations run with the pair stage whatever the ranking: the most the paper's own
# statements allow (frame_skip 1, dt <= 24 ms, the +5 bonus) with the unstated learn_on.
EXTRA_COMBINATIONS = ("fps=41.667+learn_on=cell_change",)


AGENT_TRANSFORMS: dict[str, tuple[Callable[[str], str], Callable[[str], str]]] = {
    "velocity": (lambda a: re.sub(r"N(\d+)", r"N\1v3", a), lambda a: re.sub(r"N(\d+)v3", r"N\1", a)),
}
"""Causes that change the agents rather than a run parameter: (agent -> its replacement, and back)."""


# --------------------------------------------------------------------------- causes
@dataclass(frozen=True)
class Cause:
    """One row of the ablation: run parameters replaced and agent transforms applied."""

    overrides: tuple[tuple[str, Any], ...] = ()
    transforms: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        """The canonical text, also the directory name: ``fps=41.667+learn_on=cell_change``."""
        parts = [f"{k}={sweep.format_value(v)}" for k, v in self.overrides] + list(self.transforms)
        return "+".join(parts) or BASELINE

    @property
    def keys(self) -> frozenset[str]:
        return frozenset([k for k, _ in self.overrides] + list(self.transforms))

    def agent(self, name: str) -> str:
        for t in self.transforms:
            name = AGENT_TRANSFORMS[t][0](name)
        return name

    def plain(self, name: str) -> str:
        """The agent a transformed name replaces (its name in the claims)."""
        for t in reversed(self.transforms):
            name = AGENT_TRANSFORMS[t][1](name)
        return name

    def combine(self, other: "Cause") -> "Cause":
        if self.keys & other.keys:
            raise ValueError(f"causes {self.name} and {other.name} change the same parameter: "
                             "they cannot be combined")
        return Cause(self.overrides + other.overrides, self.transforms + other.transforms)


def parse_cause(text: str) -> Cause:
    """``"fps=41.667+learn_on=cell_change"`` -> a Cause; values parsed against the config's types."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"cause {text!r}: expected {BASELINE!r}, KEY=VALUE, a transform "
                         f"({', '.join(AGENT_TRANSFORMS)}) or several joined by '+'")
    if text.strip() == BASELINE:
        return Cause()
    overrides, transforms = [], []
    for part in (p.strip() for p in text.split("+")):
        if part in AGENT_TRANSFORMS:
            if part in transforms:
                raise ValueError(f"cause {text!r}: {part} given twice")
            transforms.append(part)
            continue
        key, sep, value = part.partition("=")
        key = key.strip()
        group = key.split(".", 1)[0]
        if group in GROUPS:
            raise ValueError(f"cause {text!r}: {group} settings are the {group} baseline's, and the ablation "
                             f"runs only the paper's agents (brownian, N10..N90, N3, N7, N23, N3+N7+N23), so "
                             f"it would change no run; tune a baseline with `horde run baselines --set "
                             f"{part}`")
        if not sep or key not in CAUSE_KEYS:
            raise ValueError(f"cause {text!r}: {part!r} is neither KEY=VALUE with KEY one of "
                             f"{', '.join(CAUSE_KEYS)} nor a transform ({', '.join(AGENT_TRANSFORMS)})")
        if any(k == key for k, _ in overrides):
            raise ValueError(f"cause {text!r}: {key} given twice")
        v = parse_value(key, value, ExperimentConfig)
        overrides.append((key, v.lower() if isinstance(v, str) else v))
    return Cause(tuple(overrides), tuple(transforms))


def check_transforms(cause: Cause) -> None:
    """Refuse a transform whose agents this build does not know, saying so in one line."""
    from horde.agents import AgentConfig

    for t in cause.transforms:
        probe = Cause(transforms=(t,)).agent("N7")
        try:
            AgentConfig(name=probe)
        except ValueError as exc:
            raise ValueError(f"cause {cause.name!r} needs agents such as {probe}, which this build does "
                             f"not know ({exc}): leave {t!r} out of --causes until those maps exist") from None


@dataclass(frozen=True)
class Point:
    """One (cause, experiment): a results directory ``OUT/<cause>/<experiment>`` (for ``sweep.plan``)."""

    cause: Cause
    experiment: str
    cfg: ExperimentConfig

    @property
    def name(self) -> str:
        return f"{self.cause.name}/{self.experiment}"


def base_configs(runs: int = DEFAULT_RUNS, steps: int | None = None, seed: int | None = None,
                 set_items: Sequence[str] | None = None,
                 agents: Mapping[str, Sequence[str]] | None = None) -> dict[str, ExperimentConfig]:
    """Each experiment's preset with the ablation's runs, steps, seed and ``--set`` items.

    ``agents``: per experiment, agents instead of the preset's (small ablations, tests).
    """
    extra = parse_set(list(set_items or []))
    for k in ("agents", "name"):
        if k in extra:
            raise ValueError(f"--set {k}=...: the ablation runs both experiments' own agents")
    out = {}
    for e in EXPERIMENTS:
        cfg = replace(PRESETS[e], runs=runs, **{k: v for k, v in (("steps", steps), ("seed", seed))
                                                if v is not None}, **extra)
        if agents is not None:
            cfg = replace(cfg, agents=tuple(agents[e]))
        out[e] = validate(replace(cfg, scale=cfg.scale.lower()))
    return out


def points_of(causes: Sequence[Cause], bases: Mapping[str, ExperimentConfig]) -> list[Point]:
    """Every (cause, experiment), each config validated (errors name the cause)."""
    points = []
    for c in causes:
        check_transforms(c)
        for e, base in bases.items():
            try:
                cfg = validate(replace(base, agents=tuple(c.agent(a) for a in base.agents),
                                       **dict(c.overrides)))
            except ValueError as exc:
                raise ValueError(f"cause {c.name}: {exc}") from None
            points.append(Point(c, e, cfg))
    return points


# --------------------------------------------------------------------------- the Ray job
def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    with store.atomic_path(path, suffix=".json") as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n")


def read_ablation(out: str | Path) -> dict[str, Any]:
    return store.read_json(Path(out) / ABLATE_FILE,
                           f"{out} has no {ABLATE_FILE}: not an ablation directory (made by `horde ablate`)")


def _record(out: Path, causes: Sequence[Cause], bases: Mapping[str, ExperimentConfig],
            pair: str | None = None) -> None:
    """Write OUT/ablate.json: the union of the causes so far, in order."""
    old = read_ablation(out) if (out / ABLATE_FILE).is_file() else {}
    names = list(old.get("causes", []))
    names += [c.name for c in causes if c.name not in names]
    data = {"format_version": 1, "kind": "horde ablate", "causes": names,
            "experiments": {e: b.to_dict() for e, b in bases.items()},
            "pair": pair if pair is not None else old.get("pair"),
            "seeds": "common random numbers: run i of agent A uses run_seed(seed, A, i) under every cause",
            "code_version": store.code_version(),
            "layout": "OUT/<cause>/<experiment>/ is a results directory (manifest.json, <agent>/run_<i>.npz)"}
    _write_json(out / ABLATE_FILE, data)


def _check_dirs(out: Path, points: Sequence[Point]) -> None:
    """Refuse before writing anything if a point's directory holds another configuration."""
    if (out / store.MANIFEST).is_file() or (out / sweep.SWEEP_FILE).is_file():
        raise ValueError(f"{out} is an experiment or sweep directory, not an ablation: use another --out")
    for p in points:
        d = out / p.name
        if (d / store.MANIFEST).is_file():
            diffs = diff_configs(store.read_manifest(d).get("config", {}), p.cfg.to_dict())
            if diffs:
                raise ValueError(f"{d} holds results of a different configuration: {'; '.join(diffs)}")


def run_points(points: Sequence[Point], out: str | Path, bases: Mapping[str, ExperimentConfig], *,
               workers: int | None = None, address: str | None = None, progress: bool = True,
               desc: str = "ablate", file=None) -> batch.Outcome:
    """Every missing run of every point into OUT, as one Ray task pool (``sweep.plan`` + ``batch.dispatch``)."""
    out = Path(out)
    if workers is not None and workers < 1:
        raise ValueError(f"--workers={workers}: must be >= 1")
    _check_dirs(out, points)
    out.mkdir(parents=True, exist_ok=True)
    causes = list(dict.fromkeys(p.cause for p in points))
    _record(out, causes, bases)
    for p in points:
        store.prepare_dir(out / p.name, p.cfg)
    work, skipped = sweep.plan(points, out)
    outcome = batch.Outcome(out=out, skipped=skipped)
    jobs = [batch.Job(w.point.cfg, out / w.point.name, w.task, prefix=f"{w.point.name}/") for w in work]
    batch.dispatch(jobs, outcome, workers=workers, address=address, progress=progress,
                   desc=f"{desc} {len(causes)} causes", file=file or sys.stderr)
    return outcome


def run_ablation(causes: Sequence[str] = DEFAULT_CAUSES, out: str | Path = "results/ablate", *,
                 runs: int = DEFAULT_RUNS, steps: int | None = None, seed: int | None = None,
                 set_items: Sequence[str] | None = None, agents: Mapping[str, Sequence[str]] | None = None,
                 pairs: bool = True,
                 extra: Sequence[str] = EXTRA_COMBINATIONS, workers: int | None = None,
                 address: str | None = None, progress: bool = True, file=None) -> tuple[batch.Outcome, str | None]:
    """Baseline + every cause; then (``pairs``) the pair of the two that move most claims and ``extra``.

    Returns the summed outcome and the pair run (None without one).
    """
    t0 = time.perf_counter()
    store.check_out_dir(out)
    bases = base_configs(runs, steps, seed, set_items, agents)
    singles = list(dict.fromkeys([Cause()] + [parse_cause(c) for c in causes]))
    extras = [parse_cause(c) for c in extra] if pairs else []
    points_of(singles + extras, bases)  # every cause checked before any Ray work
    outcome = run_points(points_of(singles, bases), out, bases, workers=workers, address=address,
                         progress=progress, desc="ablate", file=file)
    pair = None
    if pairs and not outcome.failed:
        base_data = cause_data(Path(out), Cause())[0]
        rows = [cause_row(Path(out), c, base_data=base_data) for c in singles]
        top = pick_pair(rows)
        second = list(extras)
        if top is not None:
            a, b = (parse_cause(n) for n in top)
            pair = a.combine(b).name
            second.insert(0, a.combine(b))
        second = [c for c in dict.fromkeys(second) if c not in singles]
        if second:
            more = run_points(points_of(second, bases), out, bases, workers=workers, address=address,
                              progress=progress, desc="ablate pairs", file=file)
            outcome.done += more.done
            outcome.skipped += more.skipped
            outcome.failed.update(more.failed)
        _record(Path(out), second, bases, pair=pair)
    outcome.seconds = time.perf_counter() - t0
    return outcome, pair


# --------------------------------------------------------------------------- analysis
def _frames(d: Path, agent: str) -> float:
    """Mean frames per run of an agent (files written before frames existed: frame_skip was 1)."""
    vals = []
    for i in store.list_runs(d, agent):
        r = store.load_run(store.run_path(d, agent, i))
        vals.append(float(r.get("frames", r["steps"])))
    return float(np.mean(vals)) if vals else math.nan


def cause_data(out: Path, cause: Cause):
    """Both experiments' agents under ``cause``, named as in the report (transforms undone)."""
    from experiments.analysis import report

    dirs = [out / cause.name / e for e in EXPERIMENTS if (out / cause.name / e / store.MANIFEST).is_file()]
    dirs = [d for d in dirs if store.list_agents(d)]
    if not dirs:
        return {}, {}
    data = report.load_results(dirs)
    renamed = {cause.plain(k): replace(v, name=cause.plain(k)) for k, v in data.items()}
    frames = {cause.plain(a): _frames(Path(v.source), a) for a, v in data.items()}
    return renamed, frames


def truncate(data: Mapping[str, Any], steps: int) -> dict[str, Any]:
    """Every agent's runs cut to their first ``steps`` decisions."""
    return {k: replace(v, reward=v.reward[:, :steps]) for k, v in data.items()}


def _test(claim: Mapping[str, Any], start: str) -> dict[str, Any] | None:
    return next((t for t in claim["tests"] if t["test"].startswith(start)), None)


def _ratio(a: float, b: float) -> float:
    """a / b of two positive means, nan otherwise (a ratio to the paper's claims needs b > 0)."""
    return float(a) / float(b) if b > 0 else math.nan


def claim_numbers(data: Mapping[str, Any], seconds_per_decision: float) -> dict[str, Any]:
    """The five claims (report.CLAIMS) and the numbers behind them, per decision and per game second."""
    from experiments.analysis import report
    from experiments.analysis.stats import bootstrap_ci, mean_ci

    claims = [c(dict(data)) for c in report.CLAIMS[:5]]  # the paper's five (6 is moving rewards)
    spd = seconds_per_decision
    n: dict[str, Any] = {"verdicts": [c["verdict"] for c in claims], "claims": claims}
    steps = next(iter(data.values())).steps if data else 0
    n["steps"] = steps
    n["game_seconds"] = steps * spd
    tot = {k: mean_ci(v.totals()) for k, v in data.items()}
    n["totals"] = {k: list(v) for k, v in tot.items()}
    singles = [a for a in report.SINGLE if a in data]
    if "brownian" in data and singles:
        weakest = min(tot[a][0] for a in singles)
        b = tot["brownian"]
        w = weakest if weakest > 0 else math.nan
        n["c1"] = {"brownian_total": b[0], "ci95": [b[1], b[2]], "weakest": weakest,
                   "fraction": b[0] / w, "fraction_ci95": [b[1] / w, b[2] / w]}
    if singles:
        best = max(singles, key=lambda a: tot[a][0])
        n["c2"] = {"best": best, "best_total": tot[best][0]}
        others = [a for a in singles if a != "N50"]
        if "N50" in data and others:
            # scale-free: total(N50) / the best other total (the paper: above 1)
            r, lo, hi = bootstrap_ci(lambda x, *ys: _ratio(np.mean(x), max(np.mean(y) for y in ys)),
                                     data["N50"].totals(), *(data[a].totals() for a in others))
            n["c2"].update(ratio=r, ratio_ci95=[lo, hi])
            margins = [t for t in claims[1]["tests"] if t["test"].startswith("total reward: N50 >")]
            if margins:
                worst = min(margins, key=lambda t: t["estimate"])
                n["c2"].update(margin=worst["estimate"], ci95=worst["ci95"], against=worst["test"][-3:].strip())
    t3 = _test(claims[2], "steps to")
    if t3 is not None:
        n["c3"] = {"ratio": t3["estimate"], "ci95": t3["ci95"], "level": t3["level"],
                   "steps_N10": t3["steps"]["N10"], "steps_N70": t3["steps"]["N70"],
                   "never_N10": t3["never"]["N10"], "never_N70": t3["never"]["N70"]}
    t4 = _test(claims[3], "total reward: N3+N7+N23 >")
    if t4 is not None:
        r, lo, hi = bootstrap_ci(lambda m, *ls: _ratio(np.mean(m), sum(np.mean(x) for x in ls)),
                                 data[report.MULTI].totals(), *(data[a].totals() for a in report.LAYERS))
        n["c4"] = {"multi": tot[report.MULTI][0], "sum": sum(tot[a][0] for a in report.LAYERS),
                   "diff": t4["estimate"], "ci95": t4["ci95"], "ratio": r, "ratio_ci95": [lo, hi]}
    t5 = _test(claims[4], "total(N3+N7+N23)")
    if t5 is not None:
        n["c5"] = {"ratio": t5["estimate"], "ci95": t5["ci95"]}
    return n


def cause_row(out: Path, cause: Cause, baseline_spd: float | None = None,
              base_data: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """One row of the table: the cause's clock and its claims per decision and at equal game time.

    ``base_data``: the baseline's agents (:func:`cause_data`); then each claim's number
    also gets the change of its distance to the paper against the baseline, with its
    own CI (``move``, :func:`claim_moves`).
    """
    data, frames = cause_data(out, cause)
    row: dict[str, Any] = {"cause": cause.name, "present": bool(data)}
    if not data:
        return row
    d = next(out / cause.name / e for e in EXPERIMENTS if (out / cause.name / e / store.MANIFEST).is_file())
    cfg = store.manifest_config(d)  # the game's clock is the same in both experiments
    dt = 1.0 / cfg.fps
    spd = cfg.frame_skip * dt
    row.update(fps=cfg.fps, frame_skip=cfg.frame_skip, seconds_per_decision=spd,
               frames_per_decision=float(np.nanmean([f / data[a].steps for a, f in frames.items()])))
    row["per_decision"] = claim_numbers(data, spd)
    if base_data and cause.name != BASELINE:
        for key, mv in claim_moves(data, base_data).items():
            row["per_decision"].setdefault(key, {})["move"] = mv
    row["game_seconds_per_run"] = float(np.nanmean(list(frames.values()))) * dt
    if baseline_spd is not None:
        steps = next(iter(data.values())).steps
        eq = min(steps, int(round(steps * baseline_spd / spd)))
        row["equal_time_decisions"] = eq
        row["equal_time"] = claim_numbers(truncate(data, eq), spd)
    return row


# "Distance to the paper" of each claim's main number (smaller is nearer) and where it is.
# Every number is a ratio, so that a cause which scales all rewards (reward_win=0) moves none.
_DISTANCE: dict[str, tuple[str, Callable[[float], float]]] = {
    "c1": ("fraction", lambda f: abs(f)),               # Brownian total / weakest neoRL total: about 0
    "c2": ("ratio", lambda r: -r),                       # total(N50) / best other total: above 1
    "c3": ("ratio", lambda r: abs(math.log(r)) if r > 0 else math.inf),  # speed ratio: about 1
    "c4": ("ratio", lambda r: -r),                       # multi / algebraic sum: above 1
    "c5": ("ratio", lambda r: abs(math.log(r / 3.5)) if r > 0 else math.inf),  # about 3.5
}
MOVE_DRAWS = 1000


def _claim_samples(data: Mapping[str, Any]) -> dict[str, tuple[Callable[..., float], list[str], list[np.ndarray]]]:
    """Per claim: the function of per-run samples that gives its number (_DISTANCE), the agents, the samples."""
    from experiments.analysis import report
    from experiments.analysis.stats import km_median_ratio

    out: dict[str, tuple[Callable[..., float], list[str], list[np.ndarray]]] = {}
    singles = [a for a in report.SINGLE if a in data]
    if "brownian" in data and singles:
        out["c1"] = (lambda b, *xs: _ratio(np.mean(b), min(np.mean(x) for x in xs)), ["brownian", *singles],
                     [data[a].totals() for a in ["brownian", *singles]])
    others = [a for a in singles if a != "N50"]
    if "N50" in data and others:
        out["c2"] = (lambda x, *ys: _ratio(np.mean(x), max(np.mean(y) for y in ys)), ["N50", *others],
                     [data[a].totals() for a in ["N50", *others]])
    if "N10" in data and "N70" in data and data["N10"].steps == data["N70"].steps:
        level = report.speed_level(dict(data), ("N10", "N70"))
        if math.isfinite(level):
            out["c3"] = (km_median_ratio, ["N70", "N10"], [data[a].times_to(level) for a in ("N70", "N10")])
    if all(a in data for a in (report.MULTI, *report.LAYERS)):
        out["c4"] = (lambda m, *ls: _ratio(np.mean(m), sum(np.mean(x) for x in ls)),
                     [report.MULTI, *report.LAYERS], [data[a].totals() for a in (report.MULTI, *report.LAYERS)])
    if report.MULTI in data and "N7" in data:
        out["c5"] = (lambda m, x: _ratio(np.mean(m), np.mean(x)), [report.MULTI, "N7"],
                     [data[a].totals() for a in (report.MULTI, "N7")])
    return out


def _gain(d_base: float, d_cause: float) -> float:
    """How much nearer the paper a cause is than the baseline: d_base - d_cause (both never: 0)."""
    if math.isinf(d_base) and math.isinf(d_cause):
        return 0.0
    return d_base - d_cause


def claim_moves(data: Mapping[str, Any], base: Mapping[str, Any], draws: int = MOVE_DRAWS) -> dict[str, list[float]]:
    """Per claim: [gain, low, high], the change of its distance to the paper from the baseline to the cause
    (positive: nearer), with a bootstrap 95% CI of that change itself.

    An agent's runs under the cause and under the baseline are resampled jointly when
    they share their seeds (common random numbers: same agent name, same run index),
    independently otherwise (the velocity cause's agents have other names, so other seeds).
    """
    from experiments.analysis import report
    from experiments.analysis.stats import bootstrap_interval

    cs, bs = _claim_samples(data), _claim_samples(base)
    out = {}
    for key in cs.keys() & bs.keys():
        (fc, nc, sc), (fb, nb, sb) = cs[key], bs[key]
        dist = _DISTANCE[key][1]
        k = len(sc)
        groups = list(range(k)) + [nc.index(n) if n in nc and report.paired(data[n], base[n]) else k + j
                                   for j, n in enumerate(nb)]

        def stat(*xs, fc=fc, fb=fb, k=k, dist=dist):
            vc, vb = fc(*xs[:k]), fb(*xs[k:])
            if math.isnan(vc) or math.isnan(vb):
                return math.nan
            return _gain(dist(vb), dist(vc))

        out[key] = list(bootstrap_interval(stat, *sc, *sb, groups=groups, draws=draws))
    return out


_RANK = {"does not hold": 0, "inconclusive": 1, "holds": 2}


def moved_claims(row: Mapping[str, Any], base: Mapping[str, Any], towards: bool = True) -> list[int]:
    """Claims a cause moves towards the paper (``towards``) or away from it, against the baseline.

    Towards: the verdict rises (does not hold < inconclusive < holds), or stays and the
    95% CI of the change of the claim's distance to the paper (:func:`claim_moves`)
    lies above 0. Away: the same, the other way. Whether the two rows' own intervals
    overlap decides nothing.
    """
    if not row.get("present") or not base.get("present"):
        return []
    r, b = row["per_decision"], base["per_decision"]
    sign = 1 if towards else -1
    moved = []
    for j in range(5):
        key = f"c{j + 1}"
        vr = _RANK.get(sweep.verdict_kind(r["verdicts"][j]))
        vb = _RANK.get(sweep.verdict_kind(b["verdicts"][j]))
        if vr is not None and vb is not None and vr != vb:
            if sign * (vr - vb) > 0:
                moved.append(j + 1)
            continue
        mv = r.get(key, {}).get("move")
        if mv is None or any(x is None or math.isnan(x) for x in mv[1:]):
            continue
        lo, hi = mv[1], mv[2]
        if (lo > 0) if towards else (hi < 0):
            moved.append(j + 1)
    return moved


def move_size(row: Mapping[str, Any], base: Mapping[str, Any]) -> float:
    """Summed move towards the paper over the claims, each in units of its own 95% half-width."""
    total = 0.0
    for key in _DISTANCE:
        mv = row.get("per_decision", {}).get(key, {}).get("move")
        if mv is None or not all(x is not None and math.isfinite(x) for x in mv):
            continue
        half = (mv[2] - mv[1]) / 2
        if half > 0:
            total += mv[0] / half
    return total


def pick_pair(rows: Sequence[Mapping[str, Any]]) -> tuple[str, str] | None:
    """The two causes (different parameters) that move most claims towards the paper, then at all;
    ties: the larger summed move (``move_size``), then list order."""
    base = next((r for r in rows if r["cause"] == BASELINE), None)
    if base is None:
        return None
    # Most claims moved towards the paper first, then most moved at all (so there is always a pair).
    ranked = sorted(((len(moved_claims(r, base)), len(moved_claims(r, base, towards=False)), move_size(r, base),
                      -i, r["cause"]) for i, r in enumerate(rows) if r["cause"] != BASELINE and r.get("present")),
                    key=lambda t: (t[0], t[0] + t[1], t[2], t[3]), reverse=True)
    ranked = [(k, name) for k, *_, name in ranked]
    for i, (_, a) in enumerate(ranked):
        for _, b in ranked[i + 1:]:
            if not parse_cause(a).keys & parse_cause(b).keys:
                return a, b
    return None


def build_ablation_report(out: str | Path) -> dict[str, Any]:
    out = Path(out)
    meta = read_ablation(out)
    base_row = cause_row(out, Cause())
    spd0 = base_row.get("seconds_per_decision")
    base_data = cause_data(out, Cause())[0]
    rows = [cause_row(out, parse_cause(c), spd0, base_data) for c in meta["causes"]]
    base = next((r for r in rows if r["cause"] == BASELINE), base_row)
    for r in rows:
        r["moved"] = moved_claims(r, base)
        r["moved_away"] = moved_claims(r, base, towards=False)
    return {"out": str(out), "experiments": meta["experiments"], "pair": meta.get("pair"),
            "seeds": meta.get("seeds", ""), "rows": rows}


# --------------------------------------------------------------------------- output
_MARK = {"holds": "✓", "does not hold": "✗", "inconclusive": "?"}


def _mark(verdict: str) -> str:
    kind = sweep.verdict_kind(verdict)
    return _MARK.get(kind, "–")


def moved_text(row: Mapping[str, Any]) -> str:
    """The claims a cause moves towards the paper, and away from it: ``1, 3 (away: 4)``, ``–`` for none."""
    return (", ".join(map(str, row.get("moved", []))) or "–") + (
        f" (away: {', '.join(map(str, row['moved_away']))})" if row.get("moved_away") else "")


SCREEN_LEGEND = ("claims 1-5 per decision: ✓ holds, ✗ does not hold, ? inconclusive, – agents missing; "
                 "moves: the claims a cause moves towards the paper against the baseline (away: from it), "
                 "– none")


def screen_summary(rep: Mapping[str, Any]) -> list[str]:
    """The lines `horde ablate` prints: a legend, then per cause its five verdicts and moves, in the
    words of the markdown table."""
    rows = [r for r in rep["rows"] if r.get("present")]
    width = max([len(r["cause"]) for r in rows] + [5])
    lines = [SCREEN_LEGEND, f"{'cause':<{width}}  1 2 3 4 5  moves"]
    for r in rows:
        marks = " ".join(_mark(v) for v in r["per_decision"]["verdicts"])
        lines.append(f"{r['cause']:<{width}}  {marks}  {moved_text(r)}")
    return lines


def _f(x: Any, fmt: str, inf: str = "never") -> str:
    """``x`` formatted; an infinity (a time never reached) reads ``inf``; None or nan: n/a."""
    if isinstance(x, (int, float)) and x == math.inf:
        return inf
    return "n/a" if x is None or not isinstance(x, (int, float)) or not math.isfinite(x) else format(x, fmt)


def _cells(n: Mapping[str, Any], spd: float, per_second: bool) -> list[str]:
    """The five claims' cells: verdict mark and the number behind it."""
    v = [_mark(x) for x in n["verdicts"]]
    secs = n["steps"] * spd
    scale = (lambda x: x / secs) if per_second else (lambda x: x)
    tf = ".3f" if per_second else ".0f"
    c1, c2, c3, c4, c5 = (n.get(k, {}) for k in ("c1", "c2", "c3", "c4", "c5"))
    cells = [
        f"{v[0]} {_f(scale(c1['brownian_total']), tf)} ({_f(100 * c1['fraction'], '.0f')}%)" if c1 else v[0],
        (f"{v[1]} {c2['best']} {_f(scale(c2['best_total']), tf)}"
         + (f"; N50 / best other {_f(c2['ratio'], '.2f')}" if "ratio" in c2 else "")) if c2 else v[1],
        (f"{v[2]} {_f(c3['ratio'], '.2f', '∞')} ({_f(c3['steps_N10'] * (spd if per_second else 1), '.0f')}→"
         f"{_f(c3['steps_N70'] * (spd if per_second else 1), '.0f')})") if c3 else v[2],
        (f"{v[3]} {_f(scale(c4['multi']), tf)} vs {_f(scale(c4['sum']), tf)} "
         f"({_f(c4['ratio'], '.2f')})") if c4 else v[3],
        f"{v[4]} {_f(c5['ratio'], '.2f')} [{_f(c5['ci95'][0], '.2f')}, {_f(c5['ci95'][1], '.2f')}]" if c5 else v[4],
    ]
    return cells


def ablation_to_markdown(rep: Mapping[str, Any]) -> str:
    rows = [r for r in rep["rows"] if r.get("present")]
    runs = {e: c.get("runs") for e, c in rep["experiments"].items()}
    steps = next(iter(rep["experiments"].values())).get("steps")
    head = ("| cause | s / decision | 1 Brownian total (% of weakest) | 2 best single: total; N50 / best other | "
            "3 steps to the level N70/N10 (N10→N70) | 4 multi vs sum (ratio) | 5 multi/N7 [95% CI] |")
    sep = "|---|---:|---|---|---|---|---|"
    lines = [f"# Ablation {rep['out']}", "",
             f"Both experiments' agents, {runs.get('single-res')} runs × {steps} decisions per agent and cause; "
             f"{rep['seeds']}. ✓ holds, ✗ does not hold, ? inconclusive (`horde report`'s criteria).", "",
             "## Per decision (every run's full length)", "",
             "Totals are rewards per run; claim 3: median decisions to half the better final rate of N10 "
             "and N70 (never: fewer than half the runs reach it).", "", head + " moves claims |", sep + "---|"]
    for r in rows:
        n = r["per_decision"]
        moved = moved_text(r)
        lines.append(f"| {r['cause']} | {r['seconds_per_decision'] * 1000:.0f} ms × "
                     f"{r['frames_per_decision']:.3f} frames | " + " | ".join(
                         _cells(n, r["seconds_per_decision"], False)) + f" | {moved} |")
    lines += ["", "## Per second of game time (the same runs)", "",
              "Totals divided by each run's game seconds (reward / s); claim 3's steps in game seconds. A cause with k "
              "frames or a longer dt plays more game time in the same decisions.", "",
              head.replace("s / decision", "game s / run"), sep]
    for r in rows:
        lines.append(f"| {r['cause']} | {r['game_seconds_per_run']:.0f} | " + " | ".join(
            _cells(r["per_decision"], r["seconds_per_decision"], True)) + " |")
    eq = [r for r in rows if "equal_time" in r]
    if eq:
        lines += ["", "## At equal game time (each cause cut to the baseline's game seconds)", "",
                  "Verdicts on the first D decisions, D × (s / decision) = the baseline's game time.", "",
                  head.replace("s / decision", "decisions D"), sep]
        for r in eq:
            lines.append(f"| {r['cause']} | {r['equal_time_decisions']} | " + " | ".join(
                _cells(r["equal_time"], r["seconds_per_decision"], False)) + " |")
    if rep.get("pair"):
        lines += ["", f"Pair run: {rep['pair']} (the two causes that move most claims)."]
    lines += ["", "A cause *moves* a claim towards the paper when its verdict rises (does not hold < "
              "inconclusive < holds), or stays and the 95% CI of the change of its number's distance to the "
              "paper's (bootstrap over runs, an agent's runs paired across cause and baseline when they share "
              "seeds) lies on the nearer side of 0; *away* the other way (1: Brownian / weakest total towards "
              "0; 2: total(N50) / best other total towards > 1; 3: ratio towards 1; 4: multi / algebraic sum "
              "towards > 1; 5: ratio towards 3.5). All are ratios: a cause that scales every reward moves none."]
    return "\n".join(lines)


def _renamed(row: Mapping[str, Any], agent: str) -> str:
    """The name the paper's agent ``agent`` runs under in an ablation row (its cause's rename)."""
    rename = AGENT_TRANSFORMS.get(row.get("cause", ""))
    return rename[0](agent) if rename else agent


def plot_ablation(rep: Mapping[str, Any], path: str | Path) -> Path:
    """Two panels per cause: claim 5's ratio (with the paper's band) and the single resolutions' totals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from experiments.analysis.report import SINGLE

    rows = [r for r in rep["rows"] if r.get("present") and "c5" in r["per_decision"]]
    names = [r["cause"] for r in rows]
    y = np.arange(len(rows))[::-1]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 0.42 * len(rows) + 1.6), sharey=True,
                               gridspec_kw={"width_ratios": [1, 1.2]})
    a.axvspan(3.5 * 0.75, 3.5 * 1.25, color="tab:green", alpha=0.15, label="paper: about 3.5")
    for yi, r in zip(y, rows):
        for key, fmt, dy, label in (("per_decision", "o", 0.12, f"{r['per_decision']['steps']:,} decisions"),
                                    ("equal_time", "s", -0.12, "at the baseline's game time")):
            c5 = r.get(key, {}).get("c5")
            if c5 is None or not all(math.isfinite(v) for v in (c5["ratio"], *c5["ci95"])):
                continue
            lo, hi = c5["ci95"]
            a.errorbar([c5["ratio"]], [yi + dy], xerr=[[c5["ratio"] - lo], [hi - c5["ratio"]]], fmt=fmt,
                       color="k" if key == "per_decision" else "tab:orange", capsize=3, ms=5,
                       label=label if yi == y[0] else None)
    a.axvline(1.0, color="grey", lw=0.8, ls=":")
    a.set_xlabel("claim 5: total(N3+N7+N23) / total(N7)\n(95% CI; band: the paper's 3.5 ± 25%)")
    # A cause that renames the agents (velocity: N<n> -> N<n>v3) says so in its label.
    a.set_yticks(y, [f"{n}\n(agents {_renamed(r, 'N10')} … {_renamed(r, 'N90')})"
                     if _renamed(r, "N10") != "N10" else n for n, r in zip(names, rows)])
    a.set_xlim(0, 4.6)
    a.legend(loc="lower right", fontsize=7)
    mat = np.full((len(rows), len(SINGLE)), np.nan)
    raw = np.full((len(rows), len(SINGLE)), np.nan)
    for i, r in enumerate(rows):
        tot = r["per_decision"]["totals"]
        raw[i] = [tot.get(s, [math.nan])[0] for s in SINGLE]
        top = np.nanmax(raw[i]) if np.isfinite(raw[i]).any() else math.nan
        mat[i] = raw[i] / top if top > 0 else np.nan
    im = b.imshow(mat, aspect="auto", cmap="viridis", vmin=0, vmax=1,
                  extent=(-0.5, len(SINGLE) - 0.5, y[-1] - 0.5, y[0] + 0.5))
    for yi, row, vals in zip(y, mat, raw):
        best = int(np.nanargmax(row)) if np.isfinite(row).any() else -1
        for j, v in enumerate(vals):
            if math.isfinite(v):
                b.text(j, yi, f"{v:.0f}", ha="center", va="center", fontsize=7,
                       color="k" if j == best else "w", fontweight="bold" if j == best else "normal",
                       bbox={"facecolor": "white", "alpha": 0.8, "pad": 1, "lw": 0} if j == best else None)
    b.set_xticks(range(len(SINGLE)), SINGLE)
    b.axvline(SINGLE.index("N50") - 0.5, color="w", lw=0.8)
    b.axvline(SINGLE.index("N50") + 0.5, color="w", lw=0.8)
    b.set_xlabel("experiment 1: total per run, boxed: the best\n(colour: / the best; the paper: N50 best)")
    fig.colorbar(im, ax=b, fraction=0.04).set_label("total / the row's best total", fontsize=8)
    e = next(iter(rep["experiments"].values()))
    fig.suptitle(f"Candidate causes, one at a time and in the pairs named ({e.get('runs')} runs × {e.get('steps'):,} decisions "
                 "per agent and cause)", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_ablation_report(out: str | Path) -> tuple[dict[str, Any], list[Path]]:
    from experiments.analysis.report import to_json

    out = Path(out)
    rep = build_ablation_report(out)
    paths = []
    for ext, text in (("md", ablation_to_markdown(rep)), ("json", to_json(_strip(rep)))):
        p = out / f"{REPORT_STEM}.{ext}"
        with store.atomic_path(p, suffix=f".{ext}") as tmp:
            tmp.write_text(text + "\n")
        paths.append(p)
    if any(r.get("present") and "c5" in r.get("per_decision", {}) for r in rep["rows"]):
        paths.append(plot_ablation(rep, out / FIGURE_NAME))
    return rep, paths


def _strip(rep: Mapping[str, Any]) -> dict[str, Any]:
    """The JSON report without the per-test detail of every claim (the verdicts and numbers stay)."""
    rows = []
    for r in rep["rows"]:
        r = dict(r)
        for k in ("per_decision", "equal_time"):
            if k in r:
                r[k] = {kk: vv for kk, vv in r[k].items() if kk != "claims"}
        rows.append(r)
    return dict(rep, rows=rows)


# --------------------------------------------------------------------------- CLI
def _causes_help() -> str:
    return "\n".join(f"  {c:<22} {what}{'' if on else '  (not in the default list)'}" for c, what, on in CAUSES)


EPILOG = f"""\
Causes ({"default: all of them" if all(on for _, _, on in CAUSES) else
          "default: all but those marked 'not in the default list'"}; --causes replaces the list):
{_causes_help()}
A cause is KEY=VALUE for any run parameter, a transform ({', '.join(AGENT_TRANSFORMS)}),
or several joined by '+'; run parameters:
{textwrap.fill(', '.join(CAUSE_KEYS), 84, initial_indent='  ', subsequent_indent='  ')}.
The baseline (the default configuration) is always run. After them, unless --no-pairs, the two causes (of
different parameters) that move most claims are run together, and also
{', '.join(EXTRA_COMBINATIONS)} (the paper's own bounds: frame_skip 1, dt <= 24 ms).

Each cause runs both experiments' agents (single-res: brownian, N10..N90; multi-res:
N3, N7, N23, N3+N7+N23), {DEFAULT_RUNS} runs x 150000 decisions each (--runs, --steps), into
OUT/<cause>/<experiment>/ (normal results directories: `horde report` works on them).
The baselines' settings (mono.*, dqn.*, ppo.*) are not causes: no agent here uses them.
Seeds are common random numbers across causes. Resumable: re-running the same
command skips the runs on disk; all causes' runs share one Ray task pool.
At the end OUT/{REPORT_STEM}.md, .json and OUT/{FIGURE_NAME} hold the table (also:
horde ablate-report OUT).
"""


def cmd_ablate(args: argparse.Namespace) -> int:
    causes = tuple(c.strip() for c in args.causes.split(",") if c.strip()) if args.causes else DEFAULT_CAUSES
    out = Path(args.out or Path("results") / "ablate")
    outcome, pair = run_ablation(causes, out, runs=args.runs, steps=args.steps, seed=args.seed,
                                 set_items=args.set_items, pairs=not args.no_pairs, workers=args.workers,
                                 address=args.address, progress=not args.no_progress)
    print(f"ablation: {outcome.done} runs done, {outcome.skipped} already on disk, {len(outcome.failed)} failed, "
          f"{outcome.seconds:.1f} s -> {out}" + (f"; pair {pair}" if pair else ""))
    rep, paths = write_ablation_report(out)
    print("\n".join(screen_summary(rep)))
    print(f"summary: {', '.join(map(str, paths))}")
    return batch.failures_exit(outcome)


def cmd_ablate_report(args: argparse.Namespace) -> int:
    from experiments.analysis.report import emit, to_json

    if args.output:
        store.check_out_file(args.output)
    rep = build_ablation_report(args.out)
    emit(to_json(_strip(rep)) if args.format == "json" else ablation_to_markdown(rep), args.output)
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "ablate", help="test every candidate cause of the gap to the paper, one at a time (resumable Ray job)",
        description="Run both experiments under each candidate cause (a changed run parameter or agent "
                    "transform), then the pair that moves most claims, and tabulate the paper's five claims "
                    "per cause, per decision and per second of game time.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--causes", metavar="C1,C2", help="causes to run (default: the list below)")
    p.add_argument("--no-pairs", action="store_true", help="run the single causes only")
    p.add_argument("--runs", type=int, default=DEFAULT_RUNS, metavar="K",
                   help=f"runs per agent and cause (default {DEFAULT_RUNS})")
    p.add_argument("--steps", type=int, metavar="T", help="decisions per run (default 150000)")
    p.add_argument("--seed", type=int, metavar="S", help="experiment seed, the same for every cause (default 0)")
    p.add_argument("--out", metavar="DIR", help="ablation directory (default results/ablate)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="set_items",
                   help="a run parameter for every cause and the baseline")
    batch.add_ray_arguments(p)
    p.set_defaults(func=cmd_ablate)

    r = subparsers.add_parser(
        "ablate-report", help="tabulate an ablation: the paper's claims under each candidate cause",
        description="Read an ablation directory (never re-runs anything): per cause, the five claims' "
                    "verdicts and numbers, per decision, per game second and at equal game time.")
    r.add_argument("out", metavar="OUT", help="ablation directory (with ablate.json)")
    r.add_argument("--format", choices=("markdown", "json"), default="markdown", help="output format")
    r.add_argument("--output", "-o", metavar="FILE", help="write the table to FILE instead of stdout")
    r.set_defaults(func=cmd_ablate_report)
