"""The OVF learners of a set of maps as tables Q[s, a, k]; the compiled update.

Every cell k of a map of resolution N owns one tabular Q-learner over the
agent's cell s in that map and the four thrusts a; its cumulant is
``c_k = [s' == k]`` (neorl-method.md, "Learners").  All N² learners of one map
live in one float32 table ``Q[s, a, k]`` (state, thrust, target cell), laid out
so that the slices one transition touches are contiguous: the update reads
``Q[s', :, :]`` (4 rows of N² floats) and writes ``Q[s, a, :]`` (one row),
with the inner loops running over the targets k, where they vectorise.
All maps of an agent share ONE flat float32 buffer; map m occupies
``q[qoff[m]:qoff[m + 1]]`` and is viewed (never copied) as
``(N², 4, N²)``.  One compiled function, :func:`learn_maps`, updates every
learner of every map from one body transition; it is the only place the
learning rule is written, and both the fast loop and the API door call it.

Arithmetic is float32 throughout, with no fast-math flags: the update is
bit-for-bit the plain scalar rule ``Q_k(s,a) += α (y_k − Q_k(s,a))`` with
``y_k = c_k + γ (1 − c_k) max_a' Q_k(s', a')`` evaluated in float32, which is
what the tests check against a loop of scalar learners.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from horde._jit import source_salt
from horde.nres import cells_of

NUM_THRUSTS = 4  # up, left, right, down; the neoRL agent never uses NOOP (paper)


def table_offsets(resolutions) -> np.ndarray:
    """int64[M + 1]: where each map's table starts in the flat buffer (in floats)."""
    ns = np.asarray(resolutions, dtype=np.int64)
    sizes = ns**4 * NUM_THRUSTS
    off = np.zeros(len(ns) + 1, dtype=np.int64)
    off[1:] = np.cumsum(sizes)
    return off


def allocate_tables(resolutions) -> np.ndarray:
    """A zeroed flat float32 buffer for the tables of the given maps (Q starts at 0).

    np.zeros takes fresh zero pages from the OS, so an N90 table (1.05 GB)
    costs resident memory only where the learners have actually written.
    """
    return np.zeros(int(table_offsets(resolutions)[-1]), dtype=np.float32)


def map_table(q: np.ndarray, qoff: np.ndarray, m: int, n: int) -> np.ndarray:
    """View ``float32[N², 4, N²]`` = Q[s, a, k] of map m inside the flat buffer (no copy)."""
    k = n * n
    view = q[qoff[m] : qoff[m + 1]].reshape(k, NUM_THRUSTS, k)
    assert np.shares_memory(view, q)
    return view


def learner_table(q: np.ndarray, qoff: np.ndarray, m: int, n: int, k: int) -> np.ndarray:
    """View ``float32[N², 4]`` = Q_k[s, a] of the single learner k of map m (strided, no copy)."""
    return map_table(q, qoff, m, n)[:, :, k]


@njit(cache=True, inline="always")
def ovf_target(c_t, q_t, gamma, terminate):
    """One learner's target (float32): the rule of neorl-method.md, written once.

    c_t: its cumulant; q_t: max_a' Q_k(s_t, a'); with Horde-style termination
    ``y = c_t + γ (1 − c_t) q_t`` (its episode ends on arrival), else ``c_t + γ q_t``.
    """
    if terminate:
        return c_t + gamma * (np.float32(1.0) - c_t) * q_t
    return c_t + gamma * q_t


@njit(cache=True, inline="always")
def ovf_update(q_tm1, y, alpha):
    """One learner's Q-learning step: ``Q_k(s_tm1, a_tm1) + α (y − Q_k(s_tm1, a_tm1))``."""
    return q_tm1 + alpha * (y - q_tm1)


@njit(cache=True, inline="always")
def update_map(q, base, num_cells, s_tm1, a_tm1, s_t, alpha, gamma, terminate, y):
    """Update all learners of one map from one transition (s_tm1, a_tm1, s_t).

    q: float32[...] flat buffer; the map's table ``Q[s, a, k]`` (float32[K, 4, K],
    K = num_cells) starts at ``q[base]``.  s_tm1, s_t: int64 cells of the agent
    before / after the move; a_tm1: int64 thrust.  alpha, gamma: float32;
    terminate: bool (Horde-style termination on arrival, neorl-method.md).
    y: float32[>= K] scratch for the targets (no allocation per step).

    For every learner k:  q_t = max_a' Q[s_t, a', k];  c_t = [k == s_t];
    y_k = c_t + γ (1 − c_t) q_t  (terminate)  or  c_t + γ q_t  (no termination);
    Q[s_tm1, a_tm1, k] += α (y_k − Q[s_tm1, a_tm1, k]).
    """
    # Unsigned flat indices, no slices: numba then skips the negative-index
    # wraparound (which would block vectorisation) and creates no array views
    # (each view costs atomic reference counting, several times the work of a
    # small map's update).
    K = np.uint64(num_cells)
    r0 = np.uint64(base + s_t * NUM_THRUSTS * num_cells)  # rows Q[s_t, a', :]
    r1 = r0 + K
    r2 = r1 + K
    r3 = r2 + K
    # Pass 1: targets of the learners with c_k = 0: y_k = γ max_a' Q[s_t, a', k].
    zero = np.float32(0.0)
    # Written to a scratch row rather than fused with pass 2, because when
    # s_tm1 == s_t the written row is one of the rows read, which would stop
    # the loop from vectorising.  The max folds the 4 actions into one pass.
    for k in range(K):
        m = q[r0 + k]
        v = q[r1 + k]
        if v > m:
            m = v
        v = q[r2 + k]
        if v > m:
            m = v
        v = q[r3 + k]
        if v > m:
            m = v
        y[k] = ovf_target(zero, m, gamma, terminate)
    # The one learner whose cell was entered: c = 1 (its max recomputed, 4 reads).
    k = np.uint64(s_t)
    m = max(max(q[r0 + k], q[r1 + k]), max(q[r2 + k], q[r3 + k]))
    y[s_t] = ovf_target(np.float32(1.0), m, gamma, terminate)
    # Pass 2: Q[s_tm1, a_tm1, k] += α (y_k − Q[s_tm1, a_tm1, k]).
    w = np.uint64(base + (s_tm1 * NUM_THRUSTS + a_tm1) * num_cells)
    for k in range(K):
        q[w + k] = ovf_update(q[w + k], y[k], alpha)


@njit(cache=True, inline="always")
def learn_maps(q, qoff, ns, s_tm1, a_tm1, s_t, alpha, gamma, terminate, y, only_on_change=False):
    """Update every learner of every map from one body transition.

    q: float32[total] flat tables; qoff: int64[M + 1]; ns: int64[M];
    s_tm1, s_t: int64[M] the agent's cells in each map before / after;
    a_tm1: int64 thrust; alpha, gamma: float32; terminate: bool;
    y: float32[>= max N²] scratch; only_on_change: bool, ``learn_on="cell_change"``
    (an event-driven learner): a map whose cell did not change learns nothing.
    """
    for m in range(ns.shape[0]):
        if only_on_change and s_tm1[m] == s_t[m]:
            continue
        n = ns[m]
        update_map(q, qoff[m], n * n, s_tm1[m], a_tm1, s_t[m], alpha, gamma, terminate, y)


@njit(cache=True, inline="always")
def learn_learners(q, base, num_cells, cell, s_tm1, a_tm1, s_t, c_t, alpha, gamma, terminate):
    """Update L learners, each from its own transition and cumulant (the GVF form).

    For callers that hold one cumulant per learner, such as a PettingZoo policy reading
    each learner's reward from the env's dict. q: float32[total] flat tables; for
    learner i: base[i] (int64) where its map's table ``Q[s, a, k]`` starts,
    num_cells[i] = K = N², cell[i] = its k; s_tm1[i], s_t[i]: int64 its cells before /
    after; a_tm1: int64 the body's thrust; c_t: float32[L] the cumulants; alpha,
    gamma: float32; terminate: bool. The same ``ovf_target`` / ``ovf_update`` as
    :func:`update_map`, so place-cell cumulants ``c = [k == s_t]`` give its bits.
    """
    for i in range(base.shape[0]):
        K = num_cells[i]
        k = cell[i]
        r = base[i] + s_t[i] * NUM_THRUSTS * K + k
        m = max(max(q[r], q[r + K]), max(q[r + 2 * K], q[r + 3 * K]))
        y = ovf_target(c_t[i], m, gamma, terminate)
        w = base[i] + (s_tm1[i] * NUM_THRUSTS + a_tm1) * K + k
        q[w] = ovf_update(q[w], y, alpha)


def _build_learn_from_positions(salt):
    @njit(cache=True, inline="always")
    def learn_from_positions(q, qoff, ns, ex, ey, s_tm1, a_tm1, x_t, y_t, s_t, alpha, gamma,
                             terminate, y, only_on_change=False):
        """learn_maps with s_t computed from the post-move position (x_t, y_t).

        s_t: int64[M] is written (the new cells) so the caller can reuse them.
        """
        salt  # cache key (horde._jit): recompile when nres changes
        cells_of(x_t, y_t, ns, ex, ey, s_t)
        learn_maps(q, qoff, ns, s_tm1, a_tm1, s_t, alpha, gamma, terminate, y, only_on_change)

    return learn_from_positions


learn_from_positions = _build_learn_from_positions(source_salt("horde.nres"))
