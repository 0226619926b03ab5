"""OVF learners (horde.learners): the compiled update against plain scalar Q-learners."""
import math

import numpy as np
import pytest

from horde.learners import (allocate_tables, learn_from_body, learn_streams, map_table,
                            table_offsets, update_map)
from horde.maps import Board, MapArrays, observe_streams


class ScalarQLearner:
    """One learner, written as plainly as possible (docs/method.md, "Learners").

    Q: float32[S, 4]; cumulant c = [k' == target] (k' the target the stream entered);
    all arithmetic in float32.
    """

    def __init__(self, num_states, target, alpha, gamma, terminate):
        self.q = np.zeros((num_states, 4), dtype=np.float32)
        self.target = target
        self.alpha = np.float32(alpha)
        self.gamma = np.float32(gamma)
        self.terminate = terminate

    def update(self, s_tm1, a_tm1, s_t, k_t=None):
        k_t = s_t if k_t is None else k_t
        c_t = np.float32(1.0) if k_t == self.target else np.float32(0.0)
        q_t = np.max(self.q[s_t])
        if self.terminate:
            y = c_t + self.gamma * (np.float32(1.0) - c_t) * q_t
        else:
            y = c_t + self.gamma * q_t
        q_tm1 = self.q[s_tm1, a_tm1]
        self.q[s_tm1, a_tm1] = q_tm1 + self.alpha * (y - q_tm1)


def plain_state(spec, x, y, vx, vy, ex, ey, vmax):
    """(state, place cell) of the body in a place(-x-velocity) map, by the docs' formulas."""
    def clip(b, n):
        return min(max(b, 0), n - 1)
    n, v = spec.n, spec.v
    p = clip(math.floor(y / ey * n), n) * n + clip(math.floor(x / ex * n), n)
    vc = (clip(math.floor((vy + vmax) / (2 * vmax) * v), v) * v
          + clip(math.floor((vx + vmax) / (2 * vmax) * v), v))
    return p * v * v + vc, p


@pytest.mark.parametrize("terminate", [True, False])
@pytest.mark.parametrize("maps,alpha,gamma", [("N1+N3+N5", 0.1, 0.9), ("N4+N2", 0.37, 0.99),
                                              ("N6", 1.0, 0.5), ("N3v2+N4", 0.2, 0.9),
                                              ("N2v3", 0.5, 0.8)])
def test_compiled_update_equals_scalar_learners_exactly(maps, alpha, gamma, terminate):
    rng = np.random.default_rng(len(maps) + terminate)
    ex, ey, vmax = 100.0, 80.0, 300.0
    arrays = MapArrays(maps, Board((ex, ey), vmax), num_eois=1)
    specs = arrays.specs
    q = allocate_tables(specs)
    assert q.size == arrays.total_floats
    y = np.zeros(arrays.max_targets, dtype=np.float32)
    scalar = [[ScalarQLearner(sp.num_states, k, alpha, gamma, terminate)
               for k in range(sp.num_targets)] for sp in specs]
    st_tm1, kt_tm1, nst_tm1 = arrays.stream_buffers()
    st_t, kt_t, nst_t = arrays.stream_buffers()
    eois = np.zeros((1, 3))
    body = np.r_[rng.uniform(0, 100, 2), rng.normal(0, 200, 2)]
    for step in range(400):
        # a random walk with occasional jumps: many s == s' transitions and many moves
        nxt = (body + rng.normal(0, 15, 4) * [1, 1, 10, 10] if step % 7
               else np.r_[rng.uniform(-10, 110, 2), rng.normal(0, 400, 2)])
        a = int(rng.integers(0, 4))
        observe_streams(arrays.mi, arrays.mf, body, eois, st_tm1, kt_tm1, nst_tm1)
        learn_from_body(q, arrays.mi, arrays.mf, nxt, eois, st_tm1, kt_tm1, a, st_t, kt_t, nst_t,
                        np.float32(alpha), np.float32(gamma), terminate, y)
        for m, sp in enumerate(specs):
            s0, _ = plain_state(sp, *body, ex, ey, vmax)
            s1, k1 = plain_state(sp, *nxt, ex, ey, vmax)
            assert (nst_t[m], st_tm1[m, 0], st_t[m, 0], kt_t[m, 0]) == (1, s0, s1, k1)
            for learner in scalar[m]:
                learner.update(s0, a, s1, k1)
        body = nxt
    for m, sp in enumerate(specs):
        table = map_table(q, arrays.qoff, m, sp)
        for k, learner in enumerate(scalar[m]):
            # bit-for-bit: no fast-math, float32 throughout, same operation order
            assert np.array_equal(table[:, :, k], learner.q), (sp.name, k)
    assert np.abs(q).max() > 0


def test_update_touches_only_row_s_a():
    n = 5
    q = np.random.default_rng(0).random(table_offsets((n,))[-1]).astype(np.float32)
    before = q.copy()
    y = np.zeros(n * n, dtype=np.float32)
    update_map(q, 0, n * n, 7, 2, 8, 8, np.float32(0.1), np.float32(0.9), True, y)
    t0, t1 = map_table(before, table_offsets((n,)), 0, n), map_table(q, table_offsets((n,)), 0, n)
    changed = np.argwhere((t0 != t1).any(axis=2))
    assert changed.tolist() == [[7, 2]]


def _corridor_sweeps(n, gamma, terminate, sweeps):
    """Train the learners of row 0 of an n x n map on a 1-D corridor by full sweeps.

    Corridor: cells 0..n-1 of row 0; thrust 1 (left) and 2 (right) move one cell
    (clipped at the ends), thrusts 0 and 3 stay.
    """
    arrays = MapArrays((n,), Board())
    q = allocate_tables((n,))
    qoff = table_offsets((n,))
    y = np.zeros(n * n, dtype=np.float32)
    moves = {0: 0, 1: -1, 2: +1, 3: 0}
    s_tm1, _, nst = arrays.stream_buffers()
    s_t, k_t, _ = arrays.stream_buffers()
    nst[:] = 1
    for _ in range(sweeps):
        for s in range(n):
            for a, d in moves.items():
                s_tm1[0, 0], s_t[0, 0] = s, min(max(s + d, 0), n - 1)
                k_t[0, 0] = s_t[0, 0]
                learn_streams(q, arrays.mi, s_tm1, s_tm1, a, s_t, k_t, nst, np.float32(0.5),
                              np.float32(gamma), terminate, y)
    return map_table(q, qoff, 0, n), moves


@pytest.mark.parametrize("terminate", [True, False])
def test_corridor_converges_to_discounted_distance(terminate):
    # Fixed point of y = c + γ(1 − c) max Q (terminate) with c = [s' == k]:
    #   Q_k(s, a) = 1 if s' = k, else γ V_k(s');  V_k(s) = max_a Q_k(s, a).
    #   For s != k the best move steps toward k, so V_k(s) = γ^(d − 1), d = |s − k|;
    #   staying on k re-enters it: V_k(k) = 1.  Hence Q_k(s, a) = γ^|s' − k|.
    # Without termination y = c + γ max Q: V_k(k) = 1 + γ V_k(k) = 1 / (1 − γ) and
    #   Q_k(s, a) = γ^|s' − k| / (1 − γ).
    n, gamma = 7, 0.9
    table, moves = _corridor_sweeps(n, gamma, terminate, sweeps=400)
    scale = 1.0 if terminate else 1.0 / (1.0 - gamma)
    for k in range(n):  # learners of row-0 cells
        for s in range(n):
            for a, d in moves.items():
                s2 = min(max(s + d, 0), n - 1)
                assert table[s, a, k] == pytest.approx(gamma ** abs(s2 - k) * scale, rel=1e-5)
        v = table[:n, :, k].max(axis=1)
        expect = [gamma ** max(abs(s - k) - 1, 0) * scale for s in range(n)]
        np.testing.assert_allclose(v, expect, rtol=1e-5)


def test_tables_are_views_of_one_buffer():
    res = (3, 7, 23)
    q = allocate_tables(res)
    qoff = table_offsets(res)
    assert q.dtype == np.float32 and q.flags.c_contiguous
    assert q.size == sum(n**4 * 4 for n in res)
    for m, n in enumerate(res):
        t = map_table(q, qoff, m, n)
        assert t.shape == (n * n, 4, n * n) and np.shares_memory(t, q) and t.flags.c_contiguous
        t[1, 2, 3] = m + 1
    assert sorted(q[q != 0].tolist()) == [1.0, 2.0, 3.0]
