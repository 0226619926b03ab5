"""Agents (horde.agents): configs, names, the API door, off-policy learning, N90 memory."""
import numpy as np
import pytest

from horde.agents import AgentConfig, BrownianAgent, NeoRLAgent, agent_generator, make_agent


def test_config_defaults_and_names():
    c = AgentConfig()
    assert (c.name, c.alpha, c.gamma, c.terminate, c.scale, c.epsilon) == (
        "N3+N7+N23", 0.1, 0.9, True, "area", 0.0)
    assert c.resolutions == (3, 7, 23)
    assert AgentConfig("N90").resolutions == (90,)
    assert AgentConfig("brownian").is_brownian and AgentConfig("brownian").resolutions == ()
    assert AgentConfig.from_dict(c.to_dict()) == c


@pytest.mark.parametrize("kwargs,match", [
    (dict(name="N0"), "name"), (dict(name="N3+N3"), "twice"), (dict(name="N3++N7"), "empty"),
    (dict(name="garbage"), "name"), (dict(name=7), "name"),
    (dict(alpha=0.0), r"alpha=0.0 out of range \(0"), (dict(alpha=1.5), "alpha"),
    (dict(gamma=-0.1), "gamma"), (dict(gamma=float("nan")), "gamma"),
    (dict(epsilon=2), "epsilon"), (dict(alpha="0.1"), "alpha"),
    (dict(terminate="yes"), "terminate"), (dict(scale="square"), "scale"),
])
def test_config_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AgentConfig(**kwargs)


def test_agent_generator_per_contract():
    g = agent_generator(42)
    ref = np.random.Generator(np.random.PCG64(np.random.SeedSequence(42, spawn_key=(0,))))
    assert g.random() == ref.random()
    assert agent_generator(42).random() != np.random.Generator(np.random.PCG64(42)).random()


def test_make_agent():
    a = make_agent(AgentConfig("N3+N7", alpha=0.2, scale="n"), (226.0, 226.0), seed=1)
    assert isinstance(a, NeoRLAgent) and a.resolutions == (3, 7) and a.alpha == 0.2
    assert a.scales.tolist() == [3.0, 7.0] and a.num_learners == 58
    assert isinstance(make_agent(AgentConfig("brownian"), seed=1), BrownianAgent)


def _obs(x, y, creeps=((10.0, 10.0, 1.0),)):
    return np.array([x, y, 0.0, 0.0] + [v for c in creeps for v in c])


def test_learn_respects_transition_and_board_reset():
    agent = NeoRLAgent((7,), seed=0)
    before = agent.q.copy()
    # status 2 (dead board): no transition at all
    assert not agent.learn(_obs(5, 5), 2, _obs(113, 113), {"transition": False, "board_reset": True})
    assert np.array_equal(agent.q, before) and agent.steps == 0
    # a winning step: the next observation shows the reset board (centre); s' is the post-move spot
    info = {"transition": True, "board_reset": True, "player_before_reset": np.array([40.0, 5.0])}
    assert agent.learn(_obs(5, 5), 2, _obs(113, 113), info)
    q = agent.table("N7")
    assert q[0, 2, 1] == pytest.approx(0.1)  # entered cell [0,1]: c = 1 for learner 1
    assert q[0, 2, 24] == 0.0  # not the centre cell the reset moved the player to
    with pytest.raises(ValueError, match="player_before_reset"):
        agent.learn(_obs(5, 5), 2, _obs(113, 113), {"transition": True, "board_reset": True})
    with pytest.raises(ValueError, match="NOOP"):
        agent.learn(_obs(5, 5), 4, _obs(6, 6))


def test_act_follows_superposition():
    agent = NeoRLAgent((3,), seed=0)
    # learner of the top-left cell prefers "left" from the centre cell
    agent.learner("N3[0,0]")[4] = [0.0, 1.0, 0.0, 0.0]
    assert agent.act(_obs(113, 113, [(10.0, 10.0, 1.0)])) == 1
    # a BAD creep there repels: "left" is now the worst, the other three tie
    acts = {agent.act(_obs(113, 113, [(10.0, 10.0, -1.0)])) for _ in range(100)}
    assert acts == {0, 2, 3}


def test_learners_learn_off_policy_under_brownian_behaviour():
    from envs.waterworld.params import GameParams
    from experiments.jobs.run import run

    # epsilon = 1: every action a uniform random thrust (Brownian motion), while
    # every learner learns its greedy value off-policy from the same transitions.
    r = run(GameParams(), AgentConfig("N3", epsilon=1.0), 60_000, seed=5, keep_agent=True)
    agent = r.agent
    assert abs(int(r.reward.sum())) < 150  # Brownian control gains nothing
    v = agent.value_map("N3[1,1]")
    # its own cell peaks, then the four neighbours, then the corners (two moves away)
    assert v.argmax() == 4 and min(v[0, 1], v[1, 0], v[1, 2], v[2, 1]) > max(v[0, 0], v[0, 2],
                                                                            v[2, 0], v[2, 2]) > 0
    q = agent.learner("N3[1,1]")
    # from the four neighbours of the centre, thrusting toward it beats thrusting away
    # (thrusts: 0 up, 1 left, 2 right, 3 down; cells row-major)
    for cell, toward, away in [(1, 3, 0), (3, 2, 1), (5, 1, 2), (7, 0, 3)]:
        assert q[cell, toward] > q[cell, away]
    corner = agent.value_map("N3[0,0]")
    assert corner[0, 0] > corner[1, 1] > corner[2, 2]

    # the API door: a BrownianAgent drives the body, the NeoRLAgent only learns
    from envs.waterworld import WaterWorldEnv
    env = WaterWorldEnv()
    obs, _ = env.reset(seed=1)
    driver, learner = BrownianAgent(seed=1), NeoRLAgent((3,), extent=env.params.extent)
    for _ in range(2000):
        a = driver.act(obs)
        nxt, _, _, _, info = env.step(a)
        learner.learn(obs, a, nxt, info)
        obs = nxt
    assert learner.steps == 2000 and learner.value_map("N3[1,1]")[1, 1] > 0.5


def test_n90_tables_are_one_buffer_never_copied():
    def rss():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * 4096

    r0 = rss()
    agent = NeoRLAgent((90,), seed=0)
    assert agent.q.nbytes == 90**4 * 4 * 4 == 1_049_760_000  # 1.05 GB
    t = agent.table("N90")
    assert t.shape == (8100, 4, 8100) and np.shares_memory(t, agent.q) and t.base is not None
    assert np.shares_memory(agent.learner("N90[45,45]"), agent.q)
    obs = _obs(100.0, 100.0, [(50.0, 60.0, 1.0)] * 8)
    for i in range(20):
        a = agent.act(obs)
        nxt = _obs(100.0 + i, 100.0, [(50.0, 60.0, 1.0)] * 8)
        agent.learn(obs, a, nxt)
        obs = nxt
    assert agent.learner("N90[45,45]").max() > 0 or agent.table("N90").max() > 0
    assert np.shares_memory(agent.table("N90"), agent.q)
    # zero pages are taken lazily and nothing was copied: far below 1 GB resident
    assert rss() - r0 < 200 * 2**20
