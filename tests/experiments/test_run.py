"""The fast door (experiments.jobs.run) against the API door, and the RunResult contract."""
import numpy as np
import pytest

from envs.waterworld import WaterWorldEnv
from envs.waterworld.params import GameParams
from experiments.jobs.run import RunResult, run
from horde.agents import AgentConfig, make_agent


def _api_door(name, steps, seed, **game):
    env = WaterWorldEnv(**game)
    obs, _ = env.reset(seed=seed)
    agent = make_agent(AgentConfig(name), env, seed)
    rewards = np.zeros(steps, dtype=np.int8)
    for t in range(steps):
        a = agent.act(obs)
        nxt, r, _, _, info = env.step(a)
        agent.learn(obs, a, nxt, info)
        obs = nxt
        rewards[t] = r
    return rewards, env, agent


@pytest.mark.parametrize("name,creeps", [("N3+N7+N23", 8), ("brownian", 8), ("N7v3", 8),
                                         ("N3+N7v3+N23", 8), ("N7v3+N5", 1), ("O11", 8),
                                         ("N3+N7+N23+O11", 1), ("N7v3+O11v5", 3)])
def test_fast_door_equals_api_door(name, creeps):
    steps, seed = 5000, 11
    fast = run(GameParams(num_creeps=creeps), AgentConfig(name), steps, seed, keep_agent=True)
    rewards, env, agent = _api_door(name, steps, seed, num_creeps=creeps)
    assert np.array_equal(fast.reward, rewards)
    assert (fast.good, fast.bad, fast.resets) == (env.state.good, env.state.bad, env.state.resets)
    assert fast.agent.steps == agent.steps
    if name != "brownian":
        assert fast.reward.any() and np.array_equal(fast.agent.q, agent.q)
        assert fast.agent.rng.bit_generator.state == agent.rng.bit_generator.state


def test_run_result_contract():
    r = run(GameParams(), AgentConfig("N7"), 3000, 0)
    assert isinstance(r, RunResult) and r.agent is None
    assert r.reward.dtype == np.int8 and r.reward.shape == (3000,)
    assert isinstance(r.good, int) and isinstance(r.bad, int) and isinstance(r.resets, int)
    assert r.seconds > 0
    total = int(r.reward.sum(dtype=np.int64))
    assert total - (r.good - r.bad) in {5 * k for k in range(r.resets + 1)}  # wins pay +5


def test_same_seed_same_run_other_seed_other_run():
    a = run(GameParams(), AgentConfig("N3+N7"), 4000, 7)
    b = run(GameParams(), AgentConfig("N3+N7"), 4000, 7)
    c = run(GameParams(), AgentConfig("N3+N7"), 4000, 8)
    assert np.array_equal(a.reward, b.reward) and not np.array_equal(a.reward, c.reward)


def test_agents_beat_brownian_quickly():
    # not the paper's claim (that needs 150,000 steps), only a smoke check that learning helps
    neo = run(GameParams(), AgentConfig("N3+N7+N23"), 40_000, 2)
    rnd = run(GameParams(), AgentConfig("brownian"), 40_000, 2)
    assert neo.reward.sum(dtype=np.int64) > rnd.reward.sum(dtype=np.int64) + 50


@pytest.mark.parametrize("kwargs,match", [
    (dict(steps=-1), "steps"), (dict(seed=-3), "seed"), (dict(seed=1.5), "seed"),
    (dict(game_params=GameParams(noop=True)), "noop"),
    (dict(game_params=GameParams(reward_good=0.5)), "int8"),
])
def test_run_rejects_bad_arguments(kwargs, match):
    args = dict(game_params=GameParams(), agent_config=AgentConfig("N3"), steps=10, seed=0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        run(**args)


def test_bench_agent_in_fresh_process():
    from experiments.jobs.bench import bench_agent_in_child, parse_agents

    rec = bench_agent_in_child("N3", 3000)
    assert set(rec) == {"agent", "steps", "seconds", "steps_per_s", "peak_rss_mb"}
    assert rec["agent"] == "N3" and rec["steps"] == 3000 and rec["steps_per_s"] > 0
    assert parse_agents("brownian, N3+N7") == ["brownian", "N3+N7"]
    with pytest.raises(ValueError, match="twice"):
        parse_agents("N3+N3")
