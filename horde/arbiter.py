"""The arbiter: control by superposition of the learners' Q-vectors.

The control problem is never learnt as such: the agent's action values are
the weighted sum of the prediction learners aimed at the cells where the
elements of interest (EoIs) are (docs/method.md, "Arbiter"):

    Q_tot(s, a) = Σ_maps scale_N Σ_i w_i Q_N[s_N,i, a, k_N,i]

with w_i the reward of the EoI's kind, (s_N,i, k_N,i) the state row and target
column that the map's modality names for EoI i (place cells: the body's state
and the EoI's own cell, ``Q_N[s_N, a, cell_N(EoI_i)]``; object-vector cells: the
EoI's own displacement state and the centre learner, ``Q_O[s_i, a, k0]``; horde.maps), and
scale_N the map's receptive field, the board's area over a cell's ("inversely
proportional to the size of the receptive field", the paper: N² for place maps,
``Modality.receptive_field``), its square root (N) or 1 as options.  The action is argmax_a Q_tot
over the agent's A actions (the tables' middle axis, ``mi[m, MI_A]``: WaterWorld's four
thrusts, an adapter's actions for other envs), ties broken uniformly at random with a
draw from the agent's generator (a draw happens only when there is a tie),
optional ε-greedy; on WaterWorld NOOP is never chosen.  The sums are accumulated in float64
(maps outer, EoIs inner), reading ``Q[s_i, :, k_i]`` of each map.  EoIs are passed
as ``eois: float64[C, 3]`` rows ``(x, y, w)``: the neutral observation's rows ``(x, y, kind)``
weighed by :func:`weigh_eois`.
"""
from __future__ import annotations

import math
from enum import Enum

import numpy as np
from numba import njit

from horde._jit import source_salt
from horde.learners import NUM_THRUSTS
from horde.maps import KERNEL_MODULES, MI_A, MI_K, MI_QOFF, observe_eois, observe_streams


class Scale(str, Enum):
    """How a map's contribution is weighted in Q_tot."""

    AREA = "area"  # board area over cell area (N² for place maps), the paper's choice
    N = "n"  # its square root (N for place maps)
    ONE = "one"  # 1 (plain sum)

    @classmethod
    def parse(cls, value) -> "Scale":
        if isinstance(value, Scale):
            return value
        try:
            return cls(str(value).lower())
        except ValueError:
            raise ValueError(
                f"scale={value!r} not allowed; choose one of {[s.value for s in cls]}"
            ) from None

    def factor(self, field: float) -> float:
        """The scale of a map whose receptive field (board area over cell area) is ``field``:
        ``field``, its square root, or 1 (for a place map N<n>, field = n²: n², n, 1 exactly)."""
        return float(field) if self is Scale.AREA else math.sqrt(field) if self is Scale.N else 1.0


def as_eois(eois) -> np.ndarray:
    """Elements of interest as C-contiguous float64[C, 3] rows (x, y, w).

    Accepts one row or many, each (x, y, w) or (x, y) (then w = 1): the one place
    that turns user input into the ``eois`` the compiled superposition reads.
    """
    e = np.asarray(eois, dtype=np.float64)
    if e.ndim == 1 and e.size in (2, 3):
        e = e[None, :]
    if e.ndim != 2 or e.shape[1] not in (2, 3) or e.shape[0] == 0:
        raise ValueError(f"eois must be one or more rows (x, y, w) or (x, y), got shape {e.shape}")
    if e.shape[1] == 2:
        e = np.concatenate([e, np.ones((e.shape[0], 1))], axis=1)
    if not np.isfinite(e).all():
        raise ValueError("EoI coordinates and weights must be finite")
    return np.ascontiguousarray(e)


@njit(cache=True, inline="always")
def weigh_eois(eois, w, out):
    """out[i] = (x, y, w[kind]) of the neutral EoI rows eois[i] = (x, y, kind) (horde.observation):
    each EoI weighed by its kind's priority. eois, out: float64[C, 3] (may be one array);
    w: float64[kinds]."""
    for i in range(eois.shape[0]):
        out[i, 0] = eois[i, 0]
        out[i, 1] = eois[i, 1]
        out[i, 2] = w[int(eois[i, 2])]


PRIORITIES = ("static", "oracle", "learned")
"""How the EoI weights (w_GOOD, w_BAD), the agent's priorities, are set (docs/moving-rewards.md):
``static`` the rewards of the game at the start, fixed; ``oracle`` the rewards the game pays
now, told by the env; ``learned`` from 0 by least mean squares on the reward alone."""
STATIC, ORACLE, LEARNED = range(3)
PRIORITY_RATE = 1.0
"""Default LMS rate of learned priorities, chosen on the selection seed (docs/moving-rewards.md)."""


def priorities_code(priorities) -> int:
    """STATIC / ORACLE / LEARNED of a priorities name, or ValueError naming the allowed ones."""
    try:
        return PRIORITIES.index(str(priorities).strip().lower())
    except ValueError:
        raise ValueError(f"priorities={priorities!r} not allowed; choose one of "
                         f"{list(PRIORITIES)}") from None


@njit(cache=True, inline="always")
def learn_priorities(w, reward, n_good, n_bad, rate):
    """One LMS step of the priorities w = float64[2] (w_GOOD, w_BAD) on one game step.

    The step's reward regressed on its captures by kind: with the prediction
    ``p = w_GOOD n_good + w_BAD n_bad`` and the error ``e = reward - p`` (computed
    before either weight moves), ``w_k += rate * e * n_k / (n_good² + n_bad²)``:
    normalised LMS. On a step with one capture (almost all of them) this is the plain
    LMS step ``rate * e * n_k``; the normalisation keeps the steps with several
    captures stable for every rate in (0, 1] (plain LMS has gain ``rate * Σ n_k²`` and
    overshoots beyond 2: docs/moving-rewards.md). A step without captures changes nothing.
    """
    nn = n_good * n_good + n_bad * n_bad
    if nn == 0:
        return
    err = reward - (w[0] * n_good + w[1] * n_bad)
    step = rate * err / nn
    w[0] += step * n_good
    w[1] += step * n_bad


def map_scales(maps, scale, board=None) -> np.ndarray:
    """float64[M]: scale_N for each map (maps: a name, resolutions or MapSpecs) on ``board``
    (a :class:`horde.maps.Board`, default the paper's), from its receptive field."""
    from horde.maps import Board
    from horde.modalities import as_specs

    s = Scale.parse(scale)
    board = Board() if board is None else board
    return np.array([s.factor(m.modality.receptive_field(m.n, board)) for m in as_specs(maps)],
                    dtype=np.float64)


@njit(cache=True, inline="always")
def uniform_index(rng, n):
    """floor(u * n) for one uniform double u in [0, 1): an int64 in [0, n).

    One ``rng.random()`` (a few ns compiled) rather than ``rng.integers``
    (about 15 times dearer in numba); bias below 2^-50, none for n = 4.
    """
    return int(rng.random() * n)


@njit(cache=True, inline="always")
def random_action(rng):
    """A uniformly random thrust (Brownian-motion control): int64 in [0, 4)."""
    return uniform_index(rng, NUM_THRUSTS)


@njit(cache=True, inline="always")
def select_among(qtot, n, epsilon, rng):
    """argmax_a qtot[a] over the first ``n`` actions, uniform random tie-break; ε-greedy.

    qtot: float64[>= n].  With epsilon > 0, one uniform draw decides exploration
    (then one more picks the action); ties cost one draw; otherwise no draw.
    """
    if epsilon > 0.0:
        if rng.random() < epsilon:
            return uniform_index(rng, n)
    best = qtot[0]
    best_a = 0
    n_best = 1
    for a in range(1, n):
        v = qtot[a]
        if v > best:
            best = v
            best_a = a
            n_best = 1
        elif v == best:
            n_best += 1
    if n_best == 1:
        return best_a
    j = uniform_index(rng, n_best)
    for a in range(n):
        if qtot[a] == best:
            if j == 0:
                return a
            j -= 1
    return best_a  # unreachable


@njit(cache=True, inline="always")
def select_action(qtot, epsilon, rng):
    """:func:`select_among` over the four thrusts (qtot: float64[4])."""
    return select_among(qtot, NUM_THRUSTS, epsilon, rng)


@njit(cache=True)
def select_among_boxed(qtot, n, epsilon, box):
    """:func:`select_among` drawing from ``box.rng`` (``horde.rngbox``: cheap per call)."""
    return select_among(qtot, n, epsilon, box.rng)


def _build_superposition(salt):
    """q_total and act, keyed to the source of the maps' kernels (see horde._jit)."""

    @njit(cache=True, inline="always")
    def q_total(q, mi, es, ek, eois, scales, out):
        """Q_tot(s, ·) into out: float64[>= A] (its first A entries; A = ``mi[:, MI_A]``).

        q: float32[total] flat tables; mi: int64[M, 8] compiled map arrays (horde.maps);
        es, ek: int64[M, C] the state row and target column each EoI reads in each map
        (horde.maps.observe_eois); eois: float64[C, >=3] rows (x, y, w); scales: float64[M].
        Per map and action, the EoIs' terms are summed in EoI order, then scaled and added.
        """
        salt  # cache key (horde._jit): recompile when a map's kernels change
        n_a = mi[0, MI_A] if mi.shape[0] > 0 else NUM_THRUSTS
        for a in range(n_a):
            out[a] = 0.0
        C = eois.shape[0]
        for m in range(mi.shape[0]):
            K = mi[m, MI_K]
            base = mi[m, MI_QOFF]
            sc = scales[m]
            if n_a != 4:
                for a in range(n_a):
                    acc = 0.0
                    for i in range(C):
                        acc += eois[i, 2] * q[base + (es[m, i] * n_a + a) * K + ek[m, i]]
                    out[a] += sc * acc
                continue
            # WaterWorld's four thrusts, unrolled (the same sums in the same order: speed)
            acc0 = 0.0
            acc1 = 0.0
            acc2 = 0.0
            acc3 = 0.0
            for i in range(C):
                r = base + es[m, i] * 4 * K + ek[m, i]  # Q[s_i, 0, k_i]
                w = eois[i, 2]
                acc0 += w * q[r]
                acc1 += w * q[r + K]
                acc2 += w * q[r + 2 * K]
                acc3 += w * q[r + 3 * K]
            out[0] += sc * acc0
            out[1] += sc * acc1
            out[2] += sc * acc2
            out[3] += sc * acc3

    @njit(cache=True, inline="always")
    def act(q, mi, mf, body, eois, scales, epsilon, rng, st, kt, nst, es, ek, qtot):
        """The neoRL agent's action for the body (x, y, vx, vy) = body[:4]: int64 in [0, A).

        A = ``mi[0, MI_A]``, the tables' actions (WaterWorld: the four thrusts). Writes the
        maps' streams at decision time (st, kt, nst: the s of the coming transition,
        horde.maps.observe_streams), each EoI's reading (es, ek) and Q_tot (qtot:
        float64[A]) into the given buffers, so the caller learns from st without
        recomputing it.
        """
        salt  # cache key (horde._jit)
        observe_streams(mi, mf, body, eois, st, kt, nst)
        observe_eois(mi, mf, eois, st, es, ek)
        q_total(q, mi, es, ek, eois, scales, qtot)
        return select_among(qtot, mi[0, MI_A], epsilon, rng)

    @njit(cache=True)
    def act_boxed(q, mi, mf, body, eois, scales, epsilon, box, st, kt, nst, es, ek, qtot):
        """:func:`act` drawing from ``box.rng`` (a ``horde.rngbox.RngBox``, cheap to
        pass on every call: the API door's per-step entry point)."""
        salt  # cache key (horde._jit)
        return act(q, mi, mf, body, eois, scales, epsilon, box.rng, st, kt, nst, es, ek, qtot)

    return q_total, act, act_boxed


q_total, act, act_boxed = _build_superposition(source_salt(*KERNEL_MODULES, "horde.learners"))
