"""The arbiter (horde.arbiter): superposition and action choice."""
import numpy as np
import pytest

from horde.agents import NeoRLAgent
from horde.arbiter import Scale, map_scales, select_action


@pytest.mark.parametrize("scale", ["area", "n", "one"])
def test_superposition_is_weighted_sum_of_single_learners(scale):
    rng = np.random.default_rng(1)
    agent = NeoRLAgent((3, 7, 5), scale=scale, extent=(226.0, 226.0), seed=0)
    agent.q[:] = rng.normal(size=agent.q.size).astype(np.float32)
    ms = agent.mapset
    for _ in range(50):
        x, y = rng.uniform(0, 226, 2)
        eois = np.column_stack([rng.uniform(0, 250, 8), rng.uniform(0, 250, 8),
                                rng.choice([1.0, -1.0], 8)])
        s = ms.cells(x, y)
        out = agent.q_tot((x, y), eois)  # the compiled q_total
        expect = np.zeros(4)
        for m, pcm in enumerate(ms.maps):
            factor = {"area": pcm.n**2, "n": pcm.n, "one": 1}[scale]
            per_map = np.zeros(4)
            for ex, ey, w in eois:
                k = pcm.cell(ex, ey)  # the learner aimed at the EoI's cell
                per_map += w * agent.learner(int(ms.offsets[m]) + k)[s[m]].astype(np.float64)
            expect += factor * per_map
        np.testing.assert_allclose(out, expect, rtol=1e-12, atol=1e-12)


def test_two_creeps_in_one_cell_count_twice():
    agent = NeoRLAgent((3,), seed=0)
    agent.learner("N3[0,0]")[4] = [1, 2, 3, 4]
    eois = np.array([[1.0, 1.0, 1.0], [2.0, 2.0, 1.0]])
    out = agent.q_tot((113.0, 113.0), eois)  # centre cell 4
    assert out.tolist() == [18.0, 36.0, 54.0, 72.0]  # 2 creeps x scale 9 x Q


def test_tie_break_uniform_and_never_noop():
    rng = np.random.default_rng(0)
    counts = np.bincount([select_action(np.zeros(4), 0.0, rng) for _ in range(8000)], minlength=5)
    assert counts[4] == 0 and all(abs(c - 2000) < 200 for c in counts[:4])
    two = np.array([0.0, 5.0, 5.0, 1.0])
    picks = {select_action(two, 0.0, rng) for _ in range(200)}
    assert picks == {1, 2}
    assert select_action(np.array([0.0, 0.0, 0.0, 1.0]), 0.0, rng) == 3


def test_epsilon_greedy():
    rng = np.random.default_rng(0)
    q = np.array([0.0, 0.0, 0.0, 1.0])
    picks = np.bincount([select_action(q, 1.0, rng) for _ in range(4000)], minlength=4)
    assert len(picks) == 4 and picks.min() > 850
    picks = np.bincount([select_action(q, 0.2, rng) for _ in range(4000)], minlength=4)
    assert 0.8 < picks[3] / 4000 < 0.9  # 0.8 + 0.2 / 4


def test_scale_enum():
    assert map_scales((3, 7), "area").tolist() == [9.0, 49.0]
    assert map_scales((3, 7), Scale.N).tolist() == [3.0, 7.0]
    assert map_scales((3, 7), "one").tolist() == [1.0, 1.0]
    with pytest.raises(ValueError, match="area"):
        Scale.parse("square")
