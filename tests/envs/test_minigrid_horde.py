"""A horde on MiniGrid through its adapter (horde.navigation, envs.minigrid): it learns."""
import numpy as np
import pytest

from envs.minigrid import MiniGridAdapter
from envs.waterworld import WaterWorldEnv
from envs.waterworld.adapter import WaterWorldAdapter
from experiments.jobs.nav_run import make_env, play
from horde.navigation import make_navigator

ENV = "MiniGrid-Empty-5x5-v0"


def _evaluate(nav, episodes=20, seed=1000):
    env = make_env(ENV)
    log, _ = play(env, MiniGridAdapter(env), nav.greedy(), None, episodes, seed, learn=False)
    return np.array(log.success), np.array(log.length)


def test_a_horde_on_empty_5x5_learns_to_reach_the_goal():
    env = make_env(ENV)
    nav = make_navigator("N5h4", MiniGridAdapter(env), seed=0)
    success0, length0 = _evaluate(nav)  # untrained: all values 0, every choice a tie
    log, _ = play(env, MiniGridAdapter(env), nav, 2000, None, 0)
    success1, length1 = _evaluate(nav)
    assert success1.all() and success1.size == 20  # the goal in each of 20 greedy episodes
    assert success0.sum() < 20 and length1.mean() < length0.mean() / 4
    assert length1.max() <= 10  # the shortest way is 5 steps; the greedy one found is near it
    assert len(log) > 50 and np.mean(log.length[-20:]) < np.mean(log.length[:20])


def test_a_navigator_refuses_what_the_body_cannot_feed():
    env = make_env(ENV)
    with pytest.raises(ValueError, match="no velocity"):
        make_navigator("N5v3", MiniGridAdapter(env))
    with pytest.raises(ValueError, match="static"):
        from horde.agents import AgentConfig
        make_navigator(AgentConfig("N5h4", priorities="learned"), MiniGridAdapter(env))
    with pytest.raises(ValueError, match="no heading"):
        make_navigator("N7h4", WaterWorldAdapter(WaterWorldEnv()))


@pytest.mark.parametrize("name", ["N3+N7+N23", "N7v3", "N7v3+O11v5"])
def test_on_waterworld_the_neutral_door_plays_the_fast_loop_bit_for_bit(name):
    from envs.waterworld.params import GameParams
    from experiments.jobs.run import run
    from horde.agents import AgentConfig
    from horde.observation import Observation

    steps, seed = 4000, 11
    fast = run(GameParams(), AgentConfig(name), steps, seed, keep_agent=True)
    env = WaterWorldEnv()
    ad = WaterWorldAdapter(env)
    nav = make_navigator(name, ad, seed)
    o = Observation(ad.num_eois)
    obs, info = env.reset(seed=seed)
    ad.begin(obs, info, o)
    rewards = np.zeros(steps, dtype=np.int8)
    for t in range(steps):
        a = nav.act(o)
        obs, r, terminated, truncated, info = env.step(ad.actions[a])
        ad.after(obs, r, terminated, truncated, info, o)
        nav.learn(o, a)
        ad.observe(obs, o)
        rewards[t] = r
    assert fast.reward.any() and np.array_equal(fast.reward, rewards)
    assert np.array_equal(fast.agent.q, nav.agent.q) and fast.agent.steps == nav.agent.steps
