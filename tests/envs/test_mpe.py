"""The MPE adapter (envs.mpe) on hand-made worlds, and one horde per agent through the real
mpe2 ParallelEnv (experiments.jobs.mpe_run)."""
import numpy as np
import pytest

from envs.mpe import ACTIONS, ALL_ACTIONS, HALF_WIDTH, MOVES, NEIGHBOURHOOD, MPEAdapter, claims
from experiments.jobs.mpe_run import make_env, member_seed, play, run
from horde.adapter import check_adapter
from horde.cells import cell_of
from horde.observation import Observation


def _place(env, agents=(), landmarks=()):
    """Put the world's agents and landmarks where a test wants them, at rest."""
    w = env.unwrapped.world
    for a, p in zip(w.agents, agents):
        a.state.p_pos = np.array(p, dtype=np.float64)
        a.state.p_vel = np.zeros(2)
    for m, p in zip(w.landmarks, landmarks):
        m.state.p_pos = np.array(p, dtype=np.float64)


def _obs(env, agent):
    return env.unwrapped.observe(agent)


def test_agent_beyond_the_clip_edge_is_in_the_edge_cell_and_the_landmark_is_an_eoi():
    env = make_env("simple_v3")
    env.reset(seed=0)
    _place(env, agents=[(2.0, -3.0)], landmarks=[(0.5, 0.25)])
    ad = MPEAdapter(env, "agent_0")
    check_adapter(ad)
    o = Observation(ad.num_eois)
    ad.begin(_obs(env, "agent_0"), {}, o)
    assert o.body[:4].tolist() == [2.0 + HALF_WIDTH, -3.0 + HALF_WIDTH, 0.0, 0.0]
    ex, ey = ad.extent
    assert ex == ey == 2 * HALF_WIDTH and ad.clips
    # the place maps clip: beyond the extent's corner is the corner cell (col n-1, row 0)
    for n in (7, 15):
        assert cell_of(o.body[0], o.body[1], n, ex, ey) == n - 1
    # the landmark, from the observation (relative to the agent) plus the agent's position
    assert np.allclose(o.eois[0], [0.5 + HALF_WIDTH, 0.25 + HALF_WIDTH, 0.0])
    assert ad.kinds == ("landmark",) and ad.kind_weights == (1.0,)
    # col floor(2 / 3 * 15) = 10, row floor(1.75 / 3 * 15) = 8
    assert cell_of(o.eois[0, 0], o.eois[0, 1], 15, ex, ey) == 8 * 15 + 10


def test_simple_success_is_the_landmark_neighbourhood_reached():
    env = make_env("simple_v3")
    env.reset(seed=0)
    ad = MPEAdapter(env, "agent_0")
    o = Observation(1)
    _place(env, agents=[(0.0, 0.0)], landmarks=[(0.3, 0.0)])
    ad.begin(_obs(env, "agent_0"), {}, o)
    obs, r, te, tr, _ = env.step({"agent_0": 0})  # no-op: stays 0.3 away
    ad.after(obs["agent_0"], r["agent_0"], te["agent_0"], tr["agent_0"], {}, o)
    assert not ad.success(0, False, True, {})
    _place(env, agents=[(0.3 - NEIGHBOURHOOD / 2, 0.0)])
    obs, r, te, tr, _ = env.step({"agent_0": 0})
    ad.after(obs["agent_0"], r["agent_0"], te["agent_0"], tr["agent_0"], {}, o)
    assert ad.success(0, False, True, {})
    assert o.body_t[0] == pytest.approx(0.3 - NEIGHBOURHOOD / 2 + HALF_WIDTH)
    ad.begin(_obs(env, "agent_0"), {}, o)  # a new episode forgets it
    assert not ad.success(0, False, True, {})


def test_claims_match_the_closest_pairs_first():
    agents = np.array([[0.0, 0.0], [1.0, 0.0], [0.15, 0.0]])
    landmarks = np.array([[0.1, 0.0], [0.9, 0.0], [5.0, 5.0]])
    # agent 2 is closest to landmark 0 (0.05), agent 1 to landmark 1; agent 0 gets what is left
    assert claims(agents, landmarks).tolist() == [2, 1, 0]
    assert claims(agents[:1], landmarks).tolist() == [0]
    assert claims(agents, landmarks[:1]).tolist() == [-1, -1, 0]


def test_spread_eois_under_both_rules():
    env = make_env("simple_spread_v4")
    env.reset(seed=0)
    _place(env, agents=[(0.0, 0.0), (1.0, 0.0), (0.15, 0.0)],
           landmarks=[(0.1, 0.0), (0.9, 0.0), (-1.0, -1.0)])
    for rule, kinds, want in (("all", ("landmark", "agent"), [0, 0, 0, 1, 1]),
                              ("claim", ("claimed", "landmark", "agent"), [1, 1, 0, 2, 2])):
        ad = MPEAdapter(env, "agent_0", rule=rule)
        assert ad.kinds == kinds and ad.num_eois == 5
        o = Observation(ad.num_eois)
        ad.begin(_obs(env, "agent_0"), {}, o)
        assert o.eois[:, 2].tolist() == want
        # landmarks first, then the other agents in world order, in the maps' frame
        assert np.allclose(o.eois[:, :2] - HALF_WIDTH,
                           [[0.1, 0.0], [0.9, 0.0], [-1.0, -1.0], [1.0, 0.0], [0.15, 0.0]])
    weights = dict(zip(ad.kinds, ad.kind_weights))
    assert weights["claimed"] > 0 and weights["agent"] < 0
    # agent_2 claims landmark 0, the closest to it
    ad2 = MPEAdapter(env, "agent_2", rule="claim")
    o = Observation(5)
    ad2.begin(_obs(env, "agent_2"), {}, o)
    assert o.eois[:3, 2].tolist() == [0, 1, 1]


def test_the_no_op_is_a_horde_action_when_asked_for():
    """By default the horde has the four moves (chosen over all five on the selection seed,
    docs/environments.md); with ALL_ACTIONS horde action 0 is MPE's no-op: an agent at rest
    that takes it stays put, and one that pushes right moves right."""
    from experiments.jobs.mpe_run import adapters_for

    env = make_env("simple_v3")
    env.reset(seed=0)
    assert MPEAdapter(env, "agent_0").actions == ACTIONS == MOVES == (1, 2, 3, 4)
    (ad,) = adapters_for(env, actions=ALL_ACTIONS)
    assert ad.actions == (0, 1, 2, 3, 4)
    assert ad.action_names == ("none", "left", "right", "down", "up")
    _place(env, agents=[(0.2, -0.4)], landmarks=[(1.0, 1.0)])
    for _ in range(2):
        env.step({"agent_0": ad.env_action(0)})
    assert np.array_equal(ad.position(), [0.2, -0.4])
    for _ in range(2):  # MPE moves the body with the velocity of the step before
        env.step({"agent_0": ad.env_action(2)})  # right
    assert ad.position()[0] > 0.2 and ad.position()[1] == -0.4


def test_the_adapter_refuses_what_it_cannot_read():
    with pytest.raises(ValueError, match="agent_7"):
        MPEAdapter(make_env("simple_v3"), "agent_7")
    with pytest.raises(ValueError, match="rule"):
        MPEAdapter(make_env("simple_spread_v4"), "agent_0", rule="nearest")
    with pytest.raises(ValueError, match="mpe2 env"):
        MPEAdapter(object())
    from mpe2 import simple_spread_v4

    partial = simple_spread_v4.parallel_env(num_landmark_neighbors=2)
    with pytest.raises(ValueError, match="num_landmark_neighbors"):
        MPEAdapter(partial, "agent_0")


def test_the_runners_env_passes_parallel_api_test():
    from pettingzoo.test import parallel_api_test

    parallel_api_test(make_env("simple_spread_v4"), num_cycles=50)
    parallel_api_test(make_env("simple_v3"), num_cycles=50)


def test_member_seeds_differ_per_member_and_run():
    seeds = {member_seed(0, "N7", i, j) for i in range(3) for j in range(3)}
    assert len(seeds) == 9
    assert member_seed(0, "N7", 1, 2) == member_seed(0, "N7", 1, 2) != member_seed(1, "N7", 1, 2)


def test_hordes_are_independent():
    """Agent 1's learning rate changes agent 1's tables only. The hordes explore with
    epsilon 1 (each from its own generator), so the actions, and with them every
    transition, are the same whatever the tables hold."""
    from experiments.jobs.mpe_run import adapters_for, make_members
    from horde.agents import AgentConfig

    tables = []
    for alpha1 in (0.1, 0.5):
        env = make_env("simple_spread_v4")
        ads = adapters_for(env)
        cfgs = [AgentConfig(name="N7v3", velocity_max=2.0, epsilon=1.0, alpha=a)
                for a in (0.1, alpha1, 0.1)]
        members = make_members(cfgs, ads, [11, 12, 13])
        play(env, ads, members, 300, None, 5)
        tables.append([m.agent.q.copy() for m in members])
    (a0, a1, a2), (b0, b1, b2) = tables
    assert np.array_equal(a0, b0) and np.array_equal(a2, b2)
    assert a0.any() and not np.array_equal(a1, b1)


def test_a_run_is_a_function_of_its_seeds():
    a = run("simple_spread_v4", "N7v3", 200, 3, eval_episodes=2)
    b = run("simple_spread_v4", "N7v3", 200, 3, eval_episodes=2)
    assert a.episodes.ret == b.episodes.ret and a.evaluation.ret == b.evaluation.ret
    assert len(a.episodes) == 8 and a.tail == 0 and len(a.evaluation) == 2
    assert np.array_equal(np.cumsum(a.episodes.length), a.episodes.end)
    c = run("simple_spread_v4", "N7v3", 200, 4)
    assert a.episodes.ret != c.episodes.ret
    assert len(ACTIONS) == len(MPEAdapter(make_env("simple_v3")).actions)


@pytest.mark.slow
def test_three_hordes_learn_on_simple_spread():
    """Three hordes (one per agent) after 2,000 world steps of learning play better greedy
    episodes than the same hordes untrained (whose zero tables make every choice a tie
    broken at random), on the same 20 evaluation episodes: on average over three seeds, and
    on at least two of them (measured: team-return gains +5.4, -2.0, +6.0)."""
    from experiments.config import MPE_HORDE
    from experiments.jobs.mpe_run import adapters_for, make_members

    gains = []
    for seed in range(3):
        env, ev = make_env("simple_spread_v4"), make_env("simple_spread_v4")
        ads, eads = adapters_for(env, "claim"), adapters_for(ev, "claim")
        members = make_members(MPE_HORDE, ads, [member_seed(seed, MPE_HORDE, 0, j) for j in range(3)])
        before, _ = play(ev, eads, [m.greedy() for m in members], None, 20, 1000 + seed, learn=False)
        play(env, ads, members, 2000, None, seed)
        after, _ = play(ev, eads, [m.greedy() for m in members], None, 20, 1000 + seed, learn=False)
        gains.append(np.mean(after.ret) - np.mean(before.ret))
    assert np.mean(gains) > 0 and sum(g > 0 for g in gains) >= 2, gains
