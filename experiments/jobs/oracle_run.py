"""One run of the oracle (envs.waterworld.oracle), the task's ceiling: one compiled loop.

The same shape as experiments.jobs.mono_run: a picklable pure function
``run(game_params, params, steps, seed)`` builds the game state, then one numba
loop composes the game's kernels (``envs.waterworld.core.decide`` / ``deal_board``)
with the oracle's (``envs.waterworld.oracle.oracle_act``). Per step the loop writes
the observation the API door would see (``core.write_observation``), lets the oracle
choose from it (and from the previous one, its memory), plays the decision and
deals a new board when the game is over (continuing play). The weights of the kinds
are the rewards the game pays now (``core.kind_reward``, after ``swap_rewards_at``
the swapped ones), what the API door reads from ``info["kind_rewards"]``. The game
draws from ``Generator(PCG64(seed))``; the oracle draws nothing. A separate loop,
not a branch of experiments.jobs.run's: that loop stays byte for byte what the
neoRL agents and Brownian motion run, so their speed and their numba cache are
untouched.
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from envs.waterworld.core import (BAD, GOOD, PLAY_ON, decide, deal_board, kind_reward, set_swapped,
                                  write_observation)
from envs.waterworld.oracle import OracleAgent, oracle_act, param_vector
from envs.waterworld.params import GameParams
from experiments.baseline_config import OracleParams
from experiments.jobs.run import RunResult, check_run_arguments
from horde._jit import NO_REFCOUNT, source_salt


def _build_loop(salt):
    # Allocates nothing (every buffer comes in): numba's reference counting off (horde._jit).
    @njit(cache=True, **NO_REFCOUNT)
    def oracle_loop(kp, player, creeps, game_rng, steps, prm, obs, memory, vel, body, sim, alive,
                    order, rewards, swap):
        """Play ``steps`` decisions; returns (good, bad, resets, frames).

        obs: float64[4 + 3C], memory: float64[C, 4], vel: float64[C, 2], body: float64[4],
        sim: float64[C, 7], alive: bool[C], order: int64[C] scratch (envs.waterworld.oracle.oracle_act);
        rewards: int8[steps] out; swap: the decision from which the rewards swap (-1: never).
        """
        salt  # cache key (horde._jit)
        good = 0
        bad = 0
        resets = 0
        frames = 0
        for t in range(steps):
            if t == swap:
                set_swapped(kp, True)  # moving rewards: the oracle is told what pays now
            write_observation(player, creeps, obs)
            a = oracle_act(kp, obs, memory, kind_reward(kp, GOOD), kind_reward(kp, BAD), prm, vel,
                           body, sim, alive, order)
            reward, g, b, status, f = decide(kp, player, creeps, a, game_rng, creeps, False)
            frames += f
            if status != PLAY_ON:
                resets += 1
                deal_board(kp, player, creeps, game_rng)  # the paper restarts the board
            rewards[t] = np.int8(reward)
            good += g
            bad += b
        return good, bad, resets, frames

    return oracle_loop


oracle_loop = _build_loop(source_salt("envs.waterworld.oracle", "envs.waterworld.core",
                                      "envs.waterworld.params"))


def check_params(params) -> OracleParams:
    """``params`` if it is a valid OracleParams (None: the defaults), else ValueError."""
    if params is None:
        return OracleParams()
    if not isinstance(params, OracleParams):
        raise ValueError(f"params must be an OracleParams, got {type(params).__name__}")
    params.validate()
    return params


def make_oracle(board, params: OracleParams | None = None) -> OracleAgent:
    """The oracle for the API door (``act`` / ``learn``), a sibling of ``horde.agents.make_agent``.

    board: a GameParams or a WaterWorld env; params: default ``OracleParams()``.
    """
    return OracleAgent(board, check_params(params))


def run(game_params: GameParams, params: OracleParams | None, steps: int, seed: int) -> RunResult:
    """One run of ``steps`` steps of the oracle; see the module docstring."""
    if not isinstance(game_params, GameParams):
        raise ValueError(f"game_params must be a GameParams, got {type(game_params).__name__}")
    params = check_params(params)
    steps = check_run_arguments(game_params, steps, seed)

    kp = game_params.kernel_params()
    game_rng = np.random.Generator(np.random.PCG64(int(seed)))  # == Gymnasium's reset(seed=seed)
    player = np.zeros(4, dtype=np.float64)
    creeps = np.zeros((game_params.num_creeps, 7), dtype=np.float64)
    deal_board(kp, player, creeps, game_rng)
    c = game_params.num_creeps
    buffers = (param_vector(params), np.zeros(game_params.obs_size, dtype=np.float64),
               np.zeros((c, 4), dtype=np.float64), np.zeros((c, 2), dtype=np.float64),
               np.zeros(4, dtype=np.float64), np.zeros((c, 7), dtype=np.float64),
               np.zeros(c, dtype=np.bool_), np.zeros(c, dtype=np.int64))
    rewards = np.zeros(steps, dtype=np.int8)
    swap = -1 if game_params.swap_rewards_at is None else int(game_params.swap_rewards_at)
    args = (kp, player, creeps, game_rng)
    oracle_loop(*args, 0, *buffers, rewards, swap)  # zero steps: loads / compiles, draws nothing
    t0 = time.perf_counter()
    good, bad, resets, frames = oracle_loop(*args, steps, *buffers, rewards, swap)
    seconds = time.perf_counter() - t0
    return RunResult(reward=rewards, good=int(good), bad=int(bad), resets=int(resets),
                     seconds=seconds, frames=int(frames))
