"""One run, the fast door: a single compiled loop over all steps of game + agent.

``run(game_params, agent_config, steps, seed)`` is a picklable pure function
of its arguments (docs/contracts.md): it builds the game state and the agent,
then hands everything to one numba loop that composes the game's kernels
(``envs.waterworld.core.decide`` / ``deal_board``) with the agent's
(``horde.arbiter.act``, ``horde.learners.learn_from_body``,
``horde.arbiter.random_action``).  These are the very functions the
Gymnasium env and ``NeoRLAgent.act`` / ``learn`` call one step at a time, with
the same generators — game: ``Generator(PCG64(seed))``, agent:
``horde.agents.agent_generator(seed)`` — so the fast door and the API door
give bit-identical reward traces.  Per step the loop lets the agent choose
from the player's cell and the creeps, plays the step, lets every learner learn
from the body transition (none on a dead board, status 2; s' is the post-move
position, read before the board is dealt anew), and deals a new board when the
game is over, as the paper restarts it.  Moving rewards (``swap_rewards_at``)
switch the game's kernel parameters at that step; the agent's priorities
(static, oracle, learned: horde.arbiter) are updated in the loop by the kernel the
API doors call too.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from envs.waterworld.adapter import neutral_eois
from envs.waterworld.core import (BAD, CKIND, DEAD_BOARD, GOOD, PLAY_ON, deal_board,
                                  decide, kind_reward, set_swapped)
from envs.waterworld.params import GameParams
from horde._jit import NO_REFCOUNT, source_salt
from horde.agents import AgentConfig, BrownianAgent, make_agent
from horde.arbiter import LEARNED, ORACLE, act, learn_priorities, random_action, weigh_eois
from horde.learners import learn_from_body
from horde.maps import KERNEL_MODULES, Board, MapArrays
from horde.modalities.heading import refuse_headings


@dataclass
class RunResult:
    """What one run produced (docs/contracts.md)."""

    reward: np.ndarray
    """int8[steps]: the reward of each step (captures ±1 each, +5 for a win)."""
    good: int
    """GOOD creeps captured."""
    bad: int
    """BAD creeps captured."""
    resets: int
    """Boards dealt anew during the run (wins, plus the rare boards dealt without GOOD creeps)."""
    seconds: float
    """Wall time of the compiled loop (compilation excluded)."""
    agent: object | None = None
    """The trained agent when ``keep_agent=True``, else None."""
    frames: int = 0
    """Game frames played: ``steps`` decisions × ``frame_skip``, less the early ends (a win or
    dead board ends a decision); the run's game time is ``frames / fps`` seconds."""


def _build_run_loop(salt, adapter_salt):
    """The loop, its numba cache keyed to every file whose kernels it inlines (salt: horde's
    and the game's; adapter_salt: WaterWorld's adapter)."""

    # The loop allocates nothing (all buffers come in), so numba's reference
    # counting is switched off: see horde._jit.NO_REFCOUNT.
    @njit(cache=True, **NO_REFCOUNT)
    def run_loop(kp, player, creeps, game_rng, steps, brownian, agent_rng, q, mi, mf, scales,
                 epsilon, alpha, gamma, terminate, w, priorities, rate, swap, eois, eois_t,
                 reads_eois, st_tm1, kt_tm1, nst_tm1, st_t, kt_t, nst_t, es, ek, y, qtot,
                 rewards, only_on_change, counts, schedule, sp):
        """Play ``steps`` decisions; returns (good, bad, resets, transitions, frames).

        kp: float64[9] game parameters; player: float64[4]; creeps: float64[C, 7]
        (dealt already); brownian: bool (then the table arguments are unused);
        q: float32[total]; mi, mf: the compiled map arrays (horde.maps); scales:
        float64[M]; alpha, gamma: float32; w: float64[2] the priorities (w_GOOD, w_BAD),
        updated in place by ``priorities`` (horde.arbiter STATIC / ORACLE / LEARNED, LMS
        rate ``rate``); swap: the step from which the rewards swap (-1: never; kp is
        changed in place); eois: float64[C, 3]; eois_t: float64[C, 3] the
        creeps after the decision as the streams see them (x, y, caught; filled by
        core.decide when reads_eois: a map's streams read them); st_*, kt_*: int64[M, J]
        and nst_*: int64[M] the maps' streams before (tm1) / after (t) the step;
        es, ek: int64[M, C]; y: float32[max K], qtot: float64[4] scratch;
        rewards: int8[steps] out; only_on_change: bool, the agent's
        ``learn_on="cell_change"``; counts: int64[M, 4 S] the maps' visit counts, schedule:
        int the step-size schedule, sp: float64[3] its parameters (horde.learners.step_size).
        """
        salt  # cache key (horde._jit): recompile when a kernel inlined here changes
        adapter_salt
        good = 0
        bad = 0
        resets = 0
        transitions = 0
        frames = 0
        for t in range(steps):
            if t == swap:
                set_swapped(kp, True)  # moving rewards: from this step on
            if priorities == ORACLE:  # told what the game pays now
                w[0] = kind_reward(kp, GOOD)
                w[1] = kind_reward(kp, BAD)
            if brownian:
                a = random_action(agent_rng)
            else:
                # the creeps as neutral EoIs (the doors' one translation), weighed by priority
                neutral_eois(creeps, CKIND, eois)
                weigh_eois(eois, w, eois)
                # writes st_tm1: the maps' streams before the move
                a = act(q, mi, mf, player, eois, scales, epsilon, agent_rng, st_tm1, kt_tm1,
                        nst_tm1, es, ek, qtot)
            reward, g, b, status, f = decide(kp, player, creeps, a, game_rng, eois_t, reads_eois)
            frames += f
            if priorities == LEARNED:
                learn_priorities(w, reward, g, b, rate)
            if status != DEAD_BOARD:
                transitions += 1
                if not brownian:
                    # s' from the post-move body and the EoIs where the streams see them
                    # (a caught creep where it was caught: decide tracks it when the maps
                    # read EoIs), before any new deal (docs/method.md)
                    learn_from_body(q, mi, mf, player, eois_t, st_tm1, kt_tm1, a, st_t, kt_t,
                                    nst_t, alpha, gamma, terminate, y, only_on_change, counts,
                                    schedule, sp)
            if status != PLAY_ON:
                resets += 1
                deal_board(kp, player, creeps, game_rng)  # the paper restarts the board
            rewards[t] = np.int8(reward)
            good += g
            bad += b
        return good, bad, resets, transitions, frames

    return run_loop


run_loop = _build_run_loop(source_salt(*KERNEL_MODULES, "horde.learners", "horde.arbiter",
                                       "envs.waterworld.core", "envs.waterworld.params"),
                           source_salt("envs.waterworld.adapter"))


def _check_int8_rewards(p: GameParams) -> None:
    vals = (p.reward_good, p.reward_bad, p.reward_win)
    if any(float(v) != int(v) for v in vals):
        raise ValueError(f"run() records rewards as int8: rewards must be integers, got {vals}")
    worst = (p.frame_skip * p.num_creeps * max(abs(p.reward_good), abs(p.reward_bad))
             + abs(p.reward_win))
    if worst > 127:
        raise ValueError(f"run() records rewards as int8: one step could pay up to {worst} "
                         "(frame_skip * num_creeps * |capture reward| + |win|), more than 127")


def check_run_arguments(game_params: GameParams, steps, seed) -> int:
    """The checks every run loop's caller makes (steps, seed, thrusts, int8 rewards); steps as int."""
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
        raise ValueError(f"steps must be an int >= 0, got {steps!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, got {seed!r}")
    if game_params.noop:
        raise ValueError("the agents use the four thrusts only: run with noop=False")
    _check_int8_rewards(game_params)
    return int(steps)


def run(game_params: GameParams, agent_config: AgentConfig, steps: int, seed: int,
        keep_agent: bool = False, game_seed: int | None = None) -> RunResult:
    """One run of ``steps`` steps from an agent with no experience; see the module docstring.

    ``game_seed`` (experimental, not used by any job's default): seed the game's
    generator with it instead of ``seed`` (the agent's generator keeps ``seed``),
    so that runs of different agents can share their boards' stream
    (experiments.jobs.seed_pairing).  None, the default: the game draws from ``seed``.
    """
    if not isinstance(game_params, GameParams):
        raise ValueError(f"game_params must be a GameParams, got {type(game_params).__name__}")
    if isinstance(agent_config, str):
        agent_config = AgentConfig(name=agent_config)
    if not isinstance(agent_config, AgentConfig):
        raise ValueError(f"agent_config must be an AgentConfig, got {type(agent_config).__name__}")
    steps = check_run_arguments(game_params, steps, seed)
    if game_seed is not None:
        check_run_arguments(game_params, steps, game_seed)

    kp = game_params.kernel_params()
    # == Gymnasium's reset(seed=seed)
    game_rng = np.random.Generator(np.random.PCG64(int(seed if game_seed is None else game_seed)))
    player = np.zeros(4, dtype=np.float64)
    creeps = np.zeros((game_params.num_creeps, 7), dtype=np.float64)
    deal_board(kp, player, creeps, game_rng)

    if not agent_config.is_brownian:
        refuse_headings(agent_config.maps, "WaterWorld's player")
    agent = make_agent(agent_config, game_params, int(seed))
    eois = np.zeros((game_params.num_creeps, 3), dtype=np.float64)
    eois_t = np.zeros((game_params.num_creeps, 3), dtype=np.float64)  # x, y, caught
    qtot = np.zeros(4, dtype=np.float64)
    if isinstance(agent, BrownianAgent):
        brownian = True
        arrays = MapArrays("N1", Board(game_params.extent), game_params.num_creeps)  # unused
        q = np.zeros(0, dtype=np.float32)
        mi, mf, scales = arrays.mi[:0], arrays.mf[:0], np.zeros(0, dtype=np.float64)
        st_tm1, kt_tm1, nst_tm1 = (b[:0] for b in arrays.stream_buffers())
        st_t, kt_t, nst_t = (b[:0] for b in arrays.stream_buffers())
        es, ek = (b[:0] for b in arrays.eoi_buffers())
        y = np.zeros(1, dtype=np.float32)
        alpha, gamma, terminate, epsilon = np.float32(0.1), np.float32(0.9), True, 0.0
        w, priorities, rate = np.zeros(2, dtype=np.float64), 0, 0.0
        reads_eois = False
        only_on_change = False
        counts, schedule, sp = np.zeros((0, 4), dtype=np.int64), 0, np.zeros(4, dtype=np.float64)
    else:
        brownian = False
        q, mi, mf, scales = agent.q, agent.mi, agent.mf, agent.scales
        st_tm1, kt_tm1, nst_tm1 = agent._st, agent._kt, agent._nst
        st_t, kt_t, nst_t = agent._st_t, agent._kt_t, agent._nst_t
        es, ek, y = agent._es, agent._ek, agent._y
        alpha, gamma = agent.alpha32, agent.gamma32
        terminate, epsilon = agent.config.terminate, float(agent.config.epsilon)
        w, priorities, rate = agent.w, agent.priority_code, float(agent.config.priority_rate)
        reads_eois = agent.arrays.reads_eois
        only_on_change = agent.config.learn_on == "cell_change"
        counts, schedule, sp = agent.counts, agent.schedule_code, agent.schedule_params
    swap = -1 if game_params.swap_rewards_at is None else int(game_params.swap_rewards_at)
    rewards = np.zeros(steps, dtype=np.int8)

    args = (kp, player, creeps, game_rng)
    rest = (brownian, agent.rng, q, mi, mf, scales, epsilon, alpha, gamma, terminate,
            w, priorities, rate, swap, eois, eois_t, reads_eois, st_tm1, kt_tm1, nst_tm1, st_t,
            kt_t, nst_t, es, ek, y, qtot)
    tail = (rewards, only_on_change, counts, schedule, sp)
    run_loop(*args, 0, *rest, *tail)  # zero steps: loads / compiles, draws nothing
    t0 = time.perf_counter()
    good, bad, resets, transitions, frames = run_loop(*args, steps, *rest, *tail)
    seconds = time.perf_counter() - t0
    agent.steps += int(transitions)
    return RunResult(reward=rewards, good=int(good), bad=int(bad), resets=int(resets),
                     seconds=seconds, agent=agent if keep_agent else None, frames=int(frames))
