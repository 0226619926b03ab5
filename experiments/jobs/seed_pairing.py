"""Would shared boards narrow the CI of a difference?  A measurement, not a job of the default path.

``python -m experiments.jobs.seed_pairing`` runs two agents (default N7 and N10)
R times each, twice:

(a) as every job does today: run i of agent A is seeded by ``run_seed(S, A, i)``,
    game and agent alike, so two agents never play the same boards;
(b) with the game's generator seeded per (S, i), the same for both agents
    (:func:`shared_game_seed`), and the agent's generator (its random
    tie-breaks) still per (S, A, i): run i of both agents starts on the same
    board and draws the same stream of new creeps.

It prints, for the difference of mean totals, the width of its 95% CI: (a)
unpaired bootstrap (and Welch), (b) paired over run index and, for reference,
unpaired; and the correlation of the two agents' totals over run index.  A
paired CI is narrower than an unpaired one only as far as the two agents'
totals of run i are correlated (width ~ sqrt(1 - rho) for equal variances).
Nothing is written to disk; (b) is the experimental ``game_seed`` of
``experiments.jobs.run.run``, which no job uses.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from experiments.analysis.stats import bootstrap_diff_ci, diff_ci
from experiments.config import build_config
from experiments.seeds import run_seed

GAME_KEY = 0x67616D65  # "game": the entropy word that stands where an agent's key stands in run_seed


def shared_game_seed(experiment_seed: int, run: int) -> int:
    """Seed (0 <= s < 2**63) of the game's generator in run ``run``, the same for every agent."""
    ss = np.random.SeedSequence(entropy=[int(experiment_seed), GAME_KEY], spawn_key=(int(run),))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


EARLY = 10_000  # also measured: the reward of the first 10,000 steps, where the boards weigh most


def totals(agent: str, runs: int, steps: int, seed: int, shared: bool,
           experiment: str = "multi-res") -> tuple[np.ndarray, np.ndarray]:
    """(total reward, reward of the first EARLY steps) of runs 0..runs-1 of ``agent``;
    ``shared``: the game seeded by (seed, i) only."""
    from experiments.jobs.run import run

    rc = build_config(experiment, None, {"seed": seed}, []).run_config(agent)
    params, cfg = rc.game_params(), rc.agent_config()
    out, early = np.empty(runs), np.empty(runs)
    for i in range(runs):
        s = run_seed(seed, agent, i)
        r = run(params, cfg, steps, s, game_seed=shared_game_seed(seed, i) if shared else None)
        out[i] = float(r.reward.sum(dtype=np.int64))
        early[i] = float(r.reward[:EARLY].sum(dtype=np.int64))
    return out, early


def measure(a: str = "N7", b: str = "N10", runs: int = 100, steps: int = 150_000, seed: int = 0) -> dict:
    """The widths of the 95% CI of mean total(a) - mean total(b) under (a) today's seeds, (b) shared boards."""
    t0, c0 = time.perf_counter(), time.process_time()
    today = {x: totals(x, runs, steps, seed, False) for x in (a, b)}
    shared = {x: totals(x, runs, steps, seed, True) for x in (a, b)}
    res = {"agents": [a, b], "runs": runs, "steps": steps, "seed": seed}
    for key, tt in (("today", today), ("shared", shared)):
        x, y = tt[a][0], tt[b][0]
        d, ulo, uhi = bootstrap_diff_ci(x, y)
        _, wlo, whi = diff_ci(x, y)
        _, plo, phi = bootstrap_diff_ci(x, y, paired=True)
        rho = float(np.corrcoef(x, y)[0, 1])
        ex, ey = tt[a][1], tt[b][1]
        _, elo, ehi = bootstrap_diff_ci(ex, ey)
        _, eplo, ephi = bootstrap_diff_ci(ex, ey, paired=True)
        res[key] = {"mean": [float(x.mean()), float(y.mean())], "diff": d, "unpaired_ci": [ulo, uhi],
                    "welch_ci": [wlo, whi], "paired_ci": [plo, phi], "corr": rho,
                    "early_corr": float(np.corrcoef(ex, ey)[0, 1]), "early_unpaired_ci": [elo, ehi],
                    "early_paired_ci": [eplo, ephi]}
    wa = res["today"]["unpaired_ci"][1] - res["today"]["unpaired_ci"][0]
    wb = res["shared"]["paired_ci"][1] - res["shared"]["paired_ci"][0]
    res["width_today_unpaired"], res["width_shared_paired"] = wa, wb
    res["narrowing"] = 1 - wb / wa
    res["wall_seconds"], res["cpu_seconds"] = time.perf_counter() - t0, time.process_time() - c0
    return res


def report(res: dict) -> str:
    a, b = res["agents"]
    lines = [f"difference of mean totals {a} - {b}, {res['runs']} runs x {res['steps']:,} steps each, "
             f"experiment seed {res['seed']}"]
    for key, what in (("today", "(a) today: game and agent seeded by (S, A, i), different boards"),
                      ("shared", "(b) game seeded by (S, i), shared; agent by (S, A, i)")):
        r = res[key]
        lines += [what,
                  f"    means {r['mean'][0]:.1f} and {r['mean'][1]:.1f}; difference {r['diff']:.1f}; "
                  f"correlation over run index {r['corr']:+.3f}",
                  f"    unpaired bootstrap {r['unpaired_ci'][0]:.1f} .. {r['unpaired_ci'][1]:.1f} "
                  f"(width {r['unpaired_ci'][1] - r['unpaired_ci'][0]:.1f}); Welch width "
                  f"{r['welch_ci'][1] - r['welch_ci'][0]:.1f}; paired bootstrap {r['paired_ci'][0]:.1f} .. "
                  f"{r['paired_ci'][1]:.1f} (width {r['paired_ci'][1] - r['paired_ci'][0]:.1f})",
                  f"    reward of the first {EARLY:,} steps: correlation {r['early_corr']:+.3f}; CI width of the "
                  f"difference unpaired {r['early_unpaired_ci'][1] - r['early_unpaired_ci'][0]:.1f}, paired "
                  f"{r['early_paired_ci'][1] - r['early_paired_ci'][0]:.1f}"]
    lines.append(f"width (b) paired / (a) unpaired: {res['width_shared_paired']:.1f} / "
                 f"{res['width_today_unpaired']:.1f}: narrower by {100 * res['narrowing']:.1f}% "
                 f"(adoption threshold: 20%)")
    lines.append(f"wall {res['wall_seconds']:.0f} s, CPU {res['cpu_seconds']:.0f} s")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m experiments.jobs.seed_pairing", description=__doc__.split("\n\n")[0])
    p.add_argument("--agents", default="N7,N10", metavar="A,B", help="the two agents (default N7,N10)")
    p.add_argument("--runs", type=int, default=100, help="runs per agent and scheme (default 100)")
    p.add_argument("--steps", type=int, default=150_000, help="steps per run (default 150000)")
    p.add_argument("--seed", type=int, default=0, help="experiment seed (default 0)")
    args = p.parse_args(argv)
    names = [x.strip() for x in args.agents.split(",") if x.strip()]
    if len(names) != 2:
        p.error(f"--agents {args.agents!r}: give exactly two agents, e.g. N7,N10")
    if args.runs < 2:
        p.error(f"--runs {args.runs}: need at least 2 runs for an interval")
    try:
        print(report(measure(*names, runs=args.runs, steps=args.steps, seed=args.seed)))
    except ValueError as exc:
        print(f"seed_pairing: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
