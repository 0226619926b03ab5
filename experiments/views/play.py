"""`horde play`: one agent plays WaterWorld through the Gymnasium door, step by step.

The slow, visible door: every step goes through ``env.step`` and the agent's
``act`` / ``learn`` (which call the very kernels of the fast loop), so what you
watch here is what ``horde run`` computes, step for step, for the same seed.
"""
from __future__ import annotations

import time

from tqdm import tqdm


def play(agent_name: str = "brownian", steps: int = 10_000, seed: int = 0,
         render_mode: str | None = None, grid: int | None = None, progress: bool = True) -> dict:
    """Play ``steps`` steps; returns totals (reward, captures, resets, steps/s).

    ``steps_per_s`` is timed from the second step on (NaN for one step): the first step
    compiles or loads the kernels (seconds on a cold numba cache), which is no speed of
    the door; ``first_step_seconds`` is that step's time.
    """
    from envs.waterworld import WaterWorldEnv
    from horde.agents import AgentConfig, make_agent

    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    oracle = isinstance(agent_name, str) and agent_name.strip().lower() == "oracle"
    config = None if oracle else AgentConfig(name=agent_name)
    env = WaterWorldEnv(render_mode=render_mode, grid=grid)
    if oracle:  # the controller that knows the board, with its default parameters
        from experiments.jobs.oracle_run import make_oracle

        agent = make_oracle(env)
    else:
        agent = make_agent(config, extent=env.params.extent, seed=seed, radius=env.params.radius)
    name = agent.name
    obs, info = env.reset(seed=seed)
    if oracle:
        agent.begin(info)
    total = good = bad = resets = 0
    t0 = t1 = time.perf_counter()
    for t in tqdm(range(steps), disable=not progress, desc=f"play {name}", unit="step"):
        if t == 1:
            t1 = time.perf_counter()
        action = agent.act(obs)
        nxt, reward, terminated, truncated, info = env.step(action)
        agent.learn(obs, action, nxt, info, reward=reward)
        total += reward
        good += info["captured_good"]
        bad += info["captured_bad"]
        resets += info["board_reset"]
        obs = nxt
    end = time.perf_counter()
    env.close()
    return {"agent": name, "steps": steps, "seed": seed, "reward": total, "good": good,
            "bad": bad, "resets": resets, "seconds": end - t0, "first_step_seconds": t1 - t0,
            "steps_per_s": (steps - 1) / (end - t1) if steps > 1 else float("nan")}


def speed_text(steps_per_s: float, where: str) -> str:
    """``"12,345 steps/s <where> (from step 2 on: step 1 compiles the kernels)"``, or why there is none."""
    if steps_per_s != steps_per_s:  # NaN: one step
        return f"no speed {where} from one step (the first step compiles the kernels)"
    return f"{steps_per_s:,.0f} steps/s {where} (from step 2 on: step 1 compiles the kernels)"


def main(args) -> int:
    from experiments.views.display import require_window

    require_window(args.render)
    r = play(args.agent, args.steps, args.seed, args.render, args.grid, progress=not args.quiet)
    print(f"{r['agent']}: {r['steps']:,} steps, seed {r['seed']}: reward {r['reward']:+.0f} "
          f"(GOOD {r['good']}, BAD {r['bad']}, board resets {r['resets']}), "
          + speed_text(r["steps_per_s"], "through env.step"))
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "play", help="play one agent through the Gymnasium env (optionally in a window)",
        description="One agent plays WaterWorld step by step through the Gymnasium door; "
                    "prints the reward, the captures and the speed.")
    p.add_argument("--agent", default="brownian",
                   help="brownian, N<k>, N<k>v<V>, O<m>, O<m>v<V>, a +-joined set such as "
                        "N3+N7+N23+O11, or oracle (the controller that knows the board; "
                        "default brownian)")
    p.add_argument("--steps", type=int, default=10_000, help="steps to play (default 10,000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the game and the agent")
    p.add_argument("--render", choices=["human"], default=None,
                   help="show the board in a matplotlib window (refused where none can open)")
    p.add_argument("--grid", type=int, default=None, help="overlay an N x N place-cell grid")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=main)
