"""Moving rewards and learned priorities (issue 14, docs/moving-rewards.md)."""
import math

import numpy as np
import pytest

from envs.horde_env import ARBITER, WaterWorldHordeEnv
from envs.waterworld import GameParams
from envs.waterworld import core
from envs.waterworld.core import ACTION_RIGHT, BAD, CKIND, DEAD_BOARD, GOOD, PLAY_ON, WON, game_step
from envs.waterworld.env import WaterWorldEnv
from experiments import config as xconfig
from experiments.jobs.moving_rewards import NEVER, agent_label, parse_label, recovery, recovery_ci
from experiments.jobs.pettingzoo_policy import HordePolicy, play
from experiments.jobs.run import run
from horde import arbiter, checkpoint
from horde.agents import AgentConfig, NeoRLAgent, make_agent

P = GameParams()


def swapped_kp(params=P):
    kp = params.kernel_params()
    core.set_swapped(kp, True)
    return kp


def board(creeps):
    return np.array((100.0, 100.0, -P.v0, 0.0)), np.array(creeps, dtype=np.float64)


# -- the rule in the game kernels ---------------------------------------------------------
def test_after_the_swap_payments_follow_the_other_kind():
    creeps = [(105.0, 100.0, 0.0, 1.0, 0.0, 0.0, -1.0),  # BAD, caught
              (30.0, 200.0, 0.0, 1.0, 0.0, 0.0, -1.0),
              (200.0, 30.0, 0.0, 1.0, 0.0, 0.0, 1.0)]
    for kp, expect in ((P.kernel_params(), -1.0), (swapped_kp(), 1.0)):
        player, c = board(creeps)
        reward, g, b, status = game_step(kp, player, c, ACTION_RIGHT, np.random.default_rng(0))
        assert (g, b, status) == (0, 1, PLAY_ON)  # captures still counted by observed kind
        assert reward == expect
    player, c = board([(105.0, 100.0, 0.0, 1.0, 0.0, 0.0, 1.0),  # GOOD caught: pays reward_bad
                       (30.0, 200.0, 0.0, 1.0, 0.0, 0.0, -1.0)])
    reward, g, b, status = game_step(swapped_kp(), player, c, ACTION_RIGHT, np.random.default_rng(0))
    assert (reward, g, b) == (-1.0, 1, 0)


def test_after_the_swap_the_win_follows_the_paying_kind():
    # The last BAD creep caught, its replacement GOOD: won after the swap, not before.
    def rng_good():
        for seed in range(1000):
            if np.random.default_rng(seed).random() < 0.5:
                return np.random.default_rng(seed)
    creeps = [(105.0, 100.0, 0.0, 1.0, 0.0, 0.0, -1.0), (30.0, 200.0, 0.0, 1.0, 0.0, 0.0, 1.0)]
    player, c = board(creeps)
    reward, g, b, status = game_step(swapped_kp(), player, c, ACTION_RIGHT, rng_good())
    assert (reward, b, status) == (1.0 + 5.0, 1, WON)
    assert c[0, CKIND] == GOOD  # the observed kinds are not relabelled
    player, c = board(creeps)
    reward, g, b, status = game_step(P.kernel_params(), player, c, ACTION_RIGHT, rng_good())
    assert (reward, status) == (-1.0, PLAY_ON)


def test_after_the_swap_a_board_without_bad_creeps_is_the_dead_board():
    all_good = [(52.0, 50.0, 0.0, 1.0, 10.0, 0.0, 1.0), (30.0, 200.0, 0.0, 1.0, 10.0, 0.0, 1.0)]
    all_bad = [(52.0, 50.0, 0.0, 1.0, 10.0, 0.0, -1.0), (30.0, 200.0, 0.0, 1.0, 10.0, 0.0, -1.0)]
    player, c = board(all_good)
    assert game_step(swapped_kp(), player, c, ACTION_RIGHT, np.random.default_rng(0))[3] == DEAD_BOARD
    player, c = board(all_bad)
    assert game_step(swapped_kp(), player, c, ACTION_RIGHT, np.random.default_rng(0))[3] != DEAD_BOARD
    player, c = board(all_bad)
    assert game_step(P.kernel_params(), player, c, ACTION_RIGHT, np.random.default_rng(0))[3] == DEAD_BOARD


def test_kind_rewards_and_observation_kinds_under_the_swap():
    assert (core.kind_reward(P.kernel_params(), GOOD), core.kind_reward(P.kernel_params(), BAD)) == (1.0, -1.0)
    assert (core.kind_reward(swapped_kp(), GOOD), core.kind_reward(swapped_kp(), BAD)) == (-1.0, 1.0)
    env = WaterWorldEnv(swap_rewards_at=3)
    obs, info = env.reset(seed=1)
    assert info == {"kind_rewards": (1.0, -1.0)}
    kinds = []
    for t in range(6):
        obs, r, *_, info = env.step(0)
        kinds.append(obs[6::3].copy())
        assert info["kind_rewards"] == ((-1.0, 1.0) if t + 1 >= 3 else (1.0, -1.0))
    assert all(set(k) <= {-1.0, 1.0} for k in kinds)  # kinds observed as dealt, never relabelled
    env.reset(seed=1)
    assert env.step(0)[4]["kind_rewards"] == (1.0, -1.0)  # the reset starts unswapped again


def test_defaults_are_bit_identical_and_swap_changes_only_after_it():
    base = run(GameParams(), AgentConfig(name="N7"), 6000, 5)
    never = run(GameParams(swap_rewards_at=None), AgentConfig(name="N7", priorities="static"), 6000, 5)
    late = run(GameParams(swap_rewards_at=6000), AgentConfig(name="N7"), 6000, 5)
    mid = run(GameParams(swap_rewards_at=3000), AgentConfig(name="N7"), 6000, 5)
    assert np.array_equal(base.reward, never.reward) and np.array_equal(base.reward, late.reward)
    assert np.array_equal(mid.reward[:3000], base.reward[:3000])  # common random numbers
    assert not np.array_equal(mid.reward[3000:], base.reward[3000:])
    from envs.waterworld.params import KP_PAYING, KP_SIZE

    assert P.kernel_params().size == KP_SIZE and P.kernel_params()[KP_PAYING] == GOOD


# -- bad values ---------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [-1, 1.5, True, "10"])
def test_bad_swap_step_refused(bad):
    with pytest.raises(ValueError, match="swap_rewards_at"):
        GameParams(swap_rewards_at=bad)


@pytest.mark.parametrize("kwargs, match", [
    ({"priorities": "greedy"}, "priorities='greedy' not allowed; choose one of"),
    ({"priorities": 3}, "priorities"),
    ({"priority_rate": 0.0}, r"priority_rate=0.0 out of range \(0.0, 1.0\]"),
    ({"priority_rate": 1.5}, "priority_rate"),
    ({"priority_rate": "fast"}, "priority_rate"),
])
def test_bad_priorities_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AgentConfig(name="N7", **kwargs)


def test_config_fields_parse_validate_and_default_in_old_manifests():
    assert xconfig.parse_value("swap_rewards_at", "none") is None
    assert xconfig.parse_value("swap_rewards_at", "75000") == 75000
    with pytest.raises(ValueError, match="expected an integer or none"):
        xconfig.parse_value("swap_rewards_at", "soon")
    cfg = xconfig.build_config("moving-rewards")
    assert cfg.swap_rewards_at == 75_000 and cfg.steps == 150_000 and cfg.runs == 100
    assert cfg.run_config("N7").game_params().swap_rewards_at == 75_000
    for items, match in ((["swap_rewards_at=-5"], "swap_rewards_at=-5 must be none"),
                         (["priorities=greedy"], "priorities='greedy' must be one of"),
                         (["priority_rate=2"], "priority_rate=2.0 must be in")):
        with pytest.raises(ValueError, match=match):
            xconfig.build_config("multi-res", set_items=items)
    old = {k: v for k, v in xconfig.PRESETS["multi-res"].to_dict().items()
           if k not in ("priorities", "priority_rate", "swap_rewards_at")}
    assert xconfig.diff_configs(old, xconfig.PRESETS["multi-res"].to_dict()) == []


# -- LMS ----------------------------------------------------------------------------------
def test_lms_update_matches_a_plain_python_loop():
    rng = np.random.default_rng(3)
    steps = [(float(rng.choice([0, 1, -1, 6, 2])), int(rng.integers(0, 3)), int(rng.integers(0, 2)))
             for _ in range(300)]
    w = np.zeros(2)
    ref = [0.0, 0.0]
    for r, g, b in steps:
        arbiter.learn_priorities(w, r, g, b, 0.3)
        e = r - (ref[0] * g + ref[1] * b)
        nn = g * g + b * b
        if nn:
            ref = [ref[0] + 0.3 * e / nn * g, ref[1] + 0.3 * e / nn * b]
    assert w.tolist() == ref and ref != [0.0, 0.0]
    # one capture: the plain LMS step; three GOOD at once no longer overshoot (plain: 3.5 -> -7.75)
    w = np.array([1.0, -1.0])
    arbiter.learn_priorities(w, 6.0, 1, 0, 0.5)
    assert w.tolist() == [1.0 + 0.5 * 5.0, -1.0]
    arbiter.learn_priorities(w, 3.0, 3, 0, 0.5)
    assert w.tolist() == [3.5 + 0.5 * (3.0 - 10.5) / 9 * 3, -1.0] and 1.0 < w[0] < 3.5


def test_learned_priorities_start_at_zero_and_find_the_signs():
    res = run(GameParams(), AgentConfig(name="N7", priorities="learned"), 20000, 2, keep_agent=True)
    assert make_agent(AgentConfig(name="N7", priorities="learned"), P).eoi_weights == (0.0, 0.0)
    w = res.agent.w
    assert w[0] > 0 > w[1]
    swapped = run(GameParams(swap_rewards_at=10000), AgentConfig(name="N7", priorities="learned"),
                  20000, 2, keep_agent=True)
    assert swapped.agent.w[0] < 0 < swapped.agent.w[1]
    oracle = run(GameParams(swap_rewards_at=10000), AgentConfig(name="N7", priorities="oracle"),
                 20000, 2, keep_agent=True)
    assert oracle.agent.eoi_weights == (-1.0, 1.0)


# -- the three doors ----------------------------------------------------------------------
def gym_door(config, params, steps, seed):
    env = WaterWorldEnv(params=params)
    agent = make_agent(config, env, seed=seed)
    obs, info = env.reset(seed=seed)
    agent.begin(info)
    trace = np.zeros(steps)
    for t in range(steps):
        a = agent.act(obs)
        nxt, r, _, _, info = env.step(a)
        agent.learn(obs, a, nxt, info, reward=r)
        trace[t] = r
        obs = nxt
    return trace, agent


@pytest.mark.parametrize("priorities, swap, creeps", [
    ("static", 1000, 8), ("oracle", 1000, 8), ("learned", 1000, 8), ("learned", 0, 1),
    ("oracle", 0, 4),
])
def test_three_doors_identical_under_swap_and_priorities(priorities, swap, creeps):
    config = AgentConfig(name="N3+N7", priorities=priorities, priority_rate=0.3)
    params = GameParams(swap_rewards_at=swap, num_creeps=creeps)
    fast = run(params, config, 2000, 7, keep_agent=True)
    trace, agent = gym_door(config, params, 2000, 7)
    env = WaterWorldHordeEnv(maps=config.name, params=params)
    policy = HordePolicy(env, config, seed=7)
    zoo = play(env, policy, 2000, seed=7)
    assert np.array_equal(trace, fast.reward.astype(np.float64))
    assert np.array_equal(zoo, trace)
    assert np.array_equal(agent.q, fast.agent.q) and np.array_equal(policy.agent.q, fast.agent.q)
    assert agent.w.tolist() == fast.agent.w.tolist() == policy.agent.w.tolist()
    assert np.abs(trace).sum() > 5


def test_api_door_needs_reward_and_info_for_learned_and_oracle():
    agent = NeoRLAgent((3,), priorities="learned")
    obs = np.array([10.0, 10.0, 0.0, 0.0, 50.0, 50.0, 1.0])
    with pytest.raises(ValueError, match="reward=reward"):
        agent.learn(obs, 0, obs, {"captured_good": 0, "captured_bad": 0})
    oracle = NeoRLAgent((3,), priorities="oracle")
    with pytest.raises(ValueError, match="kind_rewards"):
        oracle.learn(obs, 0, obs, {})


def test_checkpoint_keeps_learned_priorities(tmp_path):
    res = run(GameParams(), AgentConfig(name="N7", priorities="learned", priority_rate=0.2), 8000, 1,
              keep_agent=True)
    path = checkpoint.save(res.agent, tmp_path / "a.npz")
    back = checkpoint.load(path)
    assert back.w.tolist() == res.agent.w.tolist() and back.w[0] != 0.0
    assert back.config.priorities == "learned" and back.config.priority_rate == 0.2


# -- the measure --------------------------------------------------------------------------
def test_recovery_on_synthetic_curves():
    T, S, W = 30_000, 10_000, 5_000
    control = np.full(T, 0.5)  # sums exact in float64
    dip = control.copy()
    dip[S:S + 3000] = 0.0  # no reward for 3,000 steps after the swap, then the control's level
    # window [S+t, S+t+W) reaches 90%: zeros over at most 10% of it, i.e. t >= 2,500
    assert recovery(dip, control, S, W) == 2500.0
    assert recovery(control, control, S, W) == 0.0
    assert recovery(np.zeros(T), control, S, W) == NEVER
    assert recovery(dip, control, T - W + 1, W) == NEVER  # no window fits
    late = control.copy()
    late[:S + 3000] = 0.0  # before the swap does not count: windows start after it
    assert recovery(late, control, S + 3000, W) == 0.0
    runs = np.stack([np.where(np.arange(T) % 100 == 0, 1, 0) for _ in range(4)]).astype(np.int8)
    sw = runs.copy()
    sw[:, S:S + 3000] = 0
    est, lo, hi = recovery_ci(sw, runs, S, draws=50)
    # a hit every 100 steps: 45 of the control's 50 hits lie in [S+3000, S+t+5000) from t = 2,401
    # (recovery's exact value); the estimate and the bootstrap both test window starts every
    # CI_STEP = 10 steps: 2,410, so the estimate is never off its own interval's grid
    assert recovery(sw.mean(axis=0), runs.mean(axis=0), S) == 2401.0
    assert est == lo == hi == 2410.0
    est, lo, hi = recovery_ci(np.zeros_like(runs), runs, S, draws=20)
    assert est == lo == hi == math.inf


def test_labels_round_trip():
    assert parse_label(agent_label("N3+N7+N23", "learned", True)) == ("N3+N7+N23", "learned", True)
    assert parse_label(agent_label("N7", "static", False)) == ("N7", "static", False)
    assert parse_label("N7") is None
