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
import os
import resource
import subprocess
import sys
import time

import numpy as np

GOALS = {"game": 5_000_000, "game:env.step": 50_000,
         "N3+N7+N23": 500_000, "N23": 500_000, "N7": 3_000_000, "N90": 25_000,
         "N3+N7+N23:pettingzoo": 3_000, "N7v3": 3_000_000, "N23v3": 500_000,
         "O11": 1_500_000, "O11v5": 1_500_000, "N3+N7+N23+O11": 1_000_000}
"""Steps/s goals on the 2-core reference machine (issues 2-5, 10, 11), printed beside results."""

RSS_GOALS_MB = {"N90": 1.3 * 1000**3 / 2**20}
"""Peak resident memory goals (issue 3: N90 <= 1.3 GB), printed beside results."""

DEFAULT_AGENTS = ("brownian", "N7", "N23", "N3+N7+N23", "N90", "N7v3", "N23v3", "N3+N7v3+N23",
                  "O11", "O11v5", "N3+N7+N23+O11")
"""Agents timed when ``--agents`` is not given: the ones with goals, and the control."""

AGENT_STEPS = 150_000
"""Default steps of an agent benchmark: one run at the paper's setting."""

AGENT_WARMUP_STEPS = 2_000
"""Steps of the warm-up run before an agent's timed run (compiles or loads the loop;
short, so that its tables add next to nothing to the peak RSS)."""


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


def bench_agent(name: str, steps: int = AGENT_STEPS, seed: int = 0) -> dict:
    """Game + every learner + arbiter: one fast-door run (experiments.jobs.run) of ``name``.

    Run in a fresh process (see :func:`bench_agent_in_child`), so that the peak
    RSS is this agent's alone. A short warm-up run first compiles / loads the loop.
    """
    from envs.waterworld import GameParams
    from experiments.jobs.run import run
    from horde.agents import AgentConfig

    config = AgentConfig(name=name)
    run(GameParams(), config, min(steps, AGENT_WARMUP_STEPS), seed)  # warm-up
    result = run(GameParams(), config, steps, seed)
    return record(config.name, steps, result.seconds)


def bench_agent_in_child(name: str, steps: int = AGENT_STEPS) -> dict:
    """bench_agent in a fresh Python process: its own peak RSS, nothing left from others."""
    from horde.agents import AgentConfig

    name = AgentConfig(name=name).name  # a bad name is a ValueError here, not in the child
    env = dict(os.environ, NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    proc = subprocess.run([sys.executable, "-m", "experiments.jobs.bench", "--child", name, str(steps)],
                          capture_output=True, text=True, env=env)
    lines = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or not lines:
        tail = "\n".join(proc.stderr.strip().splitlines()[-5:])
        raise RuntimeError(f"benchmark of {name} failed (exit {proc.returncode}): {tail}")
    return json.loads(lines[-1])


def parse_agents(text: str) -> list[str]:
    """``"N7,N3+N7+N23"`` -> ["N7", "N3+N7+N23"], each checked as an agent name; ``"none"`` -> []."""
    from horde.agents import AgentConfig

    if text.strip().lower() == "none":
        return []
    names = [a.strip() for a in text.split(",") if a.strip()]
    if not names:
        raise ValueError(f"--agents: no agent names in {text!r} (give 'none' for no agent rows)")
    return [AgentConfig(name=a).name for a in names]


def bench_pettingzoo_door(steps: int | None = None) -> dict:
    """N3+N7+N23 through PettingZoo's dicts (588 agents): env + horde policy per step."""
    from experiments.jobs.pettingzoo_demo import bench_pettingzoo

    return bench_pettingzoo(steps=min(steps, 200_000) if steps else 20_000)


def run_benchmarks(args) -> list[dict]:
    if args.steps is not None and args.steps < 1:
        raise ValueError(f"--steps must be >= 1, got {args.steps}")
    results = []
    text = getattr(args, "agents", None)
    agents = DEFAULT_AGENTS if text is None else parse_agents(text)  # names checked before any timing
    doors = not getattr(args, "no_game", False)
    if not doors and not agents:
        raise ValueError("--agents none with --no-game: nothing to time")
    if doors:  # the game alone and through the Gymnasium and PettingZoo doors
        if args.steps is None:
            results.append(bench_game())
            results.append(bench_game_env())
        else:
            results.append(bench_game(args.steps))
            results.append(bench_game_env(min(args.steps, 1_000_000)))
        results.append(bench_pettingzoo_door(args.steps))
    for name in agents:
        results.append(bench_agent_in_child(name, args.steps or AGENT_STEPS))
    return results


def format_table(results: list[dict]) -> str:
    lines = [f"{'what':<22}{'steps':>11}{'seconds':>10}{'steps/s':>14}{'goal':>12}{'peak RSS MiB':>14}"]
    for r in results:
        goal = GOALS.get(r["agent"])
        lines.append(f"{r['agent']:<22}{r['steps']:>11,}{r['seconds']:>10.3f}"
                     f"{r['steps_per_s']:>14,.0f}{(f'{goal:,}' if goal else '-'):>12}"
                     f"{r['peak_rss_mb']:>14.0f}")
    for r in results:
        rss_goal = RSS_GOALS_MB.get(r["agent"])
        if rss_goal:
            lines.append(f"{r['agent']}: peak RSS {r['peak_rss_mb']:,.0f} MiB, goal <= {rss_goal:,.0f} MiB")
    lines.append("(one core, after a compile warm-up; each agent in a fresh process, "
                 "so its peak RSS is its own)")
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
        description="Time the compiled game, the Gymnasium and PettingZoo doors and (per agent) "
                    "game + learners + arbiter, each after a compile warm-up, on one core.",
        epilog="Rows: the game, game:env.step and N3+N7+N23:pettingzoo (drop them with --no-game), "
               "then one row per agent of --agents (none: no agent rows). So `horde bench --agents "
               "none` times the game and its doors alone, without the 1 GB N90; `horde bench "
               "--agents N7 --no-game` times N7 alone.")
    p.add_argument("--json", action="store_true", help="print a JSON list of records")
    p.add_argument("--steps", type=int, default=None,
                   help="steps per benchmark (default: a size per benchmark; agents: "
                        f"{AGENT_STEPS:,}, one paper run)")
    p.add_argument("--agents", default=None, metavar="A,B",
                   help="the agents to time (comma-separated: brownian, N7, N3+N7+N23, ...; "
                        f"'none' for no agent rows); default: {', '.join(DEFAULT_AGENTS)}")
    p.add_argument("--no-game", action="store_true",
                   help="leave out the rows of the game alone and of its env doors")
    p.set_defaults(func=main)


def _child_main(argv: list[str]) -> int:
    """``python -m experiments.jobs.bench --child NAME STEPS``: one agent, one JSON line."""
    name, steps = argv[0], int(argv[1])
    print(json.dumps(bench_agent(name, steps)))
    return 0


if __name__ == "__main__":
    if len(sys.argv) >= 2 and sys.argv[1] == "--child":
        sys.exit(_child_main(sys.argv[2:]))
    sys.exit("usage: horde bench [--json] [--agents A,B|none] [--no-game] [--steps T]")
