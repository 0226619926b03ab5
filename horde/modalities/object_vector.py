"""Object-vector cells ``O<m>``: one learner set that serves every creep, anywhere on the board.

An object-vector map does not tile the board: it tiles the *displacement* of an
element of interest (EoI) from the body (docs/modalities.md, "Object-vector
cells"). For EoI i, ``d_i = creep_i - body`` in pixels, each in the frame the game
keeps it (the creep's centre, the body's capture-box centre), so a capture is
``|round(d)| < 2r`` on both axes. The grid is m x m (m odd, >= 3) over
``[-E, E]²`` with ``E = W - r`` for columns (``H - r`` for rows), W, H the board and
r the creeps' radius: ``col = floor((dx + E) / (2E) * m)`` clipped to
``[0, m - 1]``, rows likewise with dy, cells row-major. The centre cell
``k0 = (m // 2) * m + m // 2`` holds ``d = 0``: the capture box.

Streams: every EoI is its own stream, C per step. Stream i's state is the cell of
``d_i`` (joined with the body's velocity cell for ``O<m>v<V>``, ``horde.modalities.velocity``)
and its target the same cell: the learner aimed at target k has the cumulant
``[cell(d_i') == k]``. Every kept learner learns from all C streams, in creep order,
with the one rule (``horde.learners.update_map``). Which positions the streams see
after a step (a caught creep where it was caught, before it respawns; nothing across
a board reset) is the game's business: ``envs.waterworld.core.decide`` tracks it.

Arbiter: EoI i reads ``Q[s_i, :, k0]``, the learner of "the object is in my
capture box". Scale: by the receptive field of a cell, as place maps (``area``: the
player's square over a cell, :meth:`ObjectVectorModality.receptive_field`).

Kept learners: the arbiter reads the centre learner only, and each learner's update
reads and writes its own column only, so the other m² - 1 learners are kept only when
a reader asks for them (``MapSpec.keep`` = ``AgentConfig.object_vector_keep``): the
learners whose target lies within ``keep`` cells of k0 on both axes, a square of
``w = 2 keep + 1`` cells (clipped to the grid), their columns row-major in it. With
``keep = 0`` (the default) the table is ``Q[s, a, 0]``, the centre learner alone, and
its values and every decision are bit for bit those of the map with all m² learners.

The kernels read map m's row of the compiled map arrays (``horde.maps``): mf holds
(E_x, E_y, vmax, keep). ``kt[m, i]``, the target stream i entered, is written as the
*column* of its learner, or ``-1 - cell`` when that cell keeps no learner (so two
streams' codes are equal exactly when their cells are: ``learn_on="cell_change"``
compares them).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from horde.cells import centred_bin
from horde.modalities.base import MF_AUX, MF_EX, MF_EY, MF_VMAX, MI_K, MI_N, MI_V, Modality
from horde.modalities.velocity import join

OBJECT_VECTOR = 1
"""The kind code of object-vector maps in the compiled map arrays."""


class ObjectVectorModality(Modality):
    prefix = "O"
    kind = OBJECT_VECTOR
    title = "object-vector cells"
    example = "O11"
    reads_eois = True
    """Its streams read the EoIs after the step (where a caught creep was caught)."""
    flush_subnormals = True
    """Its arbiter often pins the body to a wall, where learner values decay into subnormal
    floats, each update of which costs a microcode assist (``horde.fpmode``)."""

    def check_resolution(self, n: int, name: str) -> None:
        if n < 3 or n % 2 == 0:
            why = "even" if n % 2 == 0 else "below 3"
            raise ValueError(f"bad map name {name!r}: an object-vector map's resolution m must "
                             f"be odd and >= 3 (its centre cell holds the capture box), got m={n} "
                             f"({why}); e.g. 'O11'")

    def streams(self, num_eois: int) -> int:
        return int(num_eois)

    def centre(self, n: int) -> int:
        """k0: the centre cell (row = col = (m - 1) / 2), where d = 0."""
        return (n // 2) * n + n // 2

    def normal_keep(self, n: int, keep: int) -> int:
        """keep clipped to (m - 1) / 2: every value from there on keeps all m² learners."""
        return min(int(keep), n // 2)

    def learner_targets(self, n: int, keep: int) -> tuple[int, ...]:
        """The targets within ``keep`` cells of the centre on both axes, row-major."""
        c, r = n // 2, self.normal_keep(n, keep)
        return tuple(row * n + col for row in range(c - r, c + r + 1)
                     for col in range(c - r, c + r + 1))

    def receptive_field(self, n: int, board) -> float:
        """The player's square over one displacement cell: ``(ex m / 2E_x) (ey m / 2E_y)``
        with (ex, ey) = (W - 2r, H - 2r) and a cell 2E/m wide (E = W - r): about (m / 2.1)²
        on the paper's board (27.3 for O11, an N5.2's cell), not m² (its cells are more than
        twice as wide as a place map's of the same m)."""
        e_x, e_y = self.half_widths(board)
        return (board.ex * n / (2.0 * e_x)) * (board.ey * n / (2.0 * e_y))

    def half_widths(self, board) -> tuple[float, float]:
        """(E_x, E_y) = (W - r, H - r) in pixels for a :class:`horde.maps.Board`."""
        r = board.radius
        if r is None:
            raise ValueError(f"an object-vector map needs the creeps' radius r of a board with "
                             f"player square {board.extent} (its grid spans W - r = ex + r): "
                             "give radius=... or build the agent from the env or its GameParams")
        return board.ex + r, board.ey + r

    def kernel_params(self, spec, board) -> tuple[float, float, float, float]:
        """(E_x, E_y, vmax, keep): the displacement grid's half-widths, velocity_max and the
        kept learners' reach around the centre (``MapSpec.keep``)."""
        e_x, e_y = self.half_widths(board)
        return e_x, e_y, board.velocity_max, float(spec.keep)



@njit(cache=True, inline="always")
def displacement_axis(d, e, m):
    """``floor((d + E) / (2E) * m)`` clipped to [0, m - 1] (int64): one axis of the grid."""
    return centred_bin(d, e, m)


@njit(cache=True, inline="always")
def displacement_cell(dx, dy, m, e_x, e_y):
    """Cell ``row * m + col`` of the displacement (dx, dy) in the m x m grid over [-E, E]²."""
    return displacement_axis(dy, e_y, m) * m + displacement_axis(dx, e_x, m)


@njit(cache=True, inline="always")
def kept_column(row, col, n, keep):
    """The table column of the learner of cell (row, col), or ``-1 - cell`` if it keeps none.

    The kept learners are the (2 keep + 1)² cells within ``keep`` of the centre, row-major;
    with ``keep = (n - 1) / 2`` that is every cell, and the column is the cell itself.
    """
    w = 2 * keep + 1
    dr = row - n // 2 + keep
    dc = col - n // 2 + keep
    if 0 <= dr < w and 0 <= dc < w:
        return dr * w + dc
    return -1 - (row * n + col)


@njit(cache=True, inline="always")
def ov_streams(mi, mf, m, body, eois, st, kt):
    """Map m's C streams: ``st[m, i]`` the state of ``d_i = eois[i] - body`` (its cell joined
    with the body's velocity cell), ``kt[m, i]`` the column of the learner of that cell, or
    ``-1 - cell`` if the map keeps none there (module docstring). Returns C.

    body: float64[>= 4] (x, y, vx, vy); eois: float64[C, >= 2] rows (x, y, ...).
    """
    n = mi[m, MI_N]
    e_x = mf[m, MF_EX]
    e_y = mf[m, MF_EY]
    vmax = mf[m, MF_VMAX]
    keep = np.int64(mf[m, MF_AUX])
    v = mi[m, MI_V]
    for i in range(eois.shape[0]):
        row = displacement_axis(eois[i, 1] - body[1], e_y, n)
        col = displacement_axis(eois[i, 0] - body[0], e_x, n)
        st[m, i] = join(row * n + col, body[2], body[3], vmax, v)
        kt[m, i] = kept_column(row, col, n, keep)
    return eois.shape[0]


@njit(cache=True, inline="always")
def ov_readout(mi, mf, m, eois, st, es, ek):
    """EoI i reads row ``es[m, i]`` = its own stream's state, column ``ek[m, i]`` = the centre
    learner's: the middle of the kept square, ``(K - 1) / 2`` (k0 itself when all are kept)."""
    j0 = (mi[m, MI_K] - 1) // 2
    for i in range(eois.shape[0]):
        es[m, i] = st[m, i]
        ek[m, i] = j0
