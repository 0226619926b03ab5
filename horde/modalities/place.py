"""Place cells ``N<n>``, the paper's modality, as one entry of the modality registry.

State: the body's cell ``p`` in an N x N map over the square its capture-box
centre lives in (``horde.cells.cell_of``), joined with its velocity cell when the
map has the suffix ``v<V>`` (``horde.modalities.velocity``). One stream per step: the body's
transition, whose target entered is the new place cell ``p'`` (learner k's
cumulant is ``[p' == k]``, whatever the velocity). Arbiter: EoI i is read at the
body's state, in the column of its own place cell: ``Q[s, :, cell(EoI_i)]``.
The kernels read map m's row of the compiled map arrays (``horde.maps``).
"""
from __future__ import annotations

from numba import njit

from horde.cells import cell_of
from horde.modalities.base import MF_EX, MF_EY, MF_VMAX, MI_N, MI_V, Modality
from horde.modalities.velocity import join

PLACE = 0
"""The kind code of place-cell maps in the compiled map arrays."""


class PlaceModality(Modality):
    prefix = "N"
    kind = PLACE
    title = "place cells"
    example = "N7"
    takes_heading = True

    def kernel_params(self, spec, board) -> tuple[float, float, float, float]:
        """(ex, ey, vmax, H) for map ``spec``: the player's square, velocity_max and its
        heading cells (0.0 without the suffix, ``horde.modalities.heading``)."""
        return board.ex, board.ey, board.velocity_max, float(spec.h) if spec.h > 1 else 0.0

    def kernel_kind(self, spec) -> int:
        """The kind its kernels dispatch on: ``HEADED_PLACE`` with a heading suffix."""
        from horde.modalities.heading import HEADED_PLACE

        return HEADED_PLACE if spec.h > 1 else self.kind



@njit(cache=True, inline="always")
def place_streams(mi, mf, m, body, st, kt):
    """Map m's one stream: ``st[m, 0]`` the body's state, ``kt[m, 0]`` its place cell. Returns 1.

    body: float64[>= 4] (x, y, vx, vy) of the body (capture-box centre, pixels/s).
    """
    n = mi[m, MI_N]
    p = cell_of(body[0], body[1], n, mf[m, MF_EX], mf[m, MF_EY])
    st[m, 0] = join(p, body[2], body[3], mf[m, MF_VMAX], mi[m, MI_V])
    kt[m, 0] = p
    return 1


@njit(cache=True, inline="always")
def place_readout(mi, mf, m, eois, st, es, ek):
    """EoI i reads row ``es[m, i]`` = the body's state, column ``ek[m, i]`` = its place cell."""
    n = mi[m, MI_N]
    ex = mf[m, MF_EX]
    ey = mf[m, MF_EY]
    s = st[m, 0]
    for i in range(eois.shape[0]):
        es[m, i] = s
        ek[m, i] = cell_of(eois[i, 0], eois[i, 1], n, ex, ey)
