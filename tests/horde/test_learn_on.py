"""learn_on: every step (default, today's rule) or only when the body's cell in a map changed."""
import numpy as np
import pytest

from horde.agents import AgentConfig, NeoRLAgent, make_agent
from horde.learners import allocate_tables, learn_streams, table_offsets
from horde.maps import Board, MapArrays

RES = (3, 7)
MI = MapArrays(RES, Board()).mi


def learn_maps(q, qoff, ns, s_tm1, a, s_t, alpha, gamma, terminate, y, only_on_change=False):
    """One place-map transition per map through learn_streams (state = target = the cell)."""
    col = np.ascontiguousarray
    st_tm1, st_t = col(s_tm1[:, None]), col(s_t[:, None])
    learn_streams(q, MI, st_tm1, st_tm1, a, st_t, st_t, np.ones(len(ns), dtype=np.int64), alpha,
                  gamma, terminate, y, only_on_change)


NS = np.array(RES, dtype=np.int64)


def _tables(seed=0):
    q = allocate_tables(RES)
    q[:] = np.random.default_rng(seed).normal(size=q.size).astype(np.float32)
    return q


def _learn(q, s_tm1, s_t, only_on_change, a=2):
    y = np.zeros(49, dtype=np.float32)
    learn_maps(q, table_offsets(RES), NS, np.array(s_tm1, dtype=np.int64), a,
               np.array(s_t, dtype=np.int64), np.float32(0.1), np.float32(0.9), True, y, only_on_change)


def test_a_map_whose_cell_did_not_change_is_silent():
    qoff = table_offsets(RES)
    q0 = _tables()
    q = q0.copy()
    _learn(q, [4, 10], [4, 11], True)  # N3's cell stays 4, N7's moves 10 -> 11
    assert np.array_equal(q[qoff[0]:qoff[1]], q0[qoff[0]:qoff[1]])  # N3 learnt nothing
    every = q0.copy()
    _learn(every, [4, 10], [4, 11], False)
    assert np.array_equal(q[qoff[1]:], every[qoff[1]:])  # N7 learnt exactly as every step
    assert not np.array_equal(every[qoff[0]:qoff[1]], q0[qoff[0]:qoff[1]])  # ... where N3 would learn
    still = q0.copy()
    _learn(still, [4, 10], [4, 10], True)
    assert np.array_equal(still, q0)  # no cell changed: no learner learnt


def test_default_flag_is_todays_update():
    a, b = _tables(1), _tables(1)
    y = np.zeros(49, dtype=np.float32)
    args = (table_offsets(RES), NS, np.array([1, 5], dtype=np.int64), 3, np.array([1, 5], dtype=np.int64),
            np.float32(0.1), np.float32(0.9), True, y)
    learn_maps(a, *args)  # the call of every existing caller
    learn_maps(b, *args, False)
    assert np.array_equal(a, b) and not np.array_equal(a, _tables(1))


def _obs(x, y):
    return np.array([x, y, 0.0, 0.0, 200.0, 200.0, 1.0])


def test_agent_learns_only_on_a_cell_change():
    agent = NeoRLAgent(RES, extent=(226.0, 226.0), seed=0, learn_on="cell_change")
    assert agent.config.learn_on == "cell_change"
    # 100 -> 101 px stays in N3's and N7's cell: nothing is learnt (the step still counts)
    assert agent.learn(_obs(100.0, 100.0), 1, _obs(101.0, 100.0)) is True
    assert agent.steps == 1 and not agent.q.any()
    # 100 -> 99: N7's cell changes (226 / 7 = 32.3 px per cell: 96.9 is a border), N3's does not
    agent.learn(_obs(97.5, 100.0), 1, _obs(96.5, 100.0))
    n3 = agent.table("N3")
    assert not n3.any() and agent.table("N7").any()
    everyday = NeoRLAgent(RES, extent=(226.0, 226.0), seed=0)
    everyday.learn(_obs(100.0, 100.0), 1, _obs(101.0, 100.0))
    assert everyday.table("N3").any() and everyday.table("N7").any()


def test_a_velocity_change_alone_is_no_cell_change():
    agent = NeoRLAgent("N3v3", extent=(226.0, 226.0), seed=0, learn_on="cell_change")
    still = np.array([100.0, 100.0, 0.0, 0.0, 200.0, 200.0, 1.0])
    fast = np.array([100.0, 100.0, 340.0, 0.0, 200.0, 200.0, 1.0])  # same cell, other velocity
    agent.learn(still, 2, fast)
    assert agent.steps == 1 and not agent.q.any()
    everyday = NeoRLAgent("N3v3", extent=(226.0, 226.0), seed=0)
    everyday.learn(still, 2, fast)
    assert everyday.q.any()


def test_learn_on_is_part_of_the_config_and_refused_when_unknown():
    assert AgentConfig().learn_on == "step"
    assert make_agent(AgentConfig(name="N7", learn_on="cell_change")).config.learn_on == "cell_change"
    assert AgentConfig.from_dict(AgentConfig(learn_on="cell_change").to_dict()).learn_on == "cell_change"
    with pytest.raises(ValueError, match="learn_on='sometimes': must be one of 'step', 'cell_change'"):
        AgentConfig(learn_on="sometimes")
    with pytest.raises(ValueError, match="learn_on"):
        NeoRLAgent(RES, learn_on="sometimes")


def test_checkpoint_keeps_learn_on(tmp_path):
    from horde import checkpoint

    agent = make_agent(AgentConfig(name="N3", learn_on="cell_change"), seed=1)
    agent.learn(_obs(10.0, 10.0), 2, _obs(90.0, 10.0))
    checkpoint.save(agent, tmp_path / "a.agent.npz")
    back = checkpoint.load(tmp_path / "a.agent.npz")
    assert back.config.learn_on == "cell_change" and np.array_equal(back.q, agent.q)
