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

**Snapshots.** A 1,000,000-step run takes an hour or more of CPU, so with ``snapshot=PATH``
the run writes its whole state to PATH (atomically) between two rollouts, at most every
``snapshot_seconds`` of wall time: the policy's and the optimiser's tensors, the
normalisation statistics, the 8 env copies (each MiniGrid env pickled with its generator),
SB3's last observations, the random states of torch, numpy and Python, and the episodes
recorded so far. Given a PATH that exists, the run resumes from it instead of starting,
and ends bit for bit where the uninterrupted run ends (same episodes, same evaluation):
between two rollouts SB3's learning holds no other state (the rollout buffer is refilled,
the schedules are constant). The snapshot names the run (env, view, budget, seed,
hyper-parameters, the SB3 and torch versions); one of another run is refused. It is a
pickle: load only your own.
"""
from __future__ import annotations

import pickle
import random
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from experiments.episodes import EpisodeLog, EpisodicResult

VIEWS = ("flat", "full")
EVAL_SEED_OFFSET = 1000
SNAPSHOT_SECONDS = 300.0
"""Wall time between two snapshots of a run given ``snapshot=`` (see the module docstring)."""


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
        eval_episodes: int = 100, snapshot: str | Path | None = None,
        snapshot_seconds: float = SNAPSHOT_SECONDS) -> EpisodicResult:
    """One run of PPO learning ``env_id`` for ``steps`` environment steps; see the module docstring.

    ``snapshot``: a file to write the run's state to every ``snapshot_seconds`` and, if it
    exists, to resume from (the result is the uninterrupted run's, bit for bit). The caller
    removes it once the result is stored."""
    from experiments.jobs.sb3 import require_sb3, sb3_seed, without_log_files

    hp = hp or zoo_ppo(env_id)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps must be an int >= 1, got {steps!r}")
    if steps % hp.n_envs:
        raise ValueError(f"steps={steps}: must be a multiple of n_envs={hp.n_envs} (steps count "
                         "over all environment copies)")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, got {seed!r}")
    if isinstance(snapshot_seconds, bool) or not isinstance(snapshot_seconds, (int, float)) \
            or not snapshot_seconds >= 0:
        raise ValueError(f"snapshot_seconds must be a number >= 0, got {snapshot_seconds!r}")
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

    c0, t0 = time.process_time(), time.perf_counter()
    venv = DummyVecEnv([factory] * hp.n_envs)
    if hp.normalize:
        venv = VecNormalize(venv, gamma=hp.gamma)
    model = without_log_files(sb3.PPO(
        "MlpPolicy", venv, n_steps=hp.n_steps, batch_size=hp.batch_size, n_epochs=hp.n_epochs,
        gae_lambda=hp.gae_lambda, gamma=hp.gamma, ent_coef=hp.ent_coef,
        learning_rate=hp.learning_rate, clip_range=hp.clip_range, seed=sb3_seed(seed),
        device="cpu", verbose=0))
    venv.seed(seed)  # copy i: seed + i, at the first reset
    key = {"env": env_id, "view": view, "steps": steps, "seed": seed, "hp": asdict(hp),
           "stable_baselines3": sb3.__version__, "torch": torch.__version__}
    snap = _Snapshot(Path(snapshot), key, model, venv if hp.normalize else None, copies, log,
                     clock, torch) if snapshot is not None else None
    before = snap.resume() if snap is not None and snap.path.is_file() else (0.0, 0.0)

    class Learning(BaseCallback):
        """Stop after exactly ``steps``; between rollouts, a snapshot when one is due."""

        def _on_rollout_start(self) -> None:
            now = time.perf_counter()
            if snap is not None and now - snap.last >= snapshot_seconds and 0 < self.num_timesteps:
                snap.write(before[0] + now - t0, before[1] + time.process_time() - c0)
                snap.last = time.perf_counter()

        def _on_step(self) -> bool:
            return self.num_timesteps < steps

    if snap is not None:
        snap.last = time.perf_counter()
    done = model.num_timesteps
    model.learn(total_timesteps=steps - done, callback=Learning(), reset_num_timesteps=done == 0)
    seconds = before[0] + time.perf_counter() - t0
    cpu = before[1] + time.process_time() - c0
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


class _Snapshot:
    """A PPO run's state between two rollouts, written to and read from one file (see the module
    docstring): what SB3's learning and our recording carry from one rollout to the next."""

    MODEL_FIELDS = ("num_timesteps", "_n_updates", "_episode_num", "_last_obs",
                    "_last_episode_starts", "_last_original_obs", "_current_progress_remaining")
    NORM_FIELDS = ("obs_rms", "ret_rms", "returns", "old_obs", "old_reward")

    def __init__(self, path: Path, key: dict, model, normalizer, copies: list, log: EpisodeLog,
                 clock: list, torch):
        self.path, self.key, self.model, self.normalizer = path, key, model, normalizer
        self.copies, self.log, self.clock, self.torch = copies, log, clock, torch
        self.last = 0.0

    def write(self, seconds: float, cpu_seconds: float) -> None:
        from experiments import store

        m, torch = self.model, self.torch
        state = {
            "key": self.key, "seconds": seconds, "cpu_seconds": cpu_seconds,
            "model": {f: getattr(m, f) for f in self.MODEL_FIELDS},
            "policy": m.policy.state_dict(), "optimizer": m.policy.optimizer.state_dict(),
            "normalizer": None if self.normalizer is None else
            {f: getattr(self.normalizer, f, None) for f in self.NORM_FIELDS},
            # the copies below the recorder (whose class is local to run): env, return, length
            "copies": [(c.env.env, c.ret, c.len) for c in self.copies],
            "log": self.log, "clock": self.clock[0],
            "rng": {"torch": torch.get_rng_state(), "numpy": np.random.get_state(),
                    "python": random.getstate()},
        }
        with store.atomic_path(self.path, suffix=".pkl") as tmp:
            with open(tmp, "wb") as f:
                pickle.dump(state, f, protocol=pickle.HIGHEST_PROTOCOL)

    def resume(self) -> tuple[float, float]:
        """Put the state of the file into this run's model, envs and log; the (wall, CPU)
        seconds the run had spent when it was written."""
        try:
            with open(self.path, "rb") as f:
                state = pickle.load(f)
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError) as e:
            raise ValueError(f"{self.path}: not a readable PPO snapshot ({e}); delete it to start "
                             "the run afresh") from e
        if not isinstance(state, dict) or state.get("key") != self.key:
            old = state.get("key") if isinstance(state, dict) else type(state).__name__
            raise ValueError(f"{self.path}: a snapshot of another run ({old}), not of this one "
                             f"({self.key}); delete it to start this run afresh")
        m = self.model
        for f, v in state["model"].items():
            setattr(m, f, v)
        m.policy.load_state_dict(state["policy"])
        m.policy.optimizer.load_state_dict(state["optimizer"])
        if self.normalizer is not None:
            for f, v in state["normalizer"].items():
                setattr(self.normalizer, f, v)
        for c, (env, ret, length) in zip(self.copies, state["copies"], strict=True):
            c.env.env, c.ret, c.len = env, ret, length
        saved = state["log"]
        self.log.end, self.log.ret = saved.end, saved.ret
        self.log.length, self.log.success = saved.length, saved.success
        self.clock[0] = state["clock"]
        self.torch.set_rng_state(state["rng"]["torch"])
        np.random.set_state(state["rng"]["numpy"])
        random.setstate(state["rng"]["python"])
        return float(state["seconds"]), float(state["cpu_seconds"])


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
