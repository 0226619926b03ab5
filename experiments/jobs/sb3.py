"""Stable-Baselines3 DQN and PPO on ``horde/WaterWorld-v0``: one run, the same measure as neoRL's.

The idea: the baseline is SB3 as its users run it — ``MlpPolicy``, one
environment, the library's own training loop — and everything this module
adds is the measurement around it, so a run of ``dqn`` or ``ppo`` gives the
same :class:`experiments.jobs.run.RunResult` (the int8 reward of every step, GOOD /
BAD captures, boards dealt anew) as a run of a neoRL agent, on the same game:
the paper's setting, continuing play (the board is dealt anew, the episode
never ends), 150,000 environment steps of learning.  Three wrappers, applied
in this order around :class:`envs.waterworld.WaterWorldEnv`:

* :class:`RewardRecorder` writes each step's reward and captures into arrays
  while SB3 learns (SB3's own episode statistics stay empty in continuing play);
* :class:`ScaledObservation` maps the observation to about [−1, 1], as SB3
  users scale inputs: positions affinely from their ranges (the player's
  ``[0, W − 2r]``, a creep's ``[r, W − r]``) onto [−1, 1], velocities divided by
  10 v0 (random play stays within ±1; the bound PLE allows is 40 v0), kinds as
  they are (±1).  float32, as SB3's networks take it;
* a callback stops learning after exactly ``steps`` environment steps (SB3
  would otherwise finish its last rollout or training phase).

Seeds follow experiments.jobs.run: the game's generator is ``Generator(PCG64(seed))``
(``env.reset(seed=seed)``); SB3's seed (python, numpy's global state, torch,
the action space) is one draw from ``horde.agents.agent_generator(seed)``.
SB3 reads numpy's global generator for ε-greedy exploration; a Ray task runs
one run at a time, so results still depend on the seed only.  torch runs on
the CPU with one thread (``torch.set_num_threads(1)``): a Ray task is one CPU.
stable_baselines3 and torch are imported only when a run starts: they are the
optional extra ``pip install -e ".[baselines]"``.
"""
from __future__ import annotations

import time

import numpy as np

from envs.waterworld.params import GameParams
from experiments.baseline_config import DQNParams, PPOParams, parse_net_arch

VELOCITY_SCALE_V0 = 10.0
"""Velocities are divided by 10 v0 (v0 = W / 4 pixels per second, one thrust)."""


def require_sb3():
    """Import and return (stable_baselines3, torch); ImportError saying how to install them."""
    try:
        import stable_baselines3
        import torch
    except ImportError as exc:
        raise ImportError(f"the dqn / ppo baselines need Stable-Baselines3 and PyTorch ({exc}); "
                          f"install them with: pip install -e \".[baselines]\"") from None
    return stable_baselines3, torch


def without_log_files(model):
    """``model`` with SB3's logger recording to nowhere, returned. SB3's own logger (what
    ``learn`` configures at ``verbose=0``) makes an empty directory ``<tempdir>/SB3-<date and
    time>`` for every run, which a cluster node's /tmp collects by the thousand; the logger only
    records numbers, so learning is unchanged."""
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def observation_scaling(params: GameParams) -> tuple[np.ndarray, np.ndarray]:
    """(offset, scale) with scaled = (obs − offset) / scale, both float64[4 + 3C]; see the module docstring."""
    ex, ey = params.extent
    r = float(params.radius)
    vs = VELOCITY_SCALE_V0 * params.v0
    c = params.num_creeps
    offset = np.array([ex / 2, ey / 2, 0.0, 0.0] + [params.width / 2, params.height / 2, 0.0] * c)
    scale = np.array([ex / 2, ey / 2, vs, vs]
                     + [params.width / 2 - r, params.height / 2 - r, 1.0] * c)
    return offset, scale


def make_env(params: GameParams, steps: int):
    """The wrapped env SB3 learns from, and its :class:`RewardRecorder` (to read the results)."""
    import gymnasium as gym

    from envs.waterworld import WaterWorldEnv

    class RewardRecorder(gym.Wrapper):
        """Record reward (int8), GOOD / BAD captures and board resets of the first ``steps`` steps."""

        def __init__(self, env):
            super().__init__(env)
            self.reward = np.zeros(steps, dtype=np.int8)
            self.t = 0
            self.good = self.bad = self.resets = 0

        def step(self, action):
            obs, reward, terminated, truncated, info = self.env.step(action)
            if self.t < steps:
                self.reward[self.t] = np.int8(reward)
                self.good += info["captured_good"]
                self.bad += info["captured_bad"]
                self.resets += int(info["board_reset"])
            self.t += 1
            return obs, reward, terminated, truncated, info

    offset, scale = observation_scaling(params)

    class ScaledObservation(gym.ObservationWrapper):
        """(obs − offset) / scale as float32: about [−1, 1] (module docstring)."""

        def __init__(self, env):
            super().__init__(env)
            n = offset.shape[0]
            big = np.float32(np.abs((env.observation_space.high - offset) / scale).max())
            self.observation_space = gym.spaces.Box(-big, big, shape=(n,), dtype=np.float32)

        def observation(self, obs):
            return ((obs - offset) / scale).astype(np.float32)

    recorder = RewardRecorder(WaterWorldEnv(params=params))
    return ScaledObservation(recorder), recorder


def sb3_seed(seed: int) -> int:
    """SB3's seed for run seed ``seed``: one draw from the agent's generator (the seeds rule)."""
    from horde.agents import agent_generator

    return int(agent_generator(seed).integers(2 ** 31 - 1))


def _linear(value: float):
    return lambda progress_remaining: progress_remaining * value


def build_model(agent: str, hp: DQNParams | PPOParams, env, seed: int):
    """The SB3 model of ``agent`` ('dqn' or 'ppo') with hyper-parameters ``hp`` on the VecEnv ``env``."""
    sb3, _torch = require_sb3()
    lr = _linear(hp.learning_rate) if hp.linear_schedule else hp.learning_rate
    policy_kwargs = {"net_arch": parse_net_arch(hp.net_arch)}
    common = dict(learning_rate=lr, gamma=hp.gamma, max_grad_norm=hp.max_grad_norm,
                  policy_kwargs=policy_kwargs, seed=seed, device="cpu", verbose=0)
    if agent == "dqn":
        model = sb3.DQN("MlpPolicy", env, buffer_size=hp.buffer_size, learning_starts=hp.learning_starts,
                        batch_size=hp.batch_size, tau=hp.tau, train_freq=hp.train_freq,
                        gradient_steps=hp.gradient_steps, target_update_interval=hp.target_update_interval,
                        exploration_fraction=hp.exploration_fraction,
                        exploration_initial_eps=hp.exploration_initial_eps,
                        exploration_final_eps=hp.exploration_final_eps, **common)
    elif agent == "ppo":
        clip = _linear(hp.clip_range) if hp.linear_schedule else hp.clip_range
        model = sb3.PPO("MlpPolicy", env, n_steps=hp.n_steps, batch_size=hp.batch_size, n_epochs=hp.n_epochs,
                        gae_lambda=hp.gae_lambda, clip_range=clip, ent_coef=hp.ent_coef, vf_coef=hp.vf_coef,
                        **common)
    else:
        raise ValueError(f"agent {agent!r}: the SB3 baselines are 'dqn' and 'ppo'")
    return without_log_files(model)


def run(game_params: GameParams, agent: str, hp: DQNParams | PPOParams, steps: int, seed: int):
    """One run of SB3's ``agent`` learning for ``steps`` steps; an experiments.jobs.run.RunResult.

    ``seconds`` is the wall time of building the model and learning; ``cpu_seconds``
    (an attribute set on the result) the CPU time of the same, in this process.
    """
    from experiments.jobs.run import RunResult, check_run_arguments

    if agent not in ("dqn", "ppo"):
        raise ValueError(f"agent {agent!r}: the SB3 baselines are 'dqn' and 'ppo'")
    expected = DQNParams if agent == "dqn" else PPOParams
    if not isinstance(hp, expected):
        raise ValueError(f"{agent} needs {expected.__name__}, got {type(hp).__name__}")
    steps = check_run_arguments(game_params, steps, seed)  # as every run loop's (int8 rewards too)
    if steps < 1:
        raise ValueError(f"steps must be an int >= 1, got {steps!r}")
    hp.validate()
    sb3, torch = require_sb3()
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)  # a Ray task is one CPU
    steps, seed = int(steps), int(seed)

    class StopAfter(BaseCallback):
        """Stop learning after exactly ``steps`` environment steps."""

        def _on_step(self) -> bool:
            return self.num_timesteps < steps

    holder = {}

    def factory():
        env, holder["recorder"] = make_env(game_params, steps)
        return env

    c0, t0 = time.process_time(), time.perf_counter()
    venv = DummyVecEnv([factory])
    model = build_model(agent, hp, venv, sb3_seed(seed))
    venv.seed(seed)  # SB3 seeded the env with its own seed: the game's generator is PCG64(seed)
    model.learn(total_timesteps=steps, callback=StopAfter())
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    rec = holder["recorder"]
    venv.close()
    if rec.t != steps:
        raise RuntimeError(f"SB3 played {rec.t} steps, expected {steps}")
    result = RunResult(reward=rec.reward, good=int(rec.good), bad=int(rec.bad), resets=int(rec.resets),
                       seconds=seconds)
    result.cpu_seconds = cpu
    return result
