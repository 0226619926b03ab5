"""The heading suffix h<H> (horde.modalities.heading): names, the heading cell, the state, refusals."""
import math

import numpy as np
import pytest

from envs.waterworld import GameParams
from experiments.jobs.run import run
from horde.agents import AgentConfig, NeoRLAgent
from horde.maps import Board, MapArrays, observe_eois, observe_streams
from horde.modalities import parse_map, parse_maps
from horde.modalities.heading import HEADED_PLACE, heading_cell
from horde.nres import MapSet


def test_names_states_and_keys():
    s = parse_map("N16h4")
    assert (s.name, s.h, s.num_states, s.num_targets, s.table_floats) == \
        ("N16h4", 4, 256 * 4, 256, 256 * 4 * 4 * 256)
    assert parse_map("N7v3h2").num_states == 49 * 9 * 2 and parse_map("N7v3h2").name == "N7v3h2"
    assert parse_map("N7h1").key == parse_map("N7").key  # one heading cell: the same map
    with pytest.raises(ValueError, match="listed twice"):
        parse_maps("N7+N7h1")
    with pytest.raises(ValueError, match="place cells only"):
        parse_map("O5h4")
    for bad in ("N7h", "N7h0"):
        with pytest.raises(ValueError, match="heading"):
            parse_map(bad)
    assert MapSet("N3h4").learner_index("N3h4[1,2]") == 5  # labels name the place cell


def test_heading_cell_is_the_nearest_of_h_directions():
    for d in range(4):  # MiniGrid's agent_dir as an angle: the cell is the direction itself
        assert heading_cell(d * math.pi / 2, 4) == d
    assert heading_cell(-math.pi / 2, 4) == 3 and heading_cell(2 * math.pi, 4) == 0
    assert heading_cell(math.pi / 4 - 1e-9, 4) == 0 and heading_cell(math.pi / 4 + 1e-9, 4) == 1
    assert [heading_cell(d * math.pi / 4, 8) for d in range(8)] == list(range(8))
    assert heading_cell(3.0, 1) == 0


def test_state_is_place_state_times_h_plus_heading_cell():
    arrays = MapArrays("N3+N3v2h4", Board((90.0, 90.0), velocity_max=100.0), num_eois=1)
    assert arrays.mi[:, 0].tolist() == [0, HEADED_PLACE] and arrays.mf[1, 3] == 4.0
    st, kt, nst = arrays.stream_buffers()
    es, ek = arrays.eoi_buffers()
    eois = np.array([[80.0, 10.0, 1.0]])
    body = np.array([40.0, 70.0, 50.0, -50.0, math.pi])  # cell (2, 1) = 7; v cell (0, 1) = 1
    observe_streams(arrays.mi, arrays.mf, body, eois, st, kt, nst)
    observe_eois(arrays.mi, arrays.mf, eois, st, es, ek)
    assert st[:, 0].tolist() == [7, (7 * 4 + 1) * 4 + 2] and kt[:, 0].tolist() == [7, 7]
    assert es[:, 0].tolist() == st[:, 0].tolist() and ek[:, 0].tolist() == [2, 2]  # EoI's cell


def test_one_heading_cell_is_the_map_without_heading_bit_for_bit():
    a = run(GameParams(), AgentConfig("N5h1"), 3000, 3, keep_agent=True)
    b = run(GameParams(), AgentConfig("N5"), 3000, 3, keep_agent=True)
    assert np.array_equal(a.reward, b.reward) and np.array_equal(a.agent.q, b.agent.q)


def test_waterworld_doors_refuse_a_heading():
    with pytest.raises(ValueError, match="heading"):
        run(GameParams(), AgentConfig("N5h4"), 10, 0)
    agent = NeoRLAgent("N5h4")
    with pytest.raises(ValueError, match="heading"):
        agent.act(np.zeros(4 + 3 * 8))
