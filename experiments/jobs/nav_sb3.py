"""Stable-Baselines3 PPO on MiniGrid with RL Zoo's hyper-parameters: one run, per-episode records.

The navigation presets' agents ``ppo`` (``view="flat"``) and ``ppo-full`` (``view="full"``) are
this run (experiments.jobs.nav_run dispatches them beside the hordes and the random policy).

The idea: the baseline is PPO as RL Zoo (rl-baselines3-zoo, hyperparams/ppo.yml, the
``minigrid-defaults`` entry) trains it on MiniGrid, and all this module adds is the
measurement around it: every training episode's end, return, length and success
(:mod:`experiments.episodes`), and at the end the greedy evaluation every agent of the
navigation presets gets: the deterministic policy played for ``eval_episodes`` episodes with
the normalisation statistics frozen. (RL Zoo's benchmark samples PPO's actions on MiniGrid,
``rl_zoo3/enjoy.py``; the training episodes are that stochastic policy's record.)
RL Zoo's settings, written out (facts carried over; the code is ours):

- ``minigrid.wrappers.FlatObsWrapper``: the 7 x 7 egocentric view (3 channels) and the
  mission string one-hot encoded, flattened (``view="flat"``). ``view="full"`` puts
  ``FullyObsWrapper`` under it (the whole grid, the agent's cell holding its direction),
  so that PPO sees what the horde's adapter reads from ``env.unwrapped``;
- ``VecNormalize`` of observations and rewards with gamma 0.99, 8 environment copies
  (``DummyVecEnv``), ``MlpPolicy`` (SB3's default 64-64 tanh networks);
- one thing RL Zoo's settings do not say, because the SB3 it ran did not need it: the flat
  observation is declared float32 (``gymnasium.wrappers.DtypeObservation``; its values, small
  integers, are unchanged). ``FlatObsWrapper`` declares a uint8 box, ``VecNormalize`` keeps a
  1-D box's dtype, and since SB3 2.7.1 PPO's rollout buffer stores observations in the declared
  dtype (up to 2.7.0 always float32): without the declaration the normalised observations
  (floats in [-10, 10]) are cast to uint8 in the buffer, negatives wrapping round, and PPO
  learns from numbers it never saw; its success then falls below the random policy's as it
  trains (measured here; a curve like it is reported in rl-baselines3-zoo issue 500);
- n_steps 128 per copy (512 on FourRooms), batch 64, 10 epochs, gae_lambda 0.95,
  gamma 0.99, ent_coef 0, learning rate 2.5e-4, clip 0.2 (constant).

Budgets count environment steps over all 8 copies; learning stops after exactly
``steps`` of them (a multiple of 8). Seeds follow experiments.jobs.sb3: SB3's seed is
one draw from ``horde.agents.agent_generator(seed)``; copy i of the env is reset with
``seed + i`` (SB3's rule); the evaluation env with ``seed + 1000``. torch runs one thread.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from experiments.episodes import EpisodeLog, EpisodicResult

VIEWS = ("flat", "full")
EVAL_SEED_OFFSET = 1000


@dataclass(frozen=True)
class ZooPPO:
    """RL Zoo's PPO hyper-parameters for MiniGrid (hyperparams/ppo.yml, minigrid-defaults)."""

    n_envs: int = 8
    n_steps: int = 128
    batch_size: int = 64
    gae_lambda: float = 0.95
    gamma: float = 0.99
    n_epochs: int = 10
    ent_coef: float = 0.0
    learning_rate: float = 2.5e-4
    clip_range: float = 0.2
    normalize: bool = True


ZOO_BY_ENV = {"MiniGrid-FourRooms-v0": ZooPPO(n_steps=512)}
"""Per-env differences from the defaults (FourRooms: n_steps 512); other envs take the defaults,
as RL Zoo does for every MiniGrid env it lists (it lists no Empty-16x16)."""


def zoo_ppo(env_id: str) -> ZooPPO:
    return ZOO_BY_ENV.get(env_id, ZooPPO())


def make_minigrid(env_id: str, view: str):
    """``gymnasium.make(env_id)`` under RL Zoo's wrapper (``view="flat"``) or the full-grid one,
    its observation declared float32 (see the module docstring: the values are unchanged)."""
    import gymnasium as gym
    import minigrid  # noqa: F401  (registers the MiniGrid ids)
    from gymnasium.wrappers import DtypeObservation
    from minigrid.wrappers import FlatObsWrapper, FullyObsWrapper

    if view not in VIEWS:
        raise ValueError(f"view={view!r}: choose one of {', '.join(VIEWS)}")
    env = gym.make(env_id)
    flat = FlatObsWrapper(FullyObsWrapper(env) if view == "full" else env)
    return env, DtypeObservation(flat, np.float32)


def _recorder_class():
    import gymnasium as gym

    class EpisodeRecorder(gym.Wrapper):
        """Record each episode of this copy into a shared log, counting steps over all copies."""

        def __init__(self, env, log: EpisodeLog, clock: list, budget: int):
            super().__init__(env)
            self.log, self.clock, self.budget = log, clock, budget
            self.ret, self.len = 0.0, 0

        def reset(self, **kwargs):
            self.ret, self.len = 0.0, 0
            return self.env.reset(**kwargs)

        def step(self, action):
            obs, reward, terminated, truncated, info = self.env.step(action)
            if self.clock[0] < self.budget:
                self.clock[0] += 1
                self.ret += float(reward)
                self.len += 1
                if terminated or truncated:
                    self.log.add(self.clock[0], self.ret, self.len, terminated and reward > 0)
            return obs, reward, terminated, truncated, info

    return EpisodeRecorder


def run(env_id: str, view: str, steps: int, seed: int, hp: ZooPPO | None = None,
        eval_episodes: int = 100) -> EpisodicResult:
    """One run of PPO learning ``env_id`` for ``steps`` environment steps; see the module docstring."""
    from experiments.jobs.sb3 import require_sb3, sb3_seed

    hp = hp or zoo_ppo(env_id)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps must be an int >= 1, got {steps!r}")
    if steps % hp.n_envs:
        raise ValueError(f"steps={steps}: must be a multiple of n_envs={hp.n_envs} (steps count "
                         "over all environment copies)")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, got {seed!r}")
    sb3, torch = require_sb3()
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    steps, seed = int(steps), int(seed)
    log, clock = EpisodeLog(), [0]
    recorder = _recorder_class()
    copies = []

    def factory():
        base, wrapped = make_minigrid(env_id, view)
        rec = recorder(wrapped, log, clock, steps)
        copies.append(rec)
        return rec

    class StopAfter(BaseCallback):
        def _on_step(self) -> bool:
            return self.num_timesteps < steps

    c0, t0 = time.process_time(), time.perf_counter()
    venv = DummyVecEnv([factory] * hp.n_envs)
    if hp.normalize:
        venv = VecNormalize(venv, gamma=hp.gamma)
    model = sb3.PPO("MlpPolicy", venv, n_steps=hp.n_steps, batch_size=hp.batch_size,
                    n_epochs=hp.n_epochs, gae_lambda=hp.gae_lambda, gamma=hp.gamma,
                    ent_coef=hp.ent_coef, learning_rate=hp.learning_rate, clip_range=hp.clip_range,
                    seed=sb3_seed(seed), device="cpu", verbose=0)
    venv.seed(seed)  # copy i: seed + i, at the first reset
    model.learn(total_timesteps=steps, callback=StopAfter())
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    if clock[0] != steps:
        raise RuntimeError(f"PPO played {clock[0]} steps, expected {steps}")
    tail = sum(c.len for c in copies)
    if tail != steps - sum(log.length):
        raise RuntimeError(f"episodes ({sum(log.length)} steps) + running ({tail}) != {steps}")
    evaluation = evaluate(model, venv if hp.normalize else None, env_id, view,
                          seed + EVAL_SEED_OFFSET, eval_episodes)
    venv.close()
    return EpisodicResult(steps=steps, episodes=log, tail=tail, seconds=seconds, cpu_seconds=cpu,
                          evaluation=evaluation)


def evaluate(model, normalizer, env_id: str, view: str, seed: int, episodes: int) -> EpisodeLog:
    """The greedy evaluation: the deterministic policy for ``episodes`` episodes, no learning,
    observations normalised with the training statistics (frozen)."""
    log = EpisodeLog()
    if episodes <= 0:
        return log
    _, env = make_minigrid(env_id, view)
    obs, _ = env.reset(seed=seed)
    t = ret = length = 0
    while len(log) < episodes:
        o = obs[None, :].astype(np.float64)
        if normalizer is not None:
            o = normalizer.normalize_obs(o)
        action, _ = model.predict(o, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(int(action[0]))
        t += 1
        ret += float(reward)
        length += 1
        if terminated or truncated:
            log.add(t, ret, length, terminated and reward > 0)
            ret = length = 0
            obs, _ = env.reset()
    env.close()
    return log


def random_run(env_id: str, steps: int, seed: int, eval_episodes: int = 0) -> EpisodicResult:
    """The random policy beside PPO: the navigation presets' ``random`` agent
    (experiments.jobs.nav_run.RandomPolicy: a uniform action of left, right, forward per step,
    drawn from ``horde.agents.agent_generator(seed)``; the env reset with ``seed`` once)."""
    from experiments.jobs.nav_run import run as nav_run

    return nav_run(env_id, "envs.minigrid:MiniGridAdapter", "random", steps, seed, eval_episodes)
