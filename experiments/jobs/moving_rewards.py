"""Moving rewards: does changing priorities during an agent's life need retraining?

The experiment (``horde run moving-rewards``, docs/moving-rewards.md) is a grid of
ordinary experiments run as one sweep (experiments.jobs.sweep): every priorities mode
(``static``, ``oracle``, ``learned``) with the rewards swapped at ``swap_rewards_at``
and without the swap (the control). Seeds are common random numbers — run i of
agent A has the seed ``run_seed(S, A, i)`` at every point — so a swapped run and
its control are the same run, step for step, up to the swap.

Layout: ``OUT/sweep.json`` and one results directory per point,
``OUT/priorities=<p>,swap_rewards_at=<s>/`` (``None``: the control). The report
(``horde report OUT``, claim 6) reads such a sweep as agents named
``<agent> (<priorities>)`` (swapped) and ``<agent> (<priorities>, control)``.

Recovery (``experiments.analysis.recovery``, re-exported here): on the curves averaged
over runs, the first t >= 0 such that the swapped agent's mean reward over
``[swap + t, swap + t + W)`` (W = ``RECOVERY_WINDOW``) is at least ``RECOVERY_FRACTION``
of the control's over the same window; ``inf`` ("never") if no such window fits in the run.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

import numpy as np

from experiments import store
from experiments.jobs import batch

from experiments.analysis.recovery import (CI_STEP, NEVER, RECOVERY_FRACTION,  # noqa: F401
                                           RECOVERY_WINDOW, recovery, recovery_ci)

CONTROL = "control"


# --------------------------------------------------------------------------- the results
def agent_label(agent: str, priorities: str, control: bool) -> str:
    """How the report names an agent of a moving-rewards point: ``N7 (learned)``, ``N7 (learned, control)``."""
    return f"{agent} ({priorities}, {CONTROL})" if control else f"{agent} ({priorities})"


def parse_label(label: str) -> tuple[str, str, bool] | None:
    """(agent, priorities, control) of a label made by :func:`agent_label`, else None."""
    head, sep, tail = label.partition(" (")
    if not sep or not tail.endswith(")"):
        return None
    parts = [p.strip() for p in tail[:-1].split(",")]
    if len(parts) == 1:
        return head, parts[0], False
    if len(parts) == 2 and parts[1] == CONTROL:
        return head, parts[0], True
    return None


def is_moving_sweep(d: Path) -> bool:
    """Whether ``d`` is a sweep over ``swap_rewards_at`` (a moving-rewards experiment)."""
    try:
        sweep = store.read_json(d / "sweep.json", "")
    except ValueError:
        return False
    return any(k == "swap_rewards_at" for k, _ in sweep.get("grid", []))


def find_moving(paths: Iterable[str | Path]) -> list[Path]:
    """Moving-rewards sweeps named by ``paths`` or found below them (any depth)."""
    found = []
    for p in map(Path, paths):
        if not p.is_dir():
            continue
        for d in [p, *sorted(q.parent for q in p.rglob("sweep.json"))]:
            if is_moving_sweep(d) and d.resolve() not in {f.resolve() for f in found}:
                found.append(d)
    return found


def load_moving(d: Path) -> list[tuple[str, np.ndarray, str, int | None]]:
    """Every (label, reward int8[R, T], source dir, swap step) of a moving-rewards sweep."""
    sweep = store.read_json(d / "sweep.json", f"{d}: no sweep.json")
    out = []
    for p in sweep.get("points", []):
        values = p["values"]
        pri = values.get("priorities", sweep.get("base", {}).get("priorities", "static"))
        swap = values.get("swap_rewards_at", sweep.get("base", {}).get("swap_rewards_at"))
        pd = d / p["dir"]
        if not (pd / store.MANIFEST).is_file():
            continue
        for agent in store.list_agents(pd):
            reward = store.load_agent(pd, agent)["reward"]
            out.append((agent_label(agent, pri, swap is None), reward, str(pd), swap))
    return out


def pairs(data: dict[str, Any]) -> list[tuple[str, str, str]]:
    """(agent, priorities, swapped label) for every swapped agent of ``data`` whose control is there too."""
    out = []
    for label in data:
        parsed = parse_label(label)
        if parsed and not parsed[2] and agent_label(parsed[0], parsed[1], True) in data:
            out.append((parsed[0], parsed[1], label))
    return out


# --------------------------------------------------------------------------- the job
REWARD_LEARNERS = ("mono", "dqn", "ppo")
"""Agent kinds (experiments.config.agent_kind) that learn from the reward alone: claim 6
compares learned priorities with them (experiments.analysis.report)."""
PRIORITY_FREE = ("brownian", *REWARD_LEARNERS)
"""Agent kinds without priorities: they run once per swap setting, at ``priorities=static``,
and the report names them ``mono-N7 (static)`` etc."""


def agents_at(point) -> list[str]:
    """The agents of a moving-rewards grid point: every agent at ``static``, the neoRL agents elsewhere."""
    from experiments.config import agent_kind

    return [a for a in point.cfg.agents
            if point.cfg.priorities == "static" or agent_kind(a) not in PRIORITY_FREE]


def cmd_run(args) -> int:
    """``horde run moving-rewards``: the preset's grid as one sweep, then claim 6's numbers."""
    from experiments.jobs import sweep
    from experiments.config import PRESET_GRIDS, parse_set

    if any(k in ("priorities",) for k in parse_set(args.set_items)):
        raise ValueError(f"{args.experiment} runs every priorities mode: do not --set priorities")
    overrides = {"runs": args.runs, "steps": args.steps, "seed": args.seed,
                 "agents": tuple(a.strip() for a in args.agents.split(",") if a.strip())
                 if args.agents is not None else None}
    base = sweep.build_base(args.experiment, args.config, overrides, args.set_items)
    if base.swap_rewards_at is None or base.swap_rewards_at >= base.steps:
        raise ValueError(f"{args.experiment}: swap_rewards_at={base.swap_rewards_at!r} must be a step "
                         f"inside the run (0 .. {base.steps - 1})")
    grid = [(k, tuple(base.swap_rewards_at if (k == "swap_rewards_at" and v is not None) else v
                      for v in vals)) for k, vals in PRESET_GRIDS[args.experiment]]
    out = Path(args.out or Path("results") / base.name)
    outcome = sweep.run_sweep(base, grid, out, workers=args.workers, address=args.address,
                              checkpoint=args.checkpoint, progress=not args.no_progress,
                              agents_at=agents_at)
    print(f"{base.name}: {outcome.done} runs done, {outcome.skipped} already on disk, "
          f"{len(outcome.failed)} failed, {outcome.seconds:.1f} s -> {outcome.out}")
    from experiments.analysis.report import build_report, load_results, to_json, to_markdown

    fig = figure(load_results([out]), out / f"{FIGURE_STEM}.png")
    print(f"figure: {fig}")
    rep = build_report([out])
    paths = []
    for name, text in (("report.md", to_markdown(rep)), ("report.json", to_json(rep))):
        with store.atomic_path(out / name, suffix=Path(name).suffix) as tmp:
            tmp.write_text(text + "\n")
        paths.append(out / name)
    c6 = next(c for c in rep["claims"] if c["claim"] == 6)
    print("\n".join(screen_claim6(c6)))
    print(f"full report (every test, reward per step after the swap): {', '.join(map(str, paths))} "
          f"(also: horde report {out})")
    return batch.failures_exit(outcome)


def _steps(x: float | None) -> str:
    """A recovery in steps: ``never`` (inf), ``–`` (not estimable), else with thousands separators."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return "never" if x == NEVER else f"{x:,.0f}"


def screen_claim6(c6: dict[str, Any]) -> list[str]:
    """Claim 6 for the screen: its verdict, a table of recoveries (agent x priorities), then each
    test of the claim as ``verdict  test: estimate [95% CI]``, the verdict first."""
    lines = [f"claim 6: {c6['verdict']} ({c6.get('size', '')})", f"  {c6['statement']}"]
    table = c6.get("recovery", {})
    if table:
        width = max([len(a) for a in table] + [len("agent")]) + 2
        lines += ["recovery after the swap, steps: estimate [95% CI] (never: no "
                  f"{RECOVERY_WINDOW:,}-step window reaches {RECOVERY_FRACTION:.0%} of the control's reward)",
                  ("  " + f"{'agent':<{width}}" + "".join(f"{m:<22}" for m in MODES)).rstrip()]
        for a, row in table.items():
            cells = [f"{_steps(row[m][0])} [{_steps(row[m][1])}, {_steps(row[m][2])}]" if m in row else "–"
                     for m in MODES]
            lines.append(("  " + f"{a:<{width}}" + "".join(f"{c:<22}" for c in cells)).rstrip())
        if any(len(row) == 1 for row in table.values()):
            lines.append("  (–: a learner of the reward alone has no priorities; it runs once, as static)")
    tests = [t for t in c6["tests"] if t["verdict"] != "n/a"]
    if tests:
        lines.append("tests of the claim (verdict, test: estimate [95% CI] in steps):")
        vw = max(len(t["verdict"]) for t in tests)
        for t in tests:
            est, (lo, hi) = t["estimate"], t["ci95"]
            lines.append(f"  {t['verdict']:<{vw}}  {t['test']}: {_steps(est)} [{_steps(lo)}, {_steps(hi)}]")
    from experiments.analysis.report import RECOVERY_GOAL, _at_most_verdict

    goal = [f"{a} {_at_most_verdict(row['learned'][1], row['learned'][2], RECOVERY_GOAL)}"
            for a, row in table.items() if "learned" in row]
    if goal:
        lines.append(f"goal, not the claim (learned priorities recover within {RECOVERY_GOAL:,} steps): "
                     + ", ".join(goal))
    return lines


# --------------------------------------------------------------------------- the figure
FIGURE_STEM = "moving-rewards"
MODES = ("static", "oracle", "learned")


def _binned(reward: np.ndarray, start: int, stop: int, width: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(bin centres relative to ``start`` of the range, run-averaged reward per step in each bin,
    the half-width of its 95% t-interval over runs)."""
    from experiments.analysis.stats import t975

    stop = start + (stop - start) // width * width
    per_run = reward[:, start:stop].astype(np.float64).reshape(reward.shape[0], -1, width).mean(axis=2)
    curve = per_run.mean(axis=0)
    r = per_run.shape[0]
    half = (t975(r - 1) * per_run.std(axis=0, ddof=1) / np.sqrt(r) if r > 1
            else np.full_like(curve, np.nan))
    return np.arange(curve.size) * width + width / 2, curve, half


def figure(data: dict[str, Any], path: str | Path, before: int = 15_000, after: int = 30_000,
           zoom: tuple[int, int] = (2_000, 6_000), width: int = 1_000, zoom_width: int = 250) -> Path:
    """Reward per step around the swap, per agent: swapped runs of each priorities mode and controls.

    data: the report's agents (experiments.analysis.report.load_results of a moving-rewards sweep).
    Top row: ``before`` steps before to ``after`` after the swap, bins of ``width`` steps;
    bottom row: the zoom (steps before, after) in bins of ``zoom_width``.
    """
    from experiments.config import agent_kind
    from experiments.views.plots import _pyplot

    plt = _pyplot()
    agents = list(dict.fromkeys(a for a, _, _ in pairs(data)))
    fig, axes = plt.subplots(2, len(agents), figsize=(4.2 * len(agents), 6.4), squeeze=False)
    colours = {"static": "tab:red", "oracle": "tab:green", "learned": "tab:blue"}
    for j, a in enumerate(agents):
        for row, (b, f, w) in enumerate(((before, after, width), (zoom[0], zoom[1], zoom_width))):
            ax = axes[row, j]
            for mode in MODES:
                sw, ctl = data.get(agent_label(a, mode, False)), data.get(agent_label(a, mode, True))
                if sw is None or sw.swap_rewards_at is None:
                    continue
                s = sw.swap_rewards_at
                lo, hi = max(0, s - b), min(sw.steps, s + f)
                x, y, e = _binned(sw.reward, lo, hi, w)
                ax.plot(x + lo - s, y * 1000, color=colours[mode], label=f"{mode}, swapped")
                ax.fill_between(x + lo - s, (y - e) * 1000, (y + e) * 1000, color=colours[mode],
                                alpha=0.15, lw=0)
                if ctl is not None and mode != "oracle":  # oracle's control is static's (same runs)
                    x, y, e = _binned(ctl.reward, lo, hi, w)
                    ax.plot(x + lo - s, y * 1000, color=colours[mode], ls=":", lw=1.2,
                            label=f"{mode}, control (no swap)")
            ax.axvline(0, color="k", lw=0.8)
            ax.axhline(0, color="grey", lw=0.5)
            name = f"{a} (no priorities: red is its run)" if agent_kind(a) in PRIORITY_FREE else a
            ax.set_title(name if row == 0 else f"{a}: {b:,} before to {f:,} after", fontsize=10)
            ax.set_xlabel(f"steps from the swap (one point per {w:,}-step bin)")
            if j == 0:
                ax.set_ylabel(f"reward per 1,000 steps\n(rate in {w:,}-step bins)")
    h, lab = axes[0, 0].get_legend_handles_labels()
    runs = next(iter(data.values())).runs if data else 0
    fig.legend(h, lab, loc="lower center", ncol=5, fontsize=8, frameon=False)
    fig.suptitle(f"Moving rewards: GOOD and BAD swap roles at the vertical line ({runs} runs "
                 "each; bands: 95% CI of the swapped runs' mean)", fontsize=11)
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
