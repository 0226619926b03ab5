"""The heading suffix ``h<H>``: the body's direction, joined with a place map's state.

A map named ``N<n>h<H>`` (``N16h4``) reads the state ``s = b * H + h``: ``b`` the place
map's state (with its velocity suffix, if any: ``N7v3h4`` is ``(p V² + v) H + h``) and ``h``
the cell of the body's heading (``horde.observation``: an angle in radians from +x towards
+y) among H directions centred on 0, pi/H ... : ``h = floor(heading / (2 pi) * H + 1/2) mod H``,
so H = 4 reads MiniGrid's four directions (east, south, west, north) exactly. Targets,
cumulants and the arbiter's rule stay the place map's (learner k is paid on entering place
cell k, whichever way it faces), so ``h1`` is the map without heading. The one idea: where
the actions are egocentric (turn left, turn right, forward) the value of an action depends
on the direction, so the learners' state must hold it.

Compiled: a place map with H > 1 has the kind ``HEADED_PLACE`` in the map arrays and H in
its ``mf`` column ``MF_AUX`` (``horde.maps``), so the kernels of plain place maps, and every
result of them, are untouched. Only bodies with a heading (``body[4]``) may use it: the
WaterWorld doors refuse such maps.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from horde.cells import cell_of
from horde.modalities.base import MF_AUX, MF_EX, MF_EY, MF_VMAX, MI_N, MI_V
from horde.modalities.velocity import join

HEADED_PLACE = 2
"""The kind code of place maps with a heading suffix in the compiled map arrays."""
BODY_HEADING = 4
"""The body's heading float (``horde.observation.BODY_HEADING``)."""


@njit(cache=True, inline="always")
def heading_cell(theta, h):
    """``floor(theta / (2 pi) * H + 1/2) mod H`` (int64): the nearest of H directions."""
    c = math.floor(theta / (2.0 * math.pi) * h + 0.5)
    c = c % h
    return np.int64(c)


@njit(cache=True, inline="always")
def headed_place_streams(mi, mf, m, body, st, kt):
    """Map m's one stream: ``st[m, 0]`` = (place state) * H + heading cell, ``kt[m, 0]`` the
    place cell. Returns 1. body: float64[5] (x, y, vx, vy, heading)."""
    n = mi[m, MI_N]
    h = np.int64(mf[m, MF_AUX])
    p = cell_of(body[0], body[1], n, mf[m, MF_EX], mf[m, MF_EY])
    st[m, 0] = join(p, body[2], body[3], mf[m, MF_VMAX], mi[m, MI_V]) * h + \
        heading_cell(body[BODY_HEADING], h)
    kt[m, 0] = p
    return 1


def refuse_headings(specs, where: str) -> None:
    """ValueError (one line) if a map of ``specs`` has a heading suffix: ``where`` has no heading."""
    named = [s.name for s in specs if s.h > 1]
    if named:
        raise ValueError(f"{', '.join(named)}: the heading suffix 'h<H>' needs a body with a "
                         f"heading; {where} has none (drop the suffix, e.g. "
                         f"{named[0].split('h')[0]!r})")
