"""Hyper-parameter sweeps: one experiment per grid point, all their runs in one Ray job.

Layout of a sweep directory OUT::

    OUT/sweep.json                          the grid, the shared config, the points
    OUT/alpha=0.03,gamma=0.9,scale=area/    one normal results directory per point
        manifest.json, <agent>/run_<i>.npz  (so `horde report` / `horde plot` work on it)
    OUT/sweep-report.md, sweep-report.json  the summary across the grid (`horde sweep-report`)

The idea: a grid point is nothing but an :class:`ExperimentConfig` with a few
fields replaced, written by the machinery of ``horde run`` (``store`` for the
files, ``batch.plan`` / ``batch.execute_runs`` for the work), so resuming,
extending and refusing behave exactly as there.  What the sweep adds is one
task pool over the runs of *every* point (one Ray instance, one progress bar,
the cores never idle between points; points are queued one after another, so
an interrupted sweep leaves whole points early) and a summary that asks, for
each of the paper's claims, at how many grid points its verdict holds.

Seeds are common random numbers: run i of agent A has the seed
``run_seed(S, A, i)`` at every grid point, so two points differ by their
hyper-parameters, not by the games they were dealt.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from experiments import store
from experiments.jobs import batch
from experiments.config import (PRESETS, ExperimentConfig, RunConfig, apply, describe_fields, diff_configs,
                                load_toml, parse_set, parse_value, validate)

SWEEP_FILE = "sweep.json"
REPORT_STEM = "sweep-report"
SWEEP_FORMAT = 1
# Keys a grid may vary: what one run computes (RunConfig), except the agent,
# which is the other axis of every point (--agents).
GRID_KEYS = tuple(f.name for f in fields(RunConfig) if f.name != "agent")
# The sensitivity grid of issue 7 (the paper states none of these).
DEFAULT_GRID: tuple[tuple[str, tuple[Any, ...]], ...] = (
    ("alpha", (0.03, 0.1, 0.3)), ("gamma", (0.9, 0.95)), ("scale", ("area", "n", "one")))
DEFAULT_RUNS = 20
# Per preset, the sweep's own defaults (before --config/flags/--set).
SWEEP_DEFAULTS: dict[str, dict[str, Any]] = {
    "multi-res": {"agents": ("N3", "N7", "N23", "N3+N7+N23"), "runs": DEFAULT_RUNS},
    "single-res": {"runs": DEFAULT_RUNS},
}

Grid = Sequence[tuple[str, Sequence[Any]]]


# --------------------------------------------------------------------------- grid
def format_value(v: Any) -> str:
    """Canonical text of a grid value, used in directory names: ``0.1``, ``true``, ``area``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # shortest text that round-trips: 0.03, 1e-05; never collides
    return str(v)


def point_name(values: Mapping[str, Any]) -> str:
    """``alpha=0.03,gamma=0.9,scale=area``: the point's directory name, keys in grid order."""
    return ",".join(f"{k}={format_value(v)}" for k, v in values.items())


def parse_grid(items: Sequence[str] | None) -> list[tuple[str, tuple[Any, ...]]]:
    """``["alpha=0.03,0.1", "scale=area,one"]`` -> ``[("alpha", (0.03, 0.1)), ("scale", ("area", "one"))]``.

    Values are parsed against the field's declared type (experiments.config);
    an unknown key, a bad value, an empty list or a repeat raises ValueError
    naming it.  No items: the default grid of issue 7.
    """
    if not items:
        return [(k, tuple(v)) for k, v in DEFAULT_GRID]
    grid: list[tuple[str, tuple[Any, ...]]] = []
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep:
            raise ValueError(f"--grid {item!r}: expected KEY=V1,V2,... (e.g. alpha=0.03,0.1,0.3)")
        if key not in GRID_KEYS:
            hint = " (the agents are the other axis of every point: use --agents)" if key in (
                "agent", "agents") else ""
            raise ValueError(f"--grid {item!r}: {key!r} is not a grid key{hint}; grid keys: "
                             f"{', '.join(GRID_KEYS)}")
        if any(k == key for k, _ in grid):
            raise ValueError(f"--grid {key}=... given twice: list all its values in one --grid")
        texts = [t.strip() for t in text.split(",")]
        if not text.strip() or any(not t for t in texts):
            raise ValueError(f"--grid {item!r}: empty value; expected {key}=V1,V2,...")
        values = []
        for t in texts:
            try:
                v = parse_value(key, t, ExperimentConfig)
            except ValueError as exc:
                raise ValueError(f"--grid {key}: {exc}") from None
            values.append(v.lower() if isinstance(v, str) else v)
        dup = sorted({format_value(v) for v in values if values.count(v) > 1})
        if dup:
            raise ValueError(f"--grid {key}: value listed twice: {', '.join(dup)}")
        grid.append((key, tuple(values)))
    return grid


@dataclass(frozen=True)
class Point:
    """One grid point: its values, its directory name and its full experiment config."""

    values: tuple[tuple[str, Any], ...]
    cfg: ExperimentConfig

    @property
    def name(self) -> str:
        return point_name(dict(self.values))


def grid_points(base: ExperimentConfig, grid: Grid) -> list[Point]:
    """Every combination of the grid's values (last key fastest), each config validated.

    Each value is first checked on its own, so the error names it
    (``--grid alpha=2.0: alpha=2.0 must be in (0, 1]``).
    """
    for key, values in grid:
        for v in values:
            try:
                validate(replace(base, **{key: v}))
            except ValueError as exc:
                raise ValueError(f"--grid {key}={format_value(v)}: {exc}") from None
    keys = [k for k, _ in grid]
    points = []
    for combo in itertools.product(*(vals for _, vals in grid)):
        values = tuple(zip(keys, combo))
        try:
            cfg = validate(replace(base, **dict(values)))
        except ValueError as exc:
            raise ValueError(f"grid point {point_name(dict(values))}: {exc}") from None
        points.append(Point(values, cfg))
    return points


def build_base(experiment: str, toml_path: str | Path | None = None,
               overrides: Mapping[str, Any] | None = None, set_items: Sequence[str] | None = None,
               grid: Grid = ()) -> ExperimentConfig:
    """The config shared by every point.

    Precedence: preset < sweep defaults (``SWEEP_DEFAULTS``) < ``--config``
    TOML < explicit flags < ``--set``.  A key both gridded and set is refused.
    """
    if experiment not in PRESETS:
        raise ValueError(f"unknown experiment {experiment!r}; choose one of: {', '.join(PRESETS)}")
    from_toml = load_toml(toml_path) if toml_path is not None else {}
    from_set = parse_set(list(set_items or []))
    for key, _ in grid:
        for src, d in (("--set", from_set), ("--config", from_toml)):
            if key in d:
                raise ValueError(f"{key} is both in --grid and in {src}: give it in one place")
    cfg = replace(PRESETS[experiment], **SWEEP_DEFAULTS.get(experiment, {}))
    cfg = apply(cfg, from_toml)  # apply: dotted keys set one field of a group (dqn.gamma)
    cfg = replace(cfg, **{k: v for k, v in (overrides or {}).items() if v is not None})
    cfg = apply(cfg, from_set)
    cfg = replace(cfg, scale=cfg.scale.lower())
    return validate(cfg)


# --------------------------------------------------------------------------- the sweep file
def _base_dict(base: ExperimentConfig, grid: Grid) -> dict[str, Any]:
    keys = {k for k, _ in grid}
    return {k: v for k, v in base.to_dict().items() if k not in keys}


def read_sweep(out: str | Path) -> dict[str, Any]:
    """OUT/sweep.json. Raises ValueError if absent or not JSON."""
    return store.read_json(Path(out) / SWEEP_FILE,
                           f"{out} has no {SWEEP_FILE}: not a sweep directory (made by `horde sweep`)")


def _order_points(grid: Grid, points: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Points in the grid's product order (last key fastest)."""
    index = {k: {format_value(v): j for j, v in enumerate(vals)} for k, vals in grid}
    return sorted(points, key=lambda p: tuple(index[k][format_value(p["values"][k])] for k, _ in grid))


def plan_sweep_file(out: str | Path, base: ExperimentConfig, grid: Grid,
                    points: Sequence[Point]) -> dict[str, Any]:
    """The sweep.json to write for this request, or ValueError if OUT belongs to another sweep.

    Like ``store.prepare_dir``: the same keys and result-determining fields
    are required; new values, agents and runs extend the sweep (its grid and
    point list become the union).  Checks every point directory's manifest
    too, so nothing is written when any of them would be refused.
    """
    out = Path(out)
    new_base = _base_dict(base, grid)
    new_points = [{"dir": p.name, "values": dict(p.values)} for p in points]
    if (out / store.MANIFEST).is_file():
        raise ValueError(f"{out} is an experiment directory ({store.MANIFEST}), not a sweep: use another --out")
    if (out / SWEEP_FILE).is_file():
        old = read_sweep(out)
        old_keys = [k for k, _ in old.get("grid", [])]
        if old_keys != [k for k, _ in grid]:
            raise ValueError(f"{out} is a sweep over {', '.join(old_keys) or 'nothing'}; requested "
                             f"{', '.join(k for k, _ in grid)}: use another --out")
        diffs = diff_configs(old.get("base", {}), new_base)
        if diffs:
            raise ValueError(f"{out} holds a sweep of a different configuration; fields that differ "
                             f"(directory -> requested): {'; '.join(diffs)}. Use another --out.")
        merged_grid = []
        for (k, old_vals), (_, vals) in zip(old["grid"], grid):
            seen = [format_value(v) for v in old_vals]
            merged_grid.append([k, list(old_vals) + [v for v in vals if format_value(v) not in seen]])
        have = {p["dir"] for p in old.get("points", [])}
        merged_points = _order_points(merged_grid, list(old.get("points", []))
                                      + [p for p in new_points if p["dir"] not in have])
        ob = old.get("base", {})
        merged_base = dict(new_base, name=ob.get("name", base.name), runs=max(int(ob.get("runs", 0)), base.runs),
                           agents=list(ob.get("agents", [])) + [a for a in base.agents
                                                                if a not in ob.get("agents", [])])
        sweep = dict(old, grid=merged_grid, base=merged_base, points=merged_points,
                     code_version=store.code_version())
    else:
        if out.is_dir() and any((d / store.MANIFEST).is_file() for d in out.iterdir() if d.is_dir()):
            raise ValueError(f"{out} holds experiment directories but no {SWEEP_FILE}: refusing to mix "
                             f"results; use another --out")
        sweep = {"format_version": SWEEP_FORMAT, "kind": "horde sweep",
                 "grid": [[k, list(v)] for k, v in grid], "base": new_base, "points": new_points,
                 "seeds": "common random numbers: run i of agent A uses run_seed(seed, A, i) at every point",
                 "code_version": store.code_version(),
                 "layout": "OUT/<point>/ is a results directory (manifest.json, <agent>/run_<i>.npz); "
                           "<point> = key=value pairs joined by ',' in grid order"}
    for p in points:
        d = out / p.name
        if (d / store.MANIFEST).is_file():
            diffs = diff_configs(store.read_manifest(d).get("config", {}), p.cfg.to_dict())
            if diffs:
                raise ValueError(f"{d} holds results of a different configuration: {'; '.join(diffs)}")
    return sweep


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    with store.atomic_path(path, suffix=".json") as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n")


# --------------------------------------------------------------------------- the Ray job
@dataclass(frozen=True)
class _Work:
    point: Point
    task: batch.Task

    @property
    def label(self) -> str:
        return f"{self.point.name}/{self.task.agent}"


def plan(points: Sequence[Point], out: str | Path, checkpoint: bool = False,
         min_task_seconds: float = 0.5) -> tuple[list[_Work], int]:
    """Every point's missing runs (``batch.plan``: grouped, costliest first within a point), point after point."""
    work, skipped = [], 0
    for p in points:
        tasks, s = batch.plan(p.cfg, Path(out) / p.name, checkpoint, min_task_seconds)
        work += [_Work(p, t) for t in tasks]
        skipped += s
    return work, skipped


def run_sweep(base: ExperimentConfig, grid: Grid, out: str | Path, *, workers: int | None = None,
              address: str | None = None, checkpoint: bool = False, progress: bool = True,
              min_task_seconds: float = 0.5, file=None,
              agents_at: Callable[[Point], Sequence[str]] | None = None) -> batch.Outcome:
    """Run every missing run of every grid point into OUT as one Ray job; see the module docstring.

    ``agents_at(point)``, if given, says which of the base's agents run at a
    point (default: all of them); a point left with none is not run.  The
    moving-rewards job uses it to run a learner that has no priorities
    (``mono-N<k>``, ``dqn``, ``ppo``) once per swap setting, not once per
    priorities mode.

    All checks (grid, configs, OUT's sweep.json and manifests) happen before
    Ray starts.  Never raises for a failed run: failures are named in the
    returned Outcome as ``<point>/<agent>/run_<i>``.
    """
    file = file or sys.stderr
    t0 = time.perf_counter()
    if workers is not None and workers < 1:
        raise ValueError(f"--workers={workers}: must be >= 1")
    out = store.check_out_dir(out)
    points = grid_points(validate(base), grid)
    if agents_at is not None:
        points = [Point(p.values, validate(replace(p.cfg, agents=tuple(a))))
                  for p in points if (a := [x for x in p.cfg.agents if x in set(agents_at(p))])]
    sweep = plan_sweep_file(out, base, grid, points)
    # A cluster is joined before anything is written: a bad --address leaves OUT untouched.
    ray, joined = batch.init_ray(workers, address) if address else (None, False)
    try:
        out.mkdir(parents=True, exist_ok=True)
        _write_json(out / SWEEP_FILE, sweep)
        for p in points:
            store.prepare_dir(out / p.name, p.cfg)
        work, skipped = plan(points, out, checkpoint, min_task_seconds)
        outcome = batch.Outcome(out=out, skipped=skipped)
        jobs = [batch.Job(w.point.cfg, out / w.point.name, w.task, prefix=f"{w.point.name}/")
                for w in work]
        batch.dispatch(jobs, outcome, workers=workers, address=address, checkpoint=checkpoint,
                       progress=progress, desc=f"sweep {len(points)} points", file=file)
    finally:
        if joined:
            ray.shutdown()
    outcome.seconds = time.perf_counter() - t0
    return outcome


# --------------------------------------------------------------------------- summary
NOT_IN_SWEEP = "not in this sweep"
MISSING = "missing"


def verdict_kind(verdict: str) -> str:
    """``holds`` / ``does not hold`` / ``inconclusive`` / ``missing`` (the claim's agents are absent)."""
    from experiments.analysis.report import HOLDS, INCONCLUSIVE, NOT_HOLDS

    if "agents missing" in verdict:
        return MISSING
    for kind in (NOT_HOLDS, HOLDS):  # "holds (partial: ...)" is a holds
        if verdict.startswith(kind):
            return kind
    return INCONCLUSIVE


def survival(verdicts: Sequence[str], needs: str = "") -> dict[str, Any]:
    """How one claim fares across the grid: counts per verdict kind and one summary sentence."""
    from experiments.analysis.report import HOLDS, INCONCLUSIVE, NOT_HOLDS

    kinds = [verdict_kind(v) for v in verdicts]
    n = len(kinds)
    counts = {k: kinds.count(k) for k in (HOLDS, NOT_HOLDS, INCONCLUSIVE, MISSING)}
    if n == 0 or counts[MISSING] == n:
        summary = f"{NOT_IN_SWEEP}" + (f" (needs {needs})" if needs else "")
    else:
        summary = f"holds at {counts[HOLDS]} of {n} points"
        rest = [f"{label} at {counts[k]}" for k, label in ((NOT_HOLDS, NOT_HOLDS), (INCONCLUSIVE, INCONCLUSIVE),
                                                           (MISSING, "agents missing")) if counts[k]]
        if rest:
            summary += f" ({', '.join(rest)})"
    return {"points": n, "holds": counts[HOLDS], "does_not_hold": counts[NOT_HOLDS],
            "inconclusive": counts[INCONCLUSIVE], "missing": counts[MISSING],
            "survives": n > 0 and counts[HOLDS] == n, "summary": summary}


def _needs(verdict: str) -> str:
    """``"N3"`` from ``"inconclusive (agents missing: N3)"``."""
    head, _, tail = verdict.partition("agents missing: ")
    return tail.rstrip(")") if tail else ""


def point_report(point_dir: str | Path) -> dict[str, Any]:
    """One point: each agent's total (mean, 95% CI) and final reward/step, and every claim of report.py."""
    from experiments.analysis import report
    from experiments.analysis.stats import mean_ci

    d = Path(point_dir)
    data = report.load_results([d]) if store.list_agents(d) else {}
    agents = {}
    for name, a in data.items():
        tot, last = mean_ci(a.totals()), mean_ci(a.last10())
        agents[name] = {"runs": a.runs, "steps": a.steps, "total_mean": tot[0], "total_ci95": [tot[1], tot[2]],
                        "last10_per_step": last[0], "last10_ci95": [last[1], last[2]]}
    return {"agents": agents, "claims": [c(data) for c in report.CLAIMS]}


def build_sweep_report(out: str | Path) -> dict[str, Any]:
    """The summary of a sweep: per point its agents and claims; per claim its fate across the grid."""
    out = Path(out)
    sweep = read_sweep(out)
    points = []
    for p in sweep["points"]:
        points.append({"dir": p["dir"], "values": p["values"], **point_report(out / p["dir"])})
    claims = []
    for j, first in enumerate(points[0]["claims"] if points else []):
        verdicts = [p["claims"][j]["verdict"] for p in points]
        needs = list(dict.fromkeys(n for v in verdicts for n in _needs(v).split(", ") if n))
        # Each part of the claim too (tests are named alike at every point): which parts survive.
        # A test's "key" (if any) is its name without numbers that differ between points.
        names = list(dict.fromkeys(t.get("key", t["test"]) for p in points for t in p["claims"][j]["tests"]
                                   if t["verdict"] != "n/a"))
        tests = []
        for name in names:
            vs = [next((t["verdict"] for t in p["claims"][j]["tests"] if t.get("key", t["test"]) == name),
                       "inconclusive (agents missing)") for p in points]
            tests.append({"test": name, **survival(vs)})
        claims.append({"claim": first["claim"], "statement": first["statement"], "criterion": first["criterion"],
                       **survival(verdicts, ", ".join(needs)), "tests": tests})
    return {"out": str(out), "grid": sweep["grid"], "base": sweep["base"], "seeds": sweep.get("seeds", ""),
            "points": points, "claims": claims, "ranges": agent_ranges(out, points)}


def agent_ranges(out: str | Path, points: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per agent: its lowest and highest mean total over the grid and the difference with its own 95% CI.

    The CI is a bootstrap of the difference of mean totals, paired over run index
    when the two points' runs have the same seeds (run i of an agent has one seed at
    every point), unpaired otherwise; ``verdict``: ``differ`` if it excludes 0, else
    ``inconclusive``.  The two points are chosen after looking (the extremes of the
    grid), so with many points the difference is biased away from 0.
    """
    from experiments.analysis import report
    from experiments.analysis.stats import bootstrap_diff_ci

    by_agent: dict[str, list[tuple[float, str]]] = {}
    for p in points:
        for name, st in p["agents"].items():
            if st["total_mean"] is not None and math.isfinite(st["total_mean"]):
                by_agent.setdefault(name, []).append((st["total_mean"], p["dir"]))
    out, res = Path(out), {}
    for name, vals in by_agent.items():
        (lo_m, lo_p), (hi_m, hi_p) = min(vals), max(vals)
        row: dict[str, Any] = {"lowest": [lo_m, lo_p], "highest": [hi_m, hi_p]}
        if lo_p != hi_p:
            a = report.load_results([out / hi_p])[name]
            b = report.load_results([out / lo_p])[name]
            pair = report.paired(a, b)
            d, dlo, dhi = bootstrap_diff_ci(a.totals(), b.totals(), paired=pair)
            row.update(diff=d, ci95=[dlo, dhi], paired=pair,
                       verdict="differ" if dlo > 0 or dhi < 0 else "inconclusive")
        res[name] = row
    return res


def _num(x: Any, digits: int = 1, inf: str = "∞") -> str:
    if isinstance(x, (int, float)) and x == math.inf:
        return inf  # a ratio whose denominator's time is finite and numerator's never
    if x is None or not isinstance(x, (int, float)) or not math.isfinite(x):
        return "n/a"
    return f"{x:.3g}" if digits >= 4 else f"{x:.{digits}f}"


def _ci(ci: Sequence[Any], digits: int = 1, inf: str = "∞") -> str:
    return f"[{_num(ci[0], digits, inf)}, {_num(ci[1], digits, inf)}]"


def _claim_cell(c: Mapping[str, Any]) -> str:
    """A claim at one point: its verdict and its main number (one test) or how many tests hold."""
    if verdict_kind(c["verdict"]) == MISSING:
        return "agents missing"
    main = [t for t in c["tests"] if t["verdict"] != "n/a"]
    if len(main) == 1:
        t = main[0]
        digits = t.get("digits", 4 if "per step" in t["test"] else 2)
        inf = "never" if "recover" in t["test"] else "∞"
        return f"{c['verdict']}: {_num(t['estimate'], digits, inf)} {_ci(t['ci95'], digits, inf)}"
    held = sum(verdict_kind(t["verdict"]) == "holds" for t in main)
    return f"{c['verdict']} ({held}/{len(main)} tests hold)"


def sweep_to_markdown(rep: Mapping[str, Any]) -> str:
    grid = rep["grid"]
    keys = [k for k, _ in grid]
    base = rep["base"]
    n = len(rep["points"])
    lines = [f"# Sweep {rep['out']}", "",
             "Grid: " + " × ".join(f"{k} ∈ {{{', '.join(format_value(v) for v in vals)}}}" for k, vals in grid)
             + f": {n} points; agents {', '.join(base.get('agents', []))}; {base.get('runs')} runs × "
               f"{base.get('steps', '(gridded)')} steps per agent and point; seed {base.get('seed')}.",
             f"Seeds: {rep['seeds']}. Run i of an agent starts from the same seed at every point, but its "
             f"game diverges at the first action that differs, so a difference between points is still "
             f"tested by its own 95% CI (the agents' ranges below).", "",
             "## The paper's claims across the grid", "",
             "| claim | statement | across the grid | survives |", "|---:|---|---|---|"]
    for c in rep["claims"]:
        surv = "n/a" if c["summary"].startswith(NOT_IN_SWEEP) else "yes" if c["survives"] else "no"
        lines.append(f"| {c['claim']} | {c['statement']} | {c['summary']} | {surv} |")
    checked = [c["claim"] for c in rep["claims"] if not c["summary"].startswith(NOT_IN_SWEEP)]
    lines += ["", "Verdicts per point follow `horde report`'s criteria (95% CIs, Welch); "
                  "a claim survives when it holds at every point.", ""]
    if checked:
        idx = [j for j, c in enumerate(rep["claims"]) if c["claim"] in checked]
        lines += ["## Claims at each point", "",
                  "| " + " | ".join(keys) + " | " + " | ".join(f"claim {c}" for c in checked) + " |",
                  "|" + "---|" * (len(keys) + len(checked))]
        for p in rep["points"]:
            cells = [format_value(p["values"][k]) for k in keys] + [_claim_cell(p["claims"][j]) for j in idx]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    parts = [c for c in rep["claims"] if len(c["tests"]) > 1]
    if parts:
        lines += ["## Each test of a claim across the grid", "", "| claim | test | across the grid |", "|---:|---|---|"]
        for c in parts:
            lines += [f"| {c['claim']} | {t['test']} | {t['summary']} |" for t in c["tests"]]
        lines.append("")
    lines += ["## Agents at each point", "",
              "| " + " | ".join(keys) + " | agent | runs | total reward (mean) | 95% CI | final reward/step "
              "(last 10%) | 95% CI |", "|" + "---|" * len(keys) + "---|---:|---:|---|---:|---|"]
    for p in rep["points"]:
        vals = [format_value(p["values"][k]) for k in keys]
        if not p["agents"]:
            lines.append("| " + " | ".join(vals) + " | (no runs) | 0 | | | | |")
        for name, s in p["agents"].items():
            lines.append("| " + " | ".join(vals) + f" | {name} | {s['runs']} | {_num(s['total_mean'])} | "
                         f"{_ci(s['total_ci95'])} | {_num(s['last10_per_step'], 4)} | {_ci(s['last10_ci95'], 4)} |")
    ranges = rep.get("ranges") or {}
    if ranges:
        lines += ["", "## Each agent's range over the grid", "",
                  "Highest minus lowest mean total, with the 95% CI of that difference (bootstrap over runs, "
                  "paired over run index when the two points' runs share their seeds). The two points are "
                  "the grid's extremes, chosen after looking, so the difference leans away from 0.", "",
                  "| agent | lowest mean total (point) | highest mean total (point) | highest − lowest | "
                  "95% CI | paired | verdict |", "|---|---|---|---:|---|---|---|"]
        for name, r in ranges.items():
            lo, hi = r["lowest"], r["highest"]
            lines.append(f"| {name} | {_num(lo[0])} ({lo[1]}) | {_num(hi[0])} ({hi[1]}) | "
                         f"{_num(r.get('diff'))} | {_ci(r.get('ci95', [None, None]))} | "
                         f"{'yes' if r.get('paired') else 'no' if 'paired' in r else ''} | "
                         f"{r.get('verdict', 'one point')} |")
    return "\n".join(lines)


def sweep_to_json(rep: Mapping[str, Any]) -> str:
    from experiments.analysis.report import to_json

    return to_json(dict(rep))


def write_sweep_report(out: str | Path) -> tuple[dict[str, Any], list[Path]]:
    """Build the summary and write OUT/sweep-report.{md,json}; return it and the paths."""
    out = Path(out)
    rep = build_sweep_report(out)
    paths = []
    for ext, text in (("md", sweep_to_markdown(rep)), ("json", sweep_to_json(rep))):
        p = out / f"{REPORT_STEM}.{ext}"
        with store.atomic_path(p, suffix=f".{ext}") as tmp:
            tmp.write_text(text + "\n")
        paths.append(p)
    return rep, paths


# --------------------------------------------------------------------------- CLI
SWEEP_EPILOG = f"""\
Grid: --grid KEY=V1,V2,... (repeatable); the points are every combination, one
directory each: OUT/alpha=0.03,gamma=0.9,scale=area/ is a normal results directory
(manifest.json, <agent>/run_<i>.npz), so `horde report` and `horde plot` work on any
point. OUT/sweep.json describes the grid. With no --grid: alpha=0.03,0.1,0.3
gamma=0.9,0.95 scale=area,n,one (18 points). Values are parsed against the key's
declared type (below); every value and point is checked before Ray starts.

Defaults for multi-res: agents N3,N7,N23,N3+N7+N23 (N3 because claim 4 needs it),
{DEFAULT_RUNS} runs x 150000 steps per agent and point.
Precedence: preset < sweep defaults < --config TOML < --runs/--steps/--agents/--seed
< --set; a key may not be both gridded and set.

Seeds: run i of agent A uses the seed derived from (--seed, A, i) at EVERY grid
point (common random numbers): the first board is the same, but the game
diverges at the first action that differs, so a difference between points is
tested by its own 95% CI (the report pairs runs over run index); results do not
depend on --workers, order or resuming.

One Ray job: the runs of all points share one task pool and one progress bar
(points queued one after another). Re-running the same command resumes (runs on
disk are skipped); new grid values, agents or runs extend OUT; other keys or a
different configuration are refused. At the end OUT/{REPORT_STEM}.md and .json
summarise the sweep (also: horde sweep-report OUT).

Grid keys, with types and defaults (--set takes these too, and agents, runs, seed):
""" + "\n".join(line for line in describe_fields(RunConfig).splitlines() if not line.startswith("  agent "))


def cmd_sweep(args: argparse.Namespace) -> int:
    grid = parse_grid(args.grid)
    overrides = {"runs": args.runs, "steps": args.steps, "seed": args.seed,
                 "agents": tuple(a.strip() for a in args.agents.split(",") if a.strip())
                 if args.agents is not None else None}
    base = build_base(args.experiment, args.config, overrides, args.set_items, grid)
    out = Path(args.out or Path("results") / "sweep")
    outcome = run_sweep(base, grid, out, workers=args.workers, address=args.address,
                        checkpoint=args.checkpoint, progress=not args.no_progress)
    n = math.prod(len(v) for _, v in grid)
    print(f"sweep of {n} points: {outcome.done} runs done, {outcome.skipped} already on disk, "
          f"{len(outcome.failed)} failed, {outcome.seconds:.1f} s -> {outcome.out}")
    rep, paths = write_sweep_report(out)
    for c in rep["claims"]:
        print(f"claim {c['claim']}: {c['summary']}")
    print(f"summary: {', '.join(map(str, paths))}")
    return batch.failures_exit(outcome)


def cmd_sweep_report(args: argparse.Namespace) -> int:
    from experiments.analysis.report import emit

    if args.output:
        store.check_out_file(args.output)
    rep = build_sweep_report(args.out)
    emit(sweep_to_json(rep) if args.format == "json" else sweep_to_markdown(rep), args.output)
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "sweep", help="run an experiment over a grid of hyper-parameters (resumable Ray job)",
        description="Run EXPERIMENT at every point of a hyper-parameter grid: all points' runs in one Ray\n"
                    "job, one results directory per point, then a summary of the paper's claims across\n"
                    "the grid.",
        epilog=SWEEP_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("experiment", nargs="?", default="multi-res", choices=list(PRESETS), metavar="EXPERIMENT",
                   help="preset whose agents and settings are swept (default multi-res)")
    p.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2",
                   help="a grid axis (repeatable); default alpha=0.03,0.1,0.3 gamma=0.9,0.95 scale=area,n,one")
    p.add_argument("--agents", metavar="A,B", help="agents at every point (default for multi-res: N3,N7,N23,N3+N7+N23)")
    p.add_argument("--runs", type=int, metavar="K", help=f"runs per agent and point (default {DEFAULT_RUNS})")
    p.add_argument("--steps", type=int, metavar="T", help="time steps per run (default 150000)")
    p.add_argument("--seed", type=int, metavar="S", help="experiment seed, the same at every point (default 0)")
    p.add_argument("--out", metavar="DIR", help="sweep directory (default results/sweep)")
    batch.add_config_arguments(p)
    p.set_defaults(func=cmd_sweep)

    r = subparsers.add_parser(
        "sweep-report", help="summarise a sweep: agents and the paper's claims at every grid point",
        description="Read a sweep directory (never re-runs anything): per grid point, each agent's total reward "
                    "(mean, 95% CI) and final reward per step; per claim of `horde report`, its verdict at "
                    "every point and at how many points it holds. Claims whose agents the sweep lacks are "
                    "marked 'not in this sweep'.")
    r.add_argument("out", metavar="OUT", help="sweep directory (with sweep.json)")
    r.add_argument("--format", choices=("markdown", "json"), default="markdown", help="output format")
    r.add_argument("--output", "-o", metavar="FILE", help="write the summary to FILE instead of stdout")
    r.set_defaults(func=cmd_sweep_report)
