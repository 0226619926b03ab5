"""WaterWorld's adapter: the Gymnasium observation and info in the neutral terms (envs.waterworld.adapter)."""
import numpy as np
import pytest

from envs.waterworld import GameParams, WaterWorldEnv
from envs.waterworld.adapter import WaterWorldAdapter
from horde.adapter import check_adapter
from horde.observation import Observation


def test_observation_and_step_info_in_neutral_terms():
    env = WaterWorldEnv()
    ad = WaterWorldAdapter(env)
    check_adapter(ad)
    p = GameParams()
    assert ad.extent == p.extent and ad.kind_weights == (1.0, -1.0) and ad.num_eois == 8
    assert ad.displacement == (p.extent[0] + p.radius, p.extent[1] + p.radius)
    o = Observation(ad.num_eois)
    obs, info = env.reset(seed=3)
    ad.begin(obs, info, o)
    assert o.body[:4].tolist() == obs[:4].tolist() and o.body[4] == 0.0
    creeps = obs[4:].reshape(8, 3)
    assert o.eois[:, :2].tolist() == creeps[:, :2].tolist()
    assert o.eois[:, 2].tolist() == [0.0 if k > 0 else 1.0 for k in creeps[:, 2]]
    for _ in range(50):
        obs, reward, term, trunc, info = env.step(2)
        assert ad.after(obs, reward, term, trunc, info, o) == info["transition"]
        assert o.body_t[:4].tolist() == info["player_before_reset"].tolist()
        assert o.eois_t[:, :2].tolist() == info["eois_before_reset"].tolist()
        ad.observe(obs, o)
    with pytest.raises(ValueError, match="float\\[28\\]"):
        ad.observe(np.zeros(10), o)
    with pytest.raises(ValueError, match="four thrusts"):
        WaterWorldAdapter(GameParams(noop=True))


# -- the one translation (envs.waterworld.adapter.neutral_eois), on hand-made observations --------

def _vector(body, creeps):
    return np.array(list(body) + [v for c in creeps for v in c], dtype=np.float64)


HAND = [(10.0, 20.0, 1.0), (30.0, 40.0, -1.0), (50.0, 60.0, 0.0), (70.0, 80.0, 0.5)]


def test_good_and_bad_kinds_in_neutral_terms():
    from envs.waterworld.adapter import BAD_KIND, GOOD_KIND

    ad = WaterWorldAdapter()  # no board: any number of creeps
    o = Observation(8)
    ad.observe(_vector((1.0, 2.0, 3.0, -4.0), HAND), o)
    assert o.num_eois == 4 and o.body.tolist() == [1.0, 2.0, 3.0, -4.0, 0.0]
    # the game's kind > 0 is GOOD (kind 0), anything else BAD (kind 1): 0.0 too
    assert o.eois.tolist() == [[10.0, 20.0, GOOD_KIND], [30.0, 40.0, BAD_KIND],
                               [50.0, 60.0, BAD_KIND], [70.0, 80.0, GOOD_KIND]]
    with pytest.raises(ValueError, match=r"float\[4 \+ 3C\]"):
        ad.observe(np.zeros(9), o)


def test_the_fast_loop_translates_the_state_as_the_doors_translate_the_observation():
    from envs.waterworld.adapter import neutral_eois, observe_vector
    from envs.waterworld.core import CKIND

    env = WaterWorldEnv()
    obs, _ = env.reset(seed=5)
    for _ in range(30):
        obs, *_ = env.step(1)
    from_state = np.zeros((8, 3))
    neutral_eois(env.state.creeps, CKIND, from_state)  # the game state's creeps: float64[C, 7]
    body, from_obs = np.zeros(5), np.zeros((8, 3))
    observe_vector(obs, body, from_obs)
    assert from_state.tolist() == from_obs.tolist() and body[:4].tolist() == obs[:4].tolist()
    kinds = env.state.creeps[:, CKIND]
    assert from_obs[:, 2].tolist() == [0.0 if k > 0 else 1.0 for k in kinds]


def test_the_agent_weighs_each_kind_by_its_priority():
    from horde.agents import NeoRLAgent

    agent = NeoRLAgent((3,), seed=0, eoi_weights=(2.0, -3.0))
    rows = agent.eois_from_observation(_vector((5.0, 5.0, 0.0, 0.0), HAND))
    assert rows.tolist() == [[10.0, 20.0, 2.0], [30.0, 40.0, -3.0], [50.0, 60.0, -3.0],
                             [70.0, 80.0, 2.0]]
    assert isinstance(agent.adapter, WaterWorldAdapter) and agent.adapter.any_creeps


def test_s_prime_and_the_eois_after_the_step_from_the_info():
    ad = WaterWorldAdapter(GameParams(num_creeps=2))
    o = Observation(2)
    nxt = _vector((113.0, 113.0, 0.0, 0.0), HAND[:2])
    seen = np.array([[1.0, 2.0], [3.0, 4.0]])
    info = {"transition": True, "board_reset": True, "player_before_reset": np.array([7.0, 8.0, 9.0, 10.0]),
            "eois_before_reset": seen}
    assert ad.after(nxt, 6.0, False, False, info, o)
    assert o.body_t.tolist() == [7.0, 8.0, 9.0, 10.0, 0.0]  # not the centre the new board shows
    assert o.eois_t.tolist() == [[1.0, 2.0, 0.0], [3.0, 4.0, 0.0]]
    # without the info: s' is the next observation's body; the EoIs after it are not known
    assert ad.after(nxt, 0.0, False, False, None, o)
    assert o.body_t.tolist() == [113.0, 113.0, 0.0, 0.0, 0.0] and np.isnan(o.eois_t[:, :2]).all()
    o.needs_eois_t = True
    with pytest.raises(ValueError, match="eois_before_reset"):
        ad.after(nxt, 0.0, False, False, {"transition": True}, o)
    with pytest.raises(ValueError, match=r"must be float64\[2, 2\]"):
        ad.after(nxt, 0.0, False, False, dict(info, eois_before_reset=np.zeros((3, 2))), o)
    # a reset with no post-move body is refused; an (x, y) alone leaves the velocity unknown
    with pytest.raises(ValueError, match="player_before_reset"):
        ad.after(nxt, 0.0, False, False, {"board_reset": True, "eois_before_reset": seen}, o)
    assert ad.after(nxt, 0.0, False, False, dict(info, player_before_reset=np.array([7.0, 8.0])), o)
    assert o.body_t[:2].tolist() == [7.0, 8.0] and np.isnan(o.body_t[2:4]).all()
    # a dead board (no transition): nothing else is read
    assert not ad.after(nxt, 0.0, False, False, {"transition": False}, o) and not o.transition


def test_agents_hold_the_adapter_they_were_built_with():
    from horde.adapter import default_adapter
    from horde.agents import AgentConfig, make_agent

    env = WaterWorldEnv(num_creeps=3)
    agent = make_agent(AgentConfig("N3v2"), env, seed=0)
    assert isinstance(agent.adapter, WaterWorldAdapter) and agent.adapter.num_eois == 3
    assert not agent.adapter.any_creeps
    obs, _ = env.reset(seed=0)
    while True:
        a = agent.act(obs)
        nxt, _, _, _, info = env.step(a)
        if agent.learn(obs, a, nxt, info):
            break
        assert not info["transition"]  # a board dealt without GOOD creeps teaches nothing
        obs = nxt
    assert agent.steps == 1
    with pytest.raises(ValueError, match="velocity"):  # a velocity map needs the post-move v
        agent.learn(obs, a, nxt, dict(info, board_reset=True,
                                      player_before_reset=info["player_before_reset"][:2]))
    # built without its env, an agent reads WaterWorld through the distribution's default adapter
    assert make_agent(AgentConfig("N3"), env.params.extent).adapter is None
    assert isinstance(default_adapter(), WaterWorldAdapter)
