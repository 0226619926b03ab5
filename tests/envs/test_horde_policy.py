"""The horde through PettingZoo's dicts gives the fast loop's results, bit for bit."""
import numpy as np
import pytest

from envs.horde_env import ARBITER, WaterWorldHordeEnv
from envs.waterworld import GameParams
from experiments.jobs.pettingzoo_policy import HordePolicy, play
from experiments.jobs.run import run
from horde.agents import AgentConfig
from horde.learners import allocate_tables, learn_learners, table_offsets, update_map


def through_the_dicts(config, steps, seed, **env_kwargs):
    env = WaterWorldHordeEnv(maps=config.name, velocity_max=config.velocity_max,
                             object_vector_keep=config.object_vector_keep, **env_kwargs)
    policy = HordePolicy(env, config, seed=seed)
    return play(env, policy, steps, seed=seed), policy


def test_reward_trace_equals_the_fast_loop_5000_steps_588_agents():
    config = AgentConfig()  # N3+N7+N23: 587 learners + the arbiter
    trace, policy = through_the_dicts(config, 5000, seed=0)
    fast = run(GameParams(), config, 5000, 0, keep_agent=True)
    assert np.array_equal(trace, fast.reward.astype(np.float64))
    assert np.array_equal(policy.agent.q, fast.agent.q)  # the very same tables
    assert policy.agent.steps == fast.agent.steps
    assert np.abs(trace).sum() > 50  # captures happened


@pytest.mark.parametrize("config, creeps, seed", [
    (AgentConfig(name="N3+N7+N23"), 1, 0),  # one creep: many board resets and dead boards
    (AgentConfig(name="N7", terminate=False, scale="one"), 8, 11),
    (AgentConfig(name="N5+N9", epsilon=0.2, gamma=0.5, alpha=0.3, scale="n"), 3, 12),
    (AgentConfig(name="N3+N7v3+N23", velocity_max=1000.0), 1, 0),  # across resets, dead boards
    (AgentConfig(name="N7v3+N10v2", velocity_max=300.0, scale="n"), 8, 4),
    (AgentConfig(name="O11"), 8, 2),  # object-vector cells: C streams per learner
    (AgentConfig(name="N3+N7+N23+O11"), 1, 5),  # one stream: many resets and dead boards
    (AgentConfig(name="N7v3+O11v5", scale="n"), 3, 5),
    (AgentConfig(name="N3+O7", object_vector_keep=3), 8, 6),  # every O learner an agent
    (AgentConfig(name="O7v2+N5", object_vector_keep=1), 2, 7),  # 9 of the 49 kept
])
def test_reward_trace_equals_the_fast_loop_across_options(config, creeps, seed):
    trace, policy = through_the_dicts(config, 3000, seed=seed, num_creeps=creeps)
    fast = run(GameParams(num_creeps=creeps), config, 3000, seed, keep_agent=True)
    assert np.array_equal(trace, fast.reward.astype(np.float64))
    assert np.array_equal(policy.agent.q, fast.agent.q)
    assert policy.agent.steps == fast.agent.steps
    if creeps == 1:
        assert fast.resets > 20 and fast.agent.steps < 3000  # dead boards taught nothing


@pytest.mark.parametrize("terminate", [True, False])
def test_cumulant_update_is_horde_update_map_bit_for_bit(terminate):
    rng = np.random.default_rng(0)
    res = (3, 7)
    qoff = table_offsets(res)
    q_ref = allocate_tables(res)
    q_ref[:] = rng.normal(size=q_ref.size).astype(np.float32)
    q = q_ref.copy()
    alpha, gamma = np.float32(0.1), np.float32(0.9)
    y = np.zeros(49, dtype=np.float32)
    base = np.concatenate([np.full(n * n, qoff[m]) for m, n in enumerate(res)]).astype(np.int64)
    cells = np.concatenate([np.full(n * n, n * n) for n in res]).astype(np.int64)
    cell = np.concatenate([np.arange(n * n) for n in res]).astype(np.int64)
    for _ in range(200):
        s_tm1 = [int(rng.integers(n * n)) for n in res]
        s_t = [int(rng.integers(n * n)) for n in res]
        a = int(rng.integers(4))
        for m, n in enumerate(res):
            update_map(q_ref, qoff[m], n * n, s_tm1[m], a, s_t[m], s_t[m], alpha, gamma, terminate,
                           y)
        per_s_tm1 = np.concatenate([np.full(n * n, s) for n, s in zip(res, s_tm1)])
        per_s_t = np.concatenate([np.full(n * n, s) for n, s in zip(res, s_t)])
        c = (cell == per_s_t).astype(np.float32)  # the env's place-cell rewards
        learn_learners(q, base, cells, cell, per_s_tm1, a, per_s_t, c, alpha, gamma, terminate)
    assert np.array_equal(q.view(np.uint32), q_ref.view(np.uint32))


def test_policy_and_env_must_keep_the_same_learners():
    env = WaterWorldHordeEnv(maps="O7", object_vector_keep=1)
    with pytest.raises(ValueError, match="object_vector_keep=0 must be the env's object_vector_keep=1"):
        HordePolicy(env, AgentConfig("O7"), seed=0)
    assert HordePolicy(env, seed=0).agent.num_learners == 9  # by default the env's


def test_policy_answers_every_agent_and_learns_from_the_reward_dict():
    env = WaterWorldHordeEnv(resolutions=(3,))
    policy = HordePolicy(env, "N3", seed=0)
    obs, infos = env.reset(seed=0)
    policy.reset(obs, infos)
    actions = policy.act(obs)
    assert set(actions) == set(env.agents)
    assert all(isinstance(a, int) and 0 <= a < 4 for a in actions.values())
    obs, rewards, *_, infos = env.step(actions)
    # A wrapper may pay differently: the learners learn what the dict says.
    rewards = dict.fromkeys(rewards, 0.0)
    policy.learn(obs, rewards, infos)
    assert not policy.agent.q.any()  # no reward anywhere yet: every target is 0
    actions = policy.act(obs)
    obs, rewards, *_, infos = env.step(actions)
    policy.learn(obs, rewards, infos)
    assert policy.agent.q.any()
    assert np.isfinite(policy.arrow).all() and policy.qtot.shape == (4,)


def test_policy_refuses_other_maps_and_noop():
    env = WaterWorldHordeEnv(resolutions=(3, 7))
    with pytest.raises(ValueError, match="maps"):
        HordePolicy(env, "N3+N7+N23", seed=0)
    with pytest.raises(ValueError, match="maps"):
        HordePolicy(env, "brownian", seed=0)
    with pytest.raises(ValueError, match="noop"):
        HordePolicy(WaterWorldHordeEnv(resolutions=(3,), noop=True), "N3", seed=0)
    policy = HordePolicy(env, seed=0)  # the env's maps by default
    assert policy.config.name == "N3+N7"
    obs, _ = env.reset(seed=0)
    with pytest.raises(RuntimeError, match="act"):
        policy.learn(obs, {}, {ARBITER: {"board_reset": False, "transition": True}})


def test_demo_and_bench_smoke(capsys):
    from experiments.jobs import pettingzoo_demo
    from experiments.cli import main

    r = pettingzoo_demo.demo("N3+N7", steps=300, seed=1, check=True, progress=False)
    assert r["identical_to_fast_loop"] and r["agents"] == 1 + 9 + 49
    assert r["learner_rewards"] == {"N3": 300, "N7": 300}  # one per map and step
    b = pettingzoo_demo.bench_pettingzoo(steps=200, agent="N3+N7")
    assert set(b) == {"agent", "steps", "seconds", "steps_per_s", "peak_rss_mb"}
    assert b["agent"] == "N3+N7:pettingzoo" and b["steps"] == 200
    assert main(["pettingzoo", "--agent", "N3", "--steps", "200", "--check", "--quiet"]) == 0
    assert "identical to the fast loop" in capsys.readouterr().out


def test_policy_kernels_are_keyed_to_the_horde_files_they_inline():
    from experiments.jobs import pettingzoo_policy
    from horde._jit import source_salt
    from horde.maps import KERNEL_MODULES

    salt = source_salt(*KERNEL_MODULES, "horde.learners", "horde.arbiter")
    for kernel in (pettingzoo_policy.horde_act,):
        assert salt in [c.cell_contents for c in kernel.py_func.__closure__ or ()]


def test_bench_env_lasts_as_long_as_the_benchmark(monkeypatch):
    # The env's default max_cycles (150,000) once truncated `horde bench --steps 5000000`.
    from experiments.jobs import pettingzoo_demo

    made = []
    real = pettingzoo_demo._make

    def spy(*args, **kwargs):
        env, policy = real(*args, **kwargs)
        made.append(env.unwrapped.max_cycles if hasattr(env, "unwrapped") else env.max_cycles)
        return env, policy

    monkeypatch.setattr(pettingzoo_demo, "_make", spy)
    r = pettingzoo_demo.bench_pettingzoo(steps=250, agent="N3")
    assert r["steps"] == 250 and made[-1] == 250
