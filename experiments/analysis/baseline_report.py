"""``horde baselines-report``: neoRL agents and baselines side by side — one table, one figure.

It reads results directories only (``OUT/<agent>/run_<i>.npz`` and the
manifest), never runs anything.  A row is one (agent, setting): the setting of
an SB3 agent is recognised from the manifest's ``dqn`` / ``ppo`` group —
``default`` (SB3's defaults), the name of a published tuning of
:data:`experiments.baseline_config.TUNINGS`, or ``custom``; other agents show
their own fields.  Columns: runs, total reward per run with its 95% CI,
GOOD and BAD creeps caught per run (means), CPU-seconds per run (the
``cpu_seconds`` each run file records), and reward per CPU-second (mean total /
mean CPU time), and, when the oracle's runs are among the directories, % of oracle
with its bootstrap 95% CI (experiments.analysis.ceiling; against the oracle row with
the highest mean, runs of the same length only).  The figure draws the accumulated
reward of every agent that is not SB3, plus, per SB3 agent, its defaults and
its best setting, on one axis (and a second panel zoomed on the baselines).
"""
from __future__ import annotations

import argparse
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from experiments import store
from experiments.analysis.ceiling import ORACLE, format_pct, pct_of_oracle
from experiments.baseline_config import GROUPS, TUNINGS
from experiments.config import AGENT_FIELDS, SB3_AGENTS, ExperimentConfig, agent_kind
from experiments.analysis.stats import mean_ci


@dataclass
class Row:
    agent: str
    setting: str
    reward: np.ndarray
    cpu_seconds: np.ndarray
    good: np.ndarray
    bad: np.ndarray

    @property
    def totals(self) -> np.ndarray:
        return self.reward.sum(axis=1, dtype=np.int64)

    @property
    def label(self) -> str:
        return f"{self.agent} ({self.setting})" if self.agent in SB3_AGENTS else self.agent


def setting_of(cfg, agent: str) -> str:
    """The name of the setting ``agent`` ran with in the experiment ``cfg`` (module docstring)."""
    kind = agent_kind(agent)
    if kind in SB3_AGENTS:
        group = getattr(cfg, kind)
        for name, values in TUNINGS[kind].items():
            if group == replace(GROUPS[kind](), **values):
                return name
        return "custom"
    if kind == "mono":
        return ", ".join(f"{k}={v}" for k, v in asdict(cfg.mono).items())
    if kind == ORACLE:  # its defaults, or the fields set away from them
        changed = [f"{k}={v}" for k, v in asdict(cfg.oracle).items()
                   if getattr(GROUPS["oracle"](), k) != v]
        return ", ".join(changed) or "default"
    if kind == "neorl":  # the four fields of the paper's sweep, then any other one set
        others = [f"{k}={getattr(cfg, k)}" for k in AGENT_FIELDS
                  if k not in ("alpha", "gamma", "epsilon", "scale")
                  and getattr(cfg, k) != getattr(ExperimentConfig(), k)]
        return ", ".join([f"alpha={cfg.alpha}, gamma={cfg.gamma}, epsilon={cfg.epsilon}, "
                          f"scale={cfg.scale}"] + others)
    return "-"


def collect(dirs) -> list[Row]:
    """One row per (agent, setting) over the directories; a repeated pair keeps its first directory."""
    rows: dict[tuple[str, str], Row] = {}
    for d in dirs:
        cfg = store.manifest_config(d)
        for agent in store.list_agents(d):
            key = (agent, setting_of(cfg, agent))
            if key in rows:
                continue
            data = store.load_agent(d, agent)
            rows[key] = Row(agent, key[1], data["reward"], data["cpu_seconds"], data["good"], data["bad"])
    return list(rows.values())


def ceiling_row(rows: list[Row]) -> Row | None:
    """The oracle's row with the highest mean total (the ceiling), or None."""
    oracles = [r for r in rows if r.agent == ORACLE]
    return max(oracles, key=lambda r: r.totals.mean()) if oracles else None


def table(rows: list[Row]) -> str:
    """Markdown table of the rows, best mean total first; a % of oracle column with the oracle."""
    top = ceiling_row(rows)
    lines = ["| agent | setting | runs | total reward [95% CI] | GOOD / BAD caught | CPU-s per run "
             "| reward per CPU-s |" + (" % of oracle [95% CI] |" if top else ""),
             "| --- | --- | ---: | ---: | ---: | ---: | ---: |" + (" ---: |" if top else "")]
    for r in sorted(rows, key=lambda r: -r.totals.mean()):
        m, lo, hi = mean_ci(r.totals)
        ci = f"{m:.1f} [{lo:.1f}, {hi:.1f}]" if math.isfinite(lo) else f"{m:.1f} (1 run)"
        cpu = float(np.nanmean(r.cpu_seconds)) if np.isfinite(r.cpu_seconds).any() else math.nan
        per = m / cpu if cpu > 0 else math.nan
        cpu_text = f"{cpu:.3g}" if math.isfinite(cpu) else "n/a"
        per_text = f"{per:,.0f}" if math.isfinite(per) and abs(per) >= 10 else f"{per:.3g}"
        caught = f"{r.good.mean():.0f} / {r.bad.mean():.0f}"
        pct = ""
        if top is not None:
            same = r.reward.shape[1] == top.reward.shape[1]
            pct = f" {format_pct(pct_of_oracle(r.totals, top.totals)) if same else 'n/a (other run length)'} |"
        lines.append(f"| {r.agent} | {r.setting} | {len(r.totals)} | {ci} | {caught} | {cpu_text} | {per_text} |"
                     + pct)
    return "\n".join(lines)


def curves(rows: list[Row]) -> list[Row]:
    """What the figure draws: every agent that is not SB3; per SB3 agent its defaults and best setting."""
    out = [r for r in rows if r.agent not in SB3_AGENTS]
    for kind in SB3_AGENTS:
        mine = [r for r in rows if r.agent == kind]
        if not mine:
            continue
        best = max(mine, key=lambda r: r.totals.mean())
        out += [r for r in mine if r.setting == "default" and r is not best] + [best]
    return out


def figure(rows: list[Row], path: str | Path) -> Path:
    """Accumulated reward (mean over runs, 95% band) of :func:`curves`; full axis and a zoom."""
    from experiments.views.plots import _pyplot, accumulated_curves

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    shown = curves(rows)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    zoom_lo, zoom_hi = 0.0, 0.0
    for i, r in enumerate(shown):
        t, m, lo, hi = accumulated_curves(r.reward)
        c = "black" if r.agent == "brownian" else colours[i % len(colours)]
        ls = "--" if r.agent in SB3_AGENTS else ("-." if agent_kind(r.agent) == "mono" else
                                                 ":" if r.agent == ORACLE else "-")
        for ax in axes:
            ax.plot(t, m, color=c, ls=ls, lw=1.5, label=f"{r.label} ({len(r.totals)} runs)")
            ax.fill_between(t, lo, hi, color=c, alpha=0.18, lw=0)
        if agent_kind(r.agent) not in ("neorl", ORACLE):  # the zoom is on the baselines
            zoom_lo, zoom_hi = min(zoom_lo, float(lo.min())), max(zoom_hi, float(hi.max()))
    for ax in axes:
        ax.axhline(0, color="grey", lw=0.5)
        ax.set_xlabel("time steps")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("accumulated reward")
    axes[0].set_title("neoRL agents and baselines, 150,000 steps")
    pad = 0.1 * (zoom_hi - zoom_lo) or 1.0
    axes[1].set_ylim(zoom_lo - pad, zoom_hi + pad)
    axes[1].set_title("zoom on the baselines")
    axes[0].legend(loc="upper left", fontsize=7)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def cmd_baselines_report(args: argparse.Namespace) -> int:
    for d in args.dirs:
        store.read_manifest(d)  # a clear error for a directory that is not a results directory
    rows = collect(args.dirs)
    if not rows:
        raise ValueError("no runs found in the given directories")
    print(table(rows))
    if args.figure:
        print(f"\nfigure: {figure(rows, args.figure)}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "baselines-report", help="table and figure of neoRL agents against the baselines",
        description="Read results directories (e.g. of `horde run baselines` and of tuning runs), print a\n"
                    "markdown table (agent, setting, total reward with 95% CI, CPU-seconds per run,\n"
                    "reward per CPU-second; % of oracle when the oracle's runs are given) and draw the\n"
                    "accumulated reward on one axis.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dirs", nargs="+", metavar="DIR", help="results directories")
    p.add_argument("--figure", metavar="FILE.png", help="write the figure here")
    p.set_defaults(func=cmd_baselines_report)
