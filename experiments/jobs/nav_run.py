"""One run on a navigation env through its adapter: the horde (or the random policy) learning
for a budget of environment steps, every episode recorded.

The idea: an env that is not ours runs at its own speed (MiniGrid: a few thousand steps per
second, its own Python), so the run is the API door in a plain loop — the adapter fills the
neutral observation (horde.observation), the agent acts on it and learns from the
transition with the very kernels of the fast loop — and everything this module adds is the
episode bookkeeping (experiments.episodes). The env is reset with the run's seed once, at
the start, and then without a seed, so one seed fixes every episode; the agent draws from
``horde.agents.agent_generator(seed)``. A transition is learnt on every step, the last step
of an episode included (its s' is the state the env ended in, read before the reset); no
transition crosses a reset. At the end the trained agent is evaluated (optional): its
greedy policy (epsilon 0, ties broken at random) with learning off, for ``eval_episodes``
episodes of a second env reset with ``seed + EVAL_SEED_OFFSET``.
"""
from __future__ import annotations

import importlib
import time

from experiments.episodes import EpisodeLog, EpisodicResult

EVAL_SEED_OFFSET = 1000


def load_adapter(path: str):
    """The adapter class named ``"package.module:Class"`` (e.g. ``envs.minigrid:MiniGridAdapter``)."""
    module, sep, name = str(path).partition(":")
    if not sep or not module or not name:
        raise ValueError(f"adapter {path!r}: expected 'package.module:Class', e.g. "
                         "'envs.minigrid:MiniGridAdapter'")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"adapter {path!r}: cannot load it ({exc})") from None


def make_env(env_id: str):
    """``gymnasium.make(env_id)``; MiniGrid ids need the package imported first (it registers them)."""
    import gymnasium as gym

    if env_id.startswith("MiniGrid-"):
        import minigrid  # noqa: F401
    try:
        return gym.make(env_id)
    except gym.error.Error as exc:
        raise ValueError(f"env {env_id!r}: {exc}") from None


def play(env, adapter, agent, steps: int | None, episodes: int | None, seed: int | None,
         learn: bool = True) -> tuple[EpisodeLog, int]:
    """Play until ``steps`` steps or ``episodes`` episodes; returns (the episodes, steps of the
    unfinished one). The agent learns from every transition when ``learn``."""
    from horde.observation import Observation

    o = Observation(adapter.num_eois)
    obs, info = env.reset(seed=seed)
    adapter.begin(obs, info, o)
    agent.begin(o)
    log = EpisodeLog()
    ret, length, t = 0.0, 0, 0
    while (steps is None or t < steps) and (episodes is None or len(log) < episodes):
        a = agent.act(o)
        obs, reward, terminated, truncated, info = env.step(adapter.actions[a])
        adapter.after(obs, reward, terminated, truncated, info, o)
        if learn:
            agent.learn(o, a)
        t += 1
        ret += float(reward)
        length += 1
        if terminated or truncated:
            log.add(t, ret, length, adapter.success(reward, terminated, truncated, info))
            ret, length = 0.0, 0
            obs, info = env.reset()
            adapter.begin(obs, info, o)
            agent.begin(o)
        else:
            adapter.observe(obs, o)
    return log, length


def run(env_id: str, adapter_path: str, agent_config, steps: int, seed: int,
        eval_episodes: int = 0, keep_agent: bool = False) -> EpisodicResult:
    """One run of ``agent_config`` (a horde, or ``random``) on ``env_id`` for ``steps`` env steps."""
    from horde.agents import make_agent

    env = make_env(env_id)
    adapter = load_adapter(adapter_path)(env)
    agent = make_agent(agent_config, adapter, seed)
    c0, t0 = time.process_time(), time.perf_counter()
    log, tail = play(env, adapter, agent, steps, None, int(seed))
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    evaluation = EpisodeLog()
    if eval_episodes:
        eval_env = make_env(env_id)
        greedy = agent.greedy() if hasattr(agent, "greedy") else agent
        evaluation, _ = play(eval_env, load_adapter(adapter_path)(eval_env), greedy, None,
                             eval_episodes, int(seed) + EVAL_SEED_OFFSET, learn=False)
    return EpisodicResult(steps=int(steps), episodes=log, tail=tail, seconds=seconds,
                          cpu_seconds=cpu, evaluation=evaluation,
                          agent=agent if keep_agent else None)
