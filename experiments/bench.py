"""`horde bench`: steps per second of the game, the agents and the API doors.

Each benchmark returns one record ``{"agent", "steps", "seconds", "steps_per_s",
"peak_rss_mb"}`` (``agent`` names what was timed: ``game`` / ``game:env.step`` for
the game alone, an agent name such as ``N3+N7+N23`` for game + learners + arbiter).
Every timing follows a warm-up that compiles (numba caches to disk, but the first
call in a process still loads and links): the figures are steady-state speeds of
one core. Benchmarks are measurements, not tests: goals are printed beside them.
"""
from __future__ import annotations

import json
import resource
import sys
import time

import numpy as np

GOALS = {"game": 5_000_000, "game:env.step": 50_000}
"""Steps/s goals on the 2-core reference machine (issues 2-5), printed beside results."""


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, in MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def record(agent: str, steps: int, seconds: float) -> dict:
    return {"agent": agent, "steps": int(steps), "seconds": round(seconds, 6),
            "steps_per_s": round(steps / seconds, 1) if seconds > 0 else float("inf"),
            "peak_rss_mb": round(peak_rss_mb(), 1)}


def bench_game(steps: int = 5_000_000, seed: int = 0) -> dict:
    """The compiled game alone, one board under uniformly random thrusts."""
    from envs.waterworld import GameParams, WaterWorldState, play_random

    p = GameParams()
    kp = p.kernel_params()
    rng = np.random.default_rng(seed)
    state = WaterWorldState.dealt(p, rng)
    play_random(kp, state.player, state.creeps, 1000, rng, p.num_actions)  # warm-up
    t0 = time.perf_counter()
    play_random(kp, state.player, state.creeps, steps, rng, p.num_actions)
    return record("game", steps, time.perf_counter() - t0)


def bench_game_env(steps: int = 200_000, seed: int = 0) -> dict:
    """The game through the Gymnasium door, ``env.step()`` per step (unwrapped env)."""
    from envs.waterworld import WaterWorldEnv

    env = WaterWorldEnv()
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(0, 4, size=steps).tolist()
    for a in actions[:1000]:  # warm-up
        env.step(a)
    step = env.step
    t0 = time.perf_counter()
    for a in actions:
        step(a)
    return record("game:env.step", steps, time.perf_counter() - t0)


def run_benchmarks(args) -> list[dict]:
    results = []
    if args.steps is None:
        results.append(bench_game())
        results.append(bench_game_env())
    else:
        results.append(bench_game(args.steps))
        results.append(bench_game_env(min(args.steps, 1_000_000)))
    return results


def format_table(results: list[dict]) -> str:
    lines = [f"{'what':<22}{'steps':>11}{'seconds':>10}{'steps/s':>14}{'goal':>12}{'peak RSS MiB':>14}"]
    for r in results:
        goal = GOALS.get(r["agent"])
        lines.append(f"{r['agent']:<22}{r['steps']:>11,}{r['seconds']:>10.3f}"
                     f"{r['steps_per_s']:>14,.0f}{(f'{goal:,}' if goal else '-'):>12}"
                     f"{r['peak_rss_mb']:>14.0f}")
    lines.append("(one core, after a compile warm-up)")
    return "\n".join(lines)


def main(args) -> int:
    results = run_benchmarks(args)
    if args.json:
        json.dump(results, sys.stdout, indent=1)
        print()
    else:
        print(format_table(results))
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "bench", help="measure steps/s of the game, the agents and the API doors",
        description="Time the compiled game, the Gymnasium door and (per agent) game + "
                    "learners + arbiter, each after a compile warm-up, on one core.")
    p.add_argument("--json", action="store_true", help="print a JSON list of records")
    p.add_argument("--steps", type=int, default=None,
                   help="steps per benchmark (default: a size per benchmark)")
    p.set_defaults(func=main)
