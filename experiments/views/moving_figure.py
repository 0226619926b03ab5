"""The moving-rewards figure: reward per step around the swap, swapped runs beside controls.

Reads what ``horde run moving-rewards`` wrote (through ``experiments.analysis.report.load_results``
and the labels of ``experiments.analysis.moving``) and draws it; ``horde plot`` and the job call it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from experiments.analysis.moving import PRIORITY_FREE, agent_label, pairs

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
