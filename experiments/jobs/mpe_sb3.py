"""Stable-Baselines3 PPO with parameter sharing on an MPE ParallelEnv: one run, per-episode records.

The idea: the route a PettingZoo user takes to SB3 — every agent of the ParallelEnv becomes
one slot of a vector env, so one PPO policy (parameters shared by all agents) acts for each
agent from its own observation and learns from every agent's transitions. SuperSuit's
``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1`` is that route; with SB3 2.9 it
fails when SB3 seeds it (SuperSuit 3.11's vector env has no ``seed``), so
:class:`AgentsVecEnv` is the same thing in a few lines: slot j is
``env.possible_agents[j]``, all slots end their episode together (MPE truncates every
agent at ``max_cycles``), and the env is reset inside ``step_wait`` with the last
observation kept as ``terminal_observation`` (SB3's convention).

PPO runs at SB3's defaults (MlpPolicy 64-64 tanh, n_steps 2048 per slot, batch 64, 10
epochs, gamma 0.99, gae_lambda 0.95, learning rate 3e-4, clip 0.2, no normalisation):
there is no RL Zoo entry for MPE. Budgets are world steps, as for the hordes
(experiments.jobs.mpe_run): ``steps`` world steps are ``steps * n_agents`` of SB3's
timesteps. SB3 learns from whole rollouts of 2,048 world steps, so a budget that is not a
multiple of 2,048 is learnt from up to the next multiple (the presets' 51,200 is 25
rollouts); the episodes recorded are those of the first ``steps`` world steps. Every
training episode is recorded (its end in world steps, the team's return — the sum over
agents of MPE2's rewards —, its length and the adapter's success); then the deterministic
policy plays ``eval_episodes`` episodes on an env reset with ``seed + 1000``. SB3's seed is one draw from
``horde.agents.agent_generator(seed)`` (experiments.jobs.sb3.sb3_seed); the env is reset with
``seed`` once, then without a seed. torch runs one thread.
"""
from __future__ import annotations

import time

import numpy as np

from experiments.episodes import EpisodeLog, EpisodicResult

EVAL_SEED_OFFSET = 1000


def _vec_env_base():
    from stable_baselines3.common.vec_env import VecEnv

    return VecEnv


def make_vec_env(env, seed: int | None = None, log: EpisodeLog | None = None):
    """The ParallelEnv ``env`` as an SB3 VecEnv with one slot per agent (see the module docstring)."""
    VecEnv = _vec_env_base()

    class AgentsVecEnv(VecEnv):
        def __init__(self):
            from envs.mpe import MPEAdapter
            from horde.observation import Observation

            self.env = env
            self.names = list(env.possible_agents)
            a0 = self.names[0]
            super().__init__(len(self.names), env.observation_space(a0), env.action_space(a0))
            self.first_seed = seed
            self.log = log if log is not None else EpisodeLog()
            self.adapter = MPEAdapter(env, a0)  # success, as the hordes' runs count it
            self.o = Observation(self.adapter.num_eois)
            self.t, self.ret, self.length = 0, 0.0, 0
            self._actions = None

        def _stack(self, obs):
            return np.stack([np.asarray(obs[a], dtype=np.float32) for a in self.names])

        def reset(self):
            obs, infos = self.env.reset(seed=self.first_seed)
            self.first_seed = None
            self.adapter.begin(obs[self.names[0]], {}, self.o)
            return self._stack(obs)

        def step_async(self, actions):
            self._actions = actions

        def step_wait(self):
            acts = {a: int(self._actions[j]) for j, a in enumerate(self.names)}
            obs, rew, terms, truncs, _ = self.env.step(acts)
            a0 = self.names[0]
            self.adapter.after(obs[a0], rew[a0], terms[a0], truncs[a0], {}, self.o)
            rewards = np.array([rew[a] for a in self.names], dtype=np.float32)
            self.t += 1
            self.length += 1
            self.ret += float(rewards.sum(dtype=np.float64))
            done = any(bool(terms[a] or truncs[a]) for a in self.names)
            infos = [{} for _ in self.names]
            stacked = self._stack(obs)
            if done:
                self.log.add(self.t, self.ret, self.length,
                             self.adapter.success(rew[a0], terms[a0], truncs[a0], {}))
                self.ret, self.length = 0.0, 0
                for j, a in enumerate(self.names):
                    infos[j]["terminal_observation"] = stacked[j]
                    infos[j]["TimeLimit.truncated"] = bool(truncs[a]) and not bool(terms[a])
                stacked = self.reset()
            return stacked, rewards, np.full(len(self.names), done), infos

        def close(self):
            self.env.close()

        def get_attr(self, attr_name, indices=None):
            return [getattr(self, attr_name) for _ in self._get_indices(indices)]

        def set_attr(self, attr_name, value, indices=None):
            setattr(self, attr_name, value)

        def env_method(self, method_name, *args, indices=None, **kwargs):
            return [getattr(self, method_name)(*args, **kwargs) for _ in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False for _ in self._get_indices(indices)]

        def _get_indices(self, indices):
            if indices is None:
                return range(self.num_envs)
            return [indices] if isinstance(indices, int) else list(indices)

    return AgentsVecEnv()


def evaluate(model, env, episodes: int, seed: int) -> EpisodeLog:
    """The deterministic policy for ``episodes`` episodes on ``env`` (reset with ``seed`` first)."""
    log = EpisodeLog()
    vec = make_vec_env(env, seed, log)
    obs = vec.reset()
    while len(log) < episodes:
        act, _ = model.predict(obs, deterministic=True)
        vec.step_async(act)
        obs, _, _, _ = vec.step_wait()
    return log


def run(env_name: str, steps: int, seed: int, *, max_cycles: int = 25,
        eval_episodes: int = 0) -> EpisodicResult:
    """One PPO run of ``steps`` world steps on the mpe2 env ``env_name`` (module docstring)."""
    from experiments.jobs.mpe_run import make_env
    from experiments.jobs.sb3 import require_sb3, sb3_seed, without_log_files

    sb3, torch = require_sb3()
    torch.set_num_threads(1)
    env = make_env(env_name, max_cycles)
    log = EpisodeLog()
    vec = make_vec_env(env, int(seed), log)
    model = without_log_files(sb3.PPO("MlpPolicy", vec, seed=sb3_seed(int(seed)), verbose=0,
                                      device="cpu"))
    n = vec.num_envs
    c0, t0 = time.process_time(), time.perf_counter()
    model.learn(total_timesteps=int(steps) * n)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    # SB3 collects whole rollouts of n_steps: count only the first `steps` world steps.
    kept = EpisodeLog()
    for e, r, ln, s in zip(log.end, log.ret, log.length, log.success):
        if e <= steps:
            kept.add(e, r, ln, s)
    tail = int(steps) - sum(kept.length)
    evaluation = EpisodeLog()
    if eval_episodes:
        evaluation = evaluate(model, make_env(env_name, max_cycles), int(eval_episodes),
                              int(seed) + EVAL_SEED_OFFSET)
    return EpisodicResult(steps=int(steps), episodes=kept, tail=tail, seconds=seconds,
                          cpu_seconds=cpu, evaluation=evaluation)
