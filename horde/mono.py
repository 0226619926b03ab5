"""The monolithic tabular baseline ``mono-N<n>``: one Q-learner over the joint state, no decomposition.

It is the "single-headed" learner the paper argues against (docs/baselines.md):
the same information a neoRL agent of one N x N map uses — where the body is
and where the creeps are — but folded into one state and learnt as one
control problem.  Its state is the joint (body's cell, nearest attractive EoI's
cell, nearest repellent EoI's cell) in an N x N place map (:func:`horde.cells.cell_of`,
the frame of every place map), index ``(body * N² + good) * N² + bad``: N⁶
states x 4 thrusts in one float32 table ``Q[s, a]``, zero at the start.
"Nearest" is by squared Euclidean distance from the body to the EoI's centre
(the order of the Euclidean distance, without a square root's rounding), ties
to the lower EoI index.  A board with no EoI of a sign (on WaterWorld: no BAD
creep on an all-GOOD board; no GOOD creep after the winning capture, before the
board is dealt anew) puts that sign in the body's own cell: a real EoI is there
only at the instant it is reached.  Learning is Q-learning of the game's own reward,
``Q(s, a) += α (r + γ max_a' Q(s', a') − Q(s, a))`` in float32 with no
fast-math (the tests check it bit for bit against a plain loop); the action is
:func:`horde.arbiter.select_action` on ``Q(s, ·)``: greedy with uniform random
tie-breaks, ε-greedy.  The elements of interest come in as weighed rows
``(x, y, w)`` (:func:`horde.arbiter.weigh_eois`'s output): ``w > 0`` attractive,
else repellent; nothing here knows what an env's EoIs are (on WaterWorld,
experiments.jobs.mono_run weighs GOOD creeps +1 and BAD ones -1).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from horde._jit import source_salt
from horde.arbiter import select_action
from horde.learners import NUM_THRUSTS
from horde.cells import cell_of

MAX_RESOLUTION = 20
"""Largest N: the table holds N⁶ x 4 float32, 1 GB at N = 20 (N = 7: 1.9 MB)."""


def check_resolution(n) -> int:
    """``n`` as an int if 1 <= n <= MAX_RESOLUTION, else ValueError naming it."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_RESOLUTION:
        raise ValueError(f"mono resolution N must be an integer in [1, {MAX_RESOLUTION}] "
                         f"(the table has N^6 x 4 entries), got {n!r}")
    return int(n)


def num_states(n: int) -> int:
    """N⁶: body cell x nearest attractive EoI's cell x nearest repellent EoI's cell."""
    return check_resolution(n) ** 6


def allocate_table(n: int) -> np.ndarray:
    """Zeroed ``float32[N⁶, 4]`` = Q[s, a]."""
    return np.zeros((num_states(n), NUM_THRUSTS), dtype=np.float32)


@njit(cache=True, inline="always")
def nearest(x, y, eois, attractive):
    """Index of the EoI of the given sign nearest (x, y), ties to the lower index; -1 if none.

    eois: float64[C, >=3] weighed rows (x, y, w); attractive: bool, True for w > 0, False
    for w <= 0.
    """
    best = -1
    best_d = np.inf
    for i in range(eois.shape[0]):
        if (eois[i, 2] > 0.0) == attractive:
            dx = eois[i, 0] - x
            dy = eois[i, 1] - y
            d = dx * dx + dy * dy
            if d < best_d:
                best_d = d
                best = i
    return best


def _build_kernels(salt):
    """The kernels that inline code of other files, their numba cache keyed to it (horde._jit)."""

    @njit(cache=True, inline="always")
    def joint_state(x, y, eois, n, ex, ey):
        """The joint state index in [0, N⁶) of body (x, y) and the EoIs (module docstring).

        x, y: float64 body position; eois: float64[C, >=3] weighed rows (x, y, w);
        n: int64 resolution; ex, ey: float64 map extent.
        """
        salt  # cache key (horde._jit): recompile when nres / arbiter / learners change
        k = n * n
        body = cell_of(x, y, n, ex, ey)
        g = nearest(x, y, eois, True)
        b = nearest(x, y, eois, False)
        gc = body if g < 0 else cell_of(eois[g, 0], eois[g, 1], n, ex, ey)
        bc = body if b < 0 else cell_of(eois[b, 0], eois[b, 1], n, ex, ey)
        return (body * k + gc) * k + bc

    @njit(cache=True, inline="always")
    def q_learning_update(q, s_tm1, a_tm1, r_t, s_t, alpha, gamma):
        """One Q-learning step on q: float32[S, 4] (float32 arithmetic throughout).

        ``Q[s_tm1, a_tm1] += α (r_t + γ max_a' Q[s_t, a'] − Q[s_tm1, a_tm1])``;
        r_t, alpha, gamma: float32.
        """
        salt  # cache key (horde._jit): recompile when nres / arbiter / learners change
        q_t = q[s_t, 0]
        for a in range(1, NUM_THRUSTS):
            if q[s_t, a] > q_t:
                q_t = q[s_t, a]
        y = r_t + gamma * q_t
        q_tm1 = q[s_tm1, a_tm1]
        q[s_tm1, a_tm1] = q_tm1 + alpha * (y - q_tm1)

    @njit(cache=True, inline="always")
    def mono_action(q, s, epsilon, rng, qbuf):
        """ε-greedy thrust on Q[s, ·] with uniform random tie-breaks; qbuf: float64[4] scratch."""
        salt  # cache key (horde._jit): recompile when nres / arbiter / learners change
        for a in range(NUM_THRUSTS):
            qbuf[a] = q[s, a]
        return select_action(qbuf, epsilon, rng)

    return joint_state, q_learning_update, mono_action


joint_state, q_learning_update, mono_action = _build_kernels(
    source_salt("horde.cells", "horde.arbiter", "horde.learners"))
