"""NRES modalities (horde.modality, horde.maps, horde.velocity): names, states, N<n>v<V>."""
import json
import math

import numpy as np
import pytest

from envs.waterworld.params import GameParams
from experiments.jobs.run import run
from horde.agents import AgentConfig, NeoRLAgent, make_agent
from horde.checkpoint import load, save
from horde.maps import Board, MapArrays, observe_eois, observe_streams
from horde.modality import MapSpec, maps_name, modalities, parse_map, parse_maps
from horde.velocity import velocity_cell


@pytest.mark.parametrize("name,canonical", [
    ("N7", "N7"), ("N7v3", "N7v3"), (" N3+N7v3 ", "N3+N7v3"), ("N3+N7+N23+N7v3", "N3+N7+N23+N7v3"),
    ("N7v1", "N7v1"),
])
def test_names_parse_to_maps(name, canonical):
    specs = parse_maps(name)
    assert maps_name(specs) == canonical == AgentConfig(name).name


@pytest.mark.parametrize("bad,match", [
    ("N7v0", "velocity cells per axis must be >= 1"), ("N7v", "needs a number"),
    ("v3", "bad map name 'v3'"), ("N7v3+N7v3", "N7v3 listed twice"),
    ("N7+N7v1", "listed twice \\(as 'N7'\\)"), ("N0", "resolution must be >= 1"),
    ("Q7", "unknown modality 'Q'"), ("N", "resolution is missing"), ("N7+", "empty part"),
    ("N7x3", "bad map name"),
])
def test_bad_names_are_refused_saying_what_is_allowed(bad, match):
    with pytest.raises(ValueError, match=match):
        parse_maps(bad)
    with pytest.raises(ValueError, match="AgentConfig.name"):
        AgentConfig(bad)


def test_the_place_modality_is_registered_and_specs_know_their_tables():
    assert "N" in modalities()
    s = parse_map("N7v3")
    assert (s.n, s.v, s.num_states, s.num_targets, s.table_floats) == (7, 3, 441, 49, 441 * 4 * 49)
    assert parse_map("N7v1").key == parse_map("N7").key and parse_map("N7v1").name == "N7v1"
    with pytest.raises(ValueError, match="must be an int"):
        MapSpec("N", 7.0)


@pytest.mark.parametrize("v,vmax", [(3, 1000.0), (5, 250.0), (1, 100.0)])
def test_velocity_cell_is_the_documented_formula(v, vmax):
    rng = np.random.default_rng(v)
    for vx, vy in np.r_[rng.normal(0, vmax, (200, 2)), [[-vmax, vmax], [0, 0], [-5 * vmax, 9 * vmax]]]:
        col = min(max(math.floor((vx + vmax) / (2 * vmax) * v), 0), v - 1)
        row = min(max(math.floor((vy + vmax) / (2 * vmax) * v), 0), v - 1)
        assert velocity_cell(vx, vy, vmax, v) == row * v + col


@pytest.mark.parametrize("base", ["N7", "N3+N7", "N10"])
def test_one_velocity_cell_is_the_place_map_bit_for_bit(base):
    with_v1 = "+".join(p + "v1" for p in base.split("+"))
    a = run(GameParams(), AgentConfig(base), 20_000, 4, keep_agent=True)
    b = run(GameParams(), AgentConfig(with_v1, velocity_max=7.0), 20_000, 4, keep_agent=True)
    assert np.array_equal(a.reward, b.reward) and a.reward.any()
    assert a.agent.q.tobytes() == b.agent.q.tobytes()


def test_velocity_changes_what_a_map_learns():
    a = run(GameParams(), AgentConfig("N7"), 20_000, 4)
    b = run(GameParams(), AgentConfig("N7v3"), 20_000, 4)
    assert not np.array_equal(a.reward, b.reward)


def test_streams_and_eoi_readings_of_a_velocity_map():
    arrays = MapArrays("N3+N4v2", Board((90.0, 90.0), velocity_max=100.0), num_eois=2)
    st, kt, nst = arrays.stream_buffers()
    es, ek = arrays.eoi_buffers()
    body = np.array([50.0, 10.0, 60.0, -30.0])  # N3 cell (0, 1); N4 cell (0, 2); v cell (0, 1)
    eois = np.array([[85.0, 85.0, 1.0], [5.0, 40.0, -1.0]])
    observe_streams(arrays.mi, arrays.mf, body, eois, st, kt, nst)
    observe_eois(arrays.mi, arrays.mf, eois, st, es, ek)
    assert nst.tolist() == [1, 1]
    assert (st[0, 0], kt[0, 0]) == (1, 1)
    assert (st[1, 0], kt[1, 0]) == (2 * 4 + 1, 2)  # s = p V² + v
    assert es.tolist() == [[1, 1], [9, 9]]  # read at the body's state ...
    assert ek.tolist() == [[8, 3], [15, 4]]  # ... in the column of each EoI's place cell


def test_velocity_agent_views_labels_and_fields():
    a = run(GameParams(), AgentConfig("N3+N7v3", velocity_max=400.0), 30_000, 1,
            keep_agent=True).agent
    assert a.table("N7v3").shape == (441, 4, 49) and a.table(3).shape == (9, 4, 9)
    assert a.mapset.learner_label("learner_9") == "N7v3[0,0]"
    assert a.mapset.learner_index("N7v3[2,4]") == 9 + 2 * 7 + 4
    v = a.value_map("N7v3[2,4]")
    assert v.shape == (3, 3, 7, 7)
    raw = a.learner("N7v3[2,4]").max(axis=1)  # s = p * 9 + vrow * 3 + vcol
    assert v[1, 2, 5, 6] == raw[(5 * 7 + 6) * 9 + 1 * 3 + 2]
    f0 = a.q_field([(100.0, 100.0, 1.0)], velocity=(0.0, 0.0))
    f1 = a.q_field([(100.0, 100.0, 1.0)], velocity=(-390.0, 390.0))
    assert f0.shape == (7, 7, 4) and not np.array_equal(f0, f1)
    # N3 alone ignores the velocity
    assert np.array_equal(a.q_field([(100.0, 100.0, 1.0)], maps=["N3"], velocity=(300, 0)),
                          a.q_field([(100.0, 100.0, 1.0)], maps=["N3"]))
    with pytest.raises(ValueError, match="no map N7 in N3\\+N7v3"):
        a.table("N7")


def test_velocity_checkpoint_round_trip_and_version_1_files(tmp_path):
    a = run(GameParams(), AgentConfig("N3+N5v2", velocity_max=300.0), 5000, 2,
            keep_agent=True).agent
    b = load(save(a, tmp_path / "v.npz"))
    assert b.config == a.config and b.config.velocity_max == 300.0 and b.name == "N3+N5v2"
    assert b.q.tobytes() == a.q.tobytes()
    # a version-1 file (place maps by resolution, no velocity_max) still loads
    old = run(GameParams(), AgentConfig("N3+N4"), 2000, 2, keep_agent=True).agent
    p = save(old, tmp_path / "old.npz")
    with np.load(p, allow_pickle=False) as z:
        meta, tables = json.loads(str(z["metadata"])), z["tables"]
    meta.update(format_version=1, maps=[3, 4])
    del meta["agent"]["velocity_max"]
    with open(tmp_path / "v1.npz", "wb") as f:
        np.savez(f, tables=tables, metadata=np.array(json.dumps(meta)))
    c = load(tmp_path / "v1.npz")
    assert c.name == "N3+N4" and c.q.tobytes() == old.q.tobytes()


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "fast", True])
def test_bad_velocity_max_is_refused(bad):
    with pytest.raises(ValueError, match="velocity_max"):
        AgentConfig("N7v3", velocity_max=bad)


def test_api_door_refuses_an_observation_from_another_board():
    agent = make_agent(AgentConfig("N7"), GameParams(), seed=0)  # 250 x 250: square 226
    big = np.zeros(4 + 24)
    big[:2] = (300.0, 100.0)
    with pytest.raises(ValueError, match="outside this agent's board"):
        agent.act(big)
    assert make_agent(AgentConfig("N7"), GameParams(width=400, height=300)).extent == (362.0, 262.0)


def test_an_agent_too_large_for_memory_says_so():
    with pytest.raises(MemoryError, match=r"N300: its learner tables need 120\.70 GiB"):
        NeoRLAgent("N300")
