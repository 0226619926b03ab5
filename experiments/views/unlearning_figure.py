"""The figure of ``horde diagnose``: what changes, block by block, as a long run unlearns.

Reads the per-block statistics that ``experiments.jobs.unlearning`` wrote
(``OUT/<agent>/run_<i>.diag.npz``) for one or more settings of one agent and draws,
per 150,000-step block (mean over the diagnosed runs, a band from the lowest to the
highest run): the reward, the share of steps the body ends at a wall (solid) and in
a corner (dashed), the share of the decisions taken at a wall that thrust into it,
and how far the first map's values reach from their targets
(``experiments.jobs.unlearning.reach``: the mean value n − 1 cells or more from the
target over the mean one cell from it).
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

PANELS = (("reward", "reward per block"),
          ("wall", "share of steps at a wall (solid)\nor in a corner (dashed)"),
          ("into_wall", "share of the decisions at a wall\nthat thrust into it"),
          ("reach", "reach of the values: far / near\n(first map, block's end)"))


def _series(out, agent):
    from experiments.jobs.unlearning import load_diagnostics

    runs = load_diagnostics(out, agent)
    return {k: np.array([r[k] for r in runs]) for k in runs[0]}, len(runs)


def plot_diagnostics(out: str | Path, agents: str | None = None,
                     series: Sequence[tuple[str, str | Path, str]] | None = None,
                     path: str | Path | None = None, title: str = "") -> list[Path]:
    """Draw the figure; return the PNG and PDF written.

    series: (label, results directory, agent) per curve; default: every agent of ``out``
    (or the comma-separated ``agents``) as diagnosed there. path: the file stem
    (default ``OUT/figures/diagnose``).
    """
    from experiments import store
    from experiments.views.plots import _pyplot, _save

    out = Path(out)
    if series is None:
        names = agents.split(",") if agents else store.list_agents(out)
        series = [(a, out, a) for a in names]
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(PANELS), figsize=(14, 3.6), layout="constrained")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for c, (label, d, agent) in enumerate(series):
        s, n = _series(d, agent)
        colour = colours[c % len(colours)]
        for ax, (key, ylabel) in zip(axes, PANELS):
            v = s[key]
            j = np.arange(1, v.shape[1] + 1)
            ax.plot(j, v.mean(axis=0), color=colour, lw=1.5, marker="o", ms=3,
                    label=f"{label} ({n} runs)" if key == "reward" else None)
            ax.fill_between(j, v.min(axis=0), v.max(axis=0), color=colour, alpha=0.15, lw=0)
            if key == "wall":
                ax.plot(j, s["corner"].mean(axis=0), color=colour, lw=1.2, ls="--")
            ax.set_ylabel(ylabel, fontsize=8)
    for ax in axes:
        ax.set_xlabel("block of 150,000 steps")
        ax.grid(alpha=0.3)
        ax.set_ylim(bottom=0)
    axes[1].set_ylim(0, 1)
    axes[2].set_ylim(0, 1)
    axes[3].set_ylim(0, None)
    fig.legend(loc="outside lower center", ncol=min(4, len(series)), fontsize=8, frameon=False)
    if title:
        fig.suptitle(title, fontsize=10)
    stem = Path(path) if path else out / "figures" / "diagnose"
    return _save(fig, stem.parent, stem.name)
