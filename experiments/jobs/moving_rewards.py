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

The reading half (labels, pairs, the sweeps on disk: ``experiments.analysis.moving``), the
figure (``experiments.views.moving_figure``) and recovery are defined below the job and
re-exported here. Recovery (``experiments.analysis.recovery``): on the curves averaged
over runs, the first t >= 0 such that the swapped agent's mean reward over
``[swap + t, swap + t + W)`` (W = ``RECOVERY_WINDOW``) is at least ``RECOVERY_FRACTION``
of the control's over the same window; ``inf`` ("never") if no such window fits in the run.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from experiments import store
from experiments.jobs import batch

from experiments.analysis.moving import (CONTROL, PRIORITY_FREE, REWARD_LEARNERS,  # noqa: F401
                                         agent_label, find_moving, is_moving_sweep, load_moving,
                                         pairs, parse_label)
from experiments.analysis.recovery import (CI_STEP, NEVER, RECOVERY_FRACTION,  # noqa: F401
                                           RECOVERY_WINDOW, recovery, recovery_ci)
from experiments.views.moving_figure import FIGURE_STEM, MODES, figure  # noqa: F401


# --------------------------------------------------------------------------- the job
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
