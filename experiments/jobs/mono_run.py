"""One run of the monolithic tabular baseline ``mono-N<n>`` (horde.mono): one compiled loop.

The same shape as experiments.jobs.run, the neoRL agents' fast door: a picklable
pure function ``run(game_params, agent, params, steps, seed)`` builds the game
state and the table, then one numba loop composes the game's kernels
(``envs.waterworld.core.game_step`` / ``deal_board``) with horde.mono's
(``joint_state``, ``mono_action``, ``q_learning_update``).  Seeds follow the
same rule — game: ``Generator(PCG64(seed))``, agent:
``horde.agents.agent_generator(seed)`` — so two baselines and the neoRL agents
of one seed play boards dealt from the same stream.  Per step: the joint
state of the board as it is, an ε-greedy thrust, the game step, and (unless the
board was dealt dead, status 2, where nothing moved) one Q-learning update
towards the post-step board, read before a won board is dealt anew — the
transition neoRL's learners see too.  A won board is then dealt anew and play
goes on (continuing, as the paper restarts the game).
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from envs.waterworld.adapter import neutral_eois
from envs.waterworld.core import CKIND, DEAD_BOARD, PLAY_ON, deal_board, decide, set_swapped
from envs.waterworld.params import GameParams
from experiments.baseline_config import MonoParams
from experiments.jobs.run import RunResult, check_run_arguments
from horde._jit import NO_REFCOUNT, source_salt
from horde.agents import agent_generator
from horde.arbiter import weigh_eois
from horde.mono import allocate_table, check_resolution, joint_state, mono_action, q_learning_update


SIGNS = np.array([1.0, -1.0])
"""The weights the joint state reads the EoIs by (horde.mono: only their sign counts), per
neutral kind (envs.waterworld.adapter: GOOD 0, BAD 1): a GOOD creep attractive, a BAD one
repellent, whatever the game pays (under moving rewards too: the learner sees the reward)."""


@njit(cache=True, inline="always")
def _fill_creeps(creeps, rows):
    """rows[i] = (x, y, ±1) of creep i: its neutral EoI (one rule for every door) weighed by
    SIGNS."""
    neutral_eois(creeps, CKIND, rows)
    weigh_eois(rows, SIGNS, rows)


def _build_loop(salt):
    # Allocates nothing (every buffer comes in): numba's reference counting off (horde._jit).
    @njit(cache=True, **NO_REFCOUNT)
    def mono_loop(kp, player, creeps, game_rng, steps, agent_rng, q, n, ex, ey, epsilon, alpha, gamma,
                  rows, qbuf, rewards, swap):
        """Play ``steps`` decisions; returns (good, bad, resets, transitions, frames).

        q: float32[N⁶, 4]; alpha, gamma: float32; rows: float64[C, 3] and qbuf:
        float64[4] scratch; rewards: int8[steps] out; swap: the decision from which the
        rewards swap (-1: never), as in experiments.jobs.run. One decision is core.decide
        (frame_skip frames; one frame, game_step exactly, by default).
        """
        salt  # cache key (horde._jit)
        good = 0
        bad = 0
        resets = 0
        transitions = 0
        frames = 0
        for t in range(steps):
            if t == swap:
                set_swapped(kp, True)  # moving rewards: the learner sees only the reward
            _fill_creeps(creeps, rows)
            s_tm1 = joint_state(player[0], player[1], rows, n, ex, ey)
            a = mono_action(q, s_tm1, epsilon, agent_rng, qbuf)
            reward, g, b, status, f = decide(kp, player, creeps, a, game_rng, creeps, False)
            frames += f
            if status != DEAD_BOARD:
                transitions += 1
                _fill_creeps(creeps, rows)  # s' is the post-step board, before any new deal
                s_t = joint_state(player[0], player[1], rows, n, ex, ey)
                q_learning_update(q, s_tm1, a, np.float32(reward), s_t, alpha, gamma)
            if status != PLAY_ON:
                resets += 1
                deal_board(kp, player, creeps, game_rng)  # the paper restarts the board
            rewards[t] = np.int8(reward)
            good += g
            bad += b
        return good, bad, resets, transitions, frames

    return mono_loop


mono_loop = _build_loop(source_salt("horde.mono", "horde.cells", "horde.arbiter", "horde.learners",
                                    "envs.waterworld.core", "envs.waterworld.params",
                                    "envs.waterworld.adapter"))


def parse_agent(agent: str) -> int:
    """``"mono-N7"`` -> 7; ValueError naming the name otherwise."""
    if not isinstance(agent, str) or not agent.startswith("mono-N") or not agent[6:].isdigit():
        raise ValueError(f"agent {agent!r}: a monolithic learner is named 'mono-N<k>', e.g. 'mono-N7'")
    return check_resolution(int(agent[6:]))


def run(game_params: GameParams, agent: str, params: MonoParams, steps: int, seed: int,
        keep_table: bool = False) -> RunResult:
    """One run of ``steps`` steps of ``mono-N<n>`` from a zero table; see the module docstring.

    With ``keep_table`` the result's ``agent`` is the learnt table float32[N⁶, 4].
    """
    if not isinstance(game_params, GameParams):
        raise ValueError(f"game_params must be a GameParams, got {type(game_params).__name__}")
    n = parse_agent(agent)
    if not isinstance(params, MonoParams):
        raise ValueError(f"params must be a MonoParams, got {type(params).__name__}")
    params.validate()
    steps = check_run_arguments(game_params, steps, seed)

    kp = game_params.kernel_params()
    game_rng = np.random.Generator(np.random.PCG64(int(seed)))
    player = np.zeros(4, dtype=np.float64)
    creeps = np.zeros((game_params.num_creeps, 7), dtype=np.float64)
    deal_board(kp, player, creeps, game_rng)
    agent_rng = agent_generator(int(seed))
    q = allocate_table(n)
    ex, ey = (float(v) for v in game_params.extent)
    rows = np.zeros((game_params.num_creeps, 3), dtype=np.float64)
    qbuf = np.zeros(4, dtype=np.float64)
    rewards = np.zeros(steps, dtype=np.int8)
    args = (kp, player, creeps, game_rng)
    rest = (agent_rng, q, np.int64(n), ex, ey, float(params.epsilon), np.float32(params.alpha),
            np.float32(params.gamma), rows, qbuf)
    swap = -1 if game_params.swap_rewards_at is None else int(game_params.swap_rewards_at)
    mono_loop(*args, 0, *rest, rewards, swap)  # zero steps: loads / compiles, draws nothing
    t0 = time.perf_counter()
    good, bad, resets, _transitions, frames = mono_loop(*args, steps, *rest, rewards, swap)
    seconds = time.perf_counter() - t0
    return RunResult(reward=rewards, good=int(good), bad=int(bad), resets=int(resets), seconds=seconds,
                     agent=q if keep_table else None, frames=int(frames))
