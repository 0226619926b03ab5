"""Moving-rewards results as the analysis reads them: labels, pairs and the sweeps on disk.

A moving-rewards experiment (``horde run moving-rewards``, ``experiments.jobs.moving_rewards``)
is a sweep over ``priorities`` x ``swap_rewards_at``; the report (claim 6) and the
figures read its points as agents named ``<agent> (<priorities>)`` (rewards swapped) and
``<agent> (<priorities>, control)`` (no swap). Recovery after the swap is
``experiments.analysis.recovery``. Here, below the job, so that the analysis and the
views read what the job wrote without importing the job.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable

import numpy as np

from experiments import store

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


REWARD_LEARNERS = ("mono", "dqn", "ppo")
"""Agent kinds (experiments.config.agent_kind) that learn from the reward alone: claim 6
compares learned priorities with them (experiments.analysis.report)."""
PRIORITY_FREE = ("brownian", *REWARD_LEARNERS)
"""Agent kinds without priorities: they run once per swap setting, at ``priorities=static``,
and the report names them ``mono-N7 (static)`` etc."""
