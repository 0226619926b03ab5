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
