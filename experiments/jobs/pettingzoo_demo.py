"""`horde pettingzoo`: the horde plays WaterWorld through the PettingZoo env, dicts only.

A runnable example of the multi-agent door and its benchmark. The env
(``horde/waterworld_horde-v0``) has ``arbiter_0`` plus one agent per place-cell
learner; :class:`experiments.jobs.pettingzoo_policy.HordePolicy` answers every agent from
its own observation, reward and info. With ``--check`` the reward trace is compared
with the fast loop's (``experiments.jobs.run.run``) for the same seed: they are identical.
``bench_pettingzoo`` times env + policy through the dict API (a ``horde bench``
record).

    python -m experiments.jobs.pettingzoo_demo --steps 5000 --seed 0 --check
    horde pettingzoo --render human --grid 7
"""
from __future__ import annotations

import argparse
import time

import numpy as np


def _make(agent: str, seed, render_mode=None, grid=None, max_cycles=None):
    import envs  # noqa: F401  (registers the env)
    import pettingzoo
    from horde.agents import AgentConfig

    from experiments.jobs.pettingzoo_policy import HordePolicy

    config = AgentConfig(name=agent)
    if config.is_brownian:
        raise ValueError("the PettingZoo horde needs maps: an agent such as N7 or N3+N7+N23")
    env = pettingzoo.make("parallel", "horde/waterworld_horde-v0", maps=config.name,
                          velocity_max=config.velocity_max, render_mode=render_mode,
                          render_grid=grid, max_cycles=max_cycles)
    return env, HordePolicy(env, config, seed=seed)


def demo(agent: str = "N3+N7+N23", steps: int = 5_000, seed: int = 0,
         render_mode: str | None = None, grid: int | None = None, check: bool = False,
         progress: bool = True) -> dict:
    """Play ``steps`` steps through the dicts; returns totals and, with check, the comparison."""
    from tqdm import tqdm

    from experiments.jobs.pettingzoo_policy import ARBITER

    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps must be an int >= 1, got {steps!r}")
    env, policy = _make(agent, seed, render_mode, grid, max_cycles=steps)
    observations, infos = env.reset(seed=seed)
    policy.reset(observations, infos)
    trace = np.zeros(steps, dtype=np.float64)
    good = bad = resets = 0
    paid = np.zeros(len(env.resolutions), dtype=np.float64)  # learner rewards, per map
    offsets = env.mapset.offsets[:-1]
    t0 = t1 = time.perf_counter()
    for t in tqdm(range(steps), disable=not progress, desc=f"pettingzoo {policy.config.name}",
                  unit="step"):
        if t == 1:  # speed from the 2nd step on: the first compiles or loads the kernels
            t1 = time.perf_counter()
        actions = policy.act(observations)
        env.unwrapped.render_arrow = policy.arrow  # drawn only when rendering
        observations, rewards, terminations, truncations, infos = env.step(actions)
        policy.learn(observations, rewards, infos)
        body = infos[ARBITER]
        trace[t] = rewards[ARBITER]
        good += body["captured_good"]
        bad += body["captured_bad"]
        resets += body["board_reset"]
        paid += np.add.reduceat(np.fromiter(map(rewards.__getitem__, env.learner_names),
                                            np.float64, len(env.learner_names)), offsets)
    end = time.perf_counter()
    env.close()
    out = {"agent": policy.config.name, "agents": len(env.possible_agents), "steps": steps,
           "seed": seed, "reward": float(trace.sum()), "good": good, "bad": bad,
           "resets": resets, "seconds": end - t0, "first_step_seconds": t1 - t0,
           "steps_per_s": (steps - 1) / (end - t1) if steps > 1 else float("nan"),
           "learner_rewards": {sp.name: int(paid[m]) for m, sp in enumerate(env.specs)}}
    if check:
        from envs.waterworld import GameParams

        from experiments.jobs.run import run

        fast = run(GameParams(), policy.config, steps, seed)
        out["fast_loop_reward"] = float(fast.reward.sum())
        out["identical_to_fast_loop"] = bool(np.array_equal(trace, fast.reward))
    return out


def bench_pettingzoo(steps: int = 20_000, seed: int = 0, agent: str = "N3+N7+N23") -> dict:
    """Env + horde policy through PettingZoo's dict API (588 agents by default), steps/s.

    A ``horde bench`` record (``experiments.jobs.bench.record``) with agent
    ``"<agent>:pettingzoo"``; a 300-step warm-up compiles / loads the kernels first.
    """
    from experiments.jobs.bench import record
    from experiments.jobs.pettingzoo_policy import play

    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps must be an int >= 1, got {steps!r}")
    env, policy = _make(agent, seed)
    play(env, policy, 300, seed=seed)  # warm-up: compile or load every kernel
    # a fresh agent, timed learning from scratch; max_cycles = steps, else the env's default
    # (150,000) would truncate a longer benchmark
    env, policy = _make(agent, seed, max_cycles=steps)
    t0 = time.perf_counter()
    trace = play(env, policy, steps, seed=seed)
    seconds = time.perf_counter() - t0
    assert trace.size == steps
    return record(f"{policy.config.name}:pettingzoo", steps, seconds)


def main(args) -> int:
    from experiments.views.display import require_window
    from experiments.views.play import speed_text

    require_window(args.render)
    if args.bench:
        r = bench_pettingzoo(args.steps, args.seed, args.agent)
        print(f"{r['agent']}: {r['steps']:,} steps in {r['seconds']:.2f} s = "
              f"{r['steps_per_s']:,.0f} steps/s through the dict API "
              f"(peak RSS {r['peak_rss_mb']:.0f} MiB)")
        return 0
    r = demo(args.agent, args.steps, args.seed, args.render, args.grid, args.check,
             progress=not args.quiet)
    print(f"{r['agent']} through PettingZoo ({r['agents']} agents): {r['steps']:,} steps, "
          f"seed {r['seed']}: reward {r['reward']:+.0f} (GOOD {r['good']}, BAD {r['bad']}, "
          f"board resets {r['resets']}), " + speed_text(r["steps_per_s"], "through the dicts"))
    print("learner rewards per map (per step one per stream: 1 for a place map, one per creep "
          "for an object-vector map; none on a dead board): " + ", ".join(f"{k} {v:,}" for k, v in r["learner_rewards"].items()))
    if args.check:
        same = "identical to" if r["identical_to_fast_loop"] else "DIFFERENT from"
        print(f"reward trace {same} the fast loop's (reward {r['fast_loop_reward']:+.0f})")
        return 0 if r["identical_to_fast_loop"] else 1
    return 0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--agent", default="N3+N7+N23",
                   help="N<k>, N<k>v<V>, O<m>, O<m>v<V> or a +-joined set of maps "
                        "(default N3+N7+N23: 588 agents)")
    p.add_argument("--steps", type=int, default=5_000, help="steps to play (default 5,000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the game and the agent")
    p.add_argument("--render", choices=["human"], default=None,
                   help="show the board, the grid and the Q_tot arrow in a window (refused where "
                        "none can open)")
    p.add_argument("--grid", type=int, default=None, help="overlay an N x N place-cell grid")
    p.add_argument("--check", action="store_true",
                   help="compare the reward trace with the fast loop's (exit 1 if different)")
    p.add_argument("--bench", action="store_true",
                   help="time env + policy through the dict API instead (after a warm-up)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def register(sub) -> None:
    p = sub.add_parser(
        "pettingzoo", help="the horde plays through the PettingZoo env (every learner an agent)",
        description="The horde plays WaterWorld through horde/waterworld_horde-v0, every "
                    "learner an agent reading its own observation and reward; prints the "
                    "totals, optionally checks the trace against the fast loop.")
    add_arguments(p)
    p.set_defaults(func=main)


if __name__ == "__main__":  # pragma: no cover
    import sys

    parser = argparse.ArgumentParser(prog="python -m experiments.jobs.pettingzoo_demo",
                                     description=__doc__.splitlines()[0])
    add_arguments(parser)
    sys.exit(main(parser.parse_args()))
