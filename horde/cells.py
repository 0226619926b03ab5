"""Cell arithmetic: a coordinate's interval, a position's cell, compiled once for every map.

A map of resolution n tiles ``[0, ex] x [0, ey]`` into n x n cells:
``col = floor(x / ex * n)``, ``row = floor(y / ey * n)``, both clipped to
``[0, n - 1]``, cell ``row * n + col`` (row-major; docs/method.md, "NRES place-cell
maps"). The grids centred on 0 (velocity cells, object-vector cells) are the same
interval of ``u + half`` over ``2 half``. The one idea: every reader of a cell (the hot
loop, the Python maps, the modalities) calls these very functions, so they never
disagree. This module imports nothing from horde: the modalities and the maps build on it.
"""
from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def axis_bin(u, extent, n):
    """Interval of one coordinate: ``floor(u / extent * n)`` clipped to [0, n-1].

    u: float64 position (pixels); extent: float64 side of the tiled square;
    n: int64 resolution.  Returns int64.  The division comes before the
    multiplication, exactly as docs/method.md writes it, so that Python and
    compiled callers agree to the bit.
    """
    b = math.floor(u / extent * n)
    if b < 0:
        return 0
    if b > n - 1:
        return n - 1
    return int(b)


@njit(cache=True, inline="always")
def centred_bin(u, half, n):
    """Interval of a coordinate on a grid centred on 0: ``floor((u + half) / (2 half) * n)``
    clipped to [0, n-1] — :func:`axis_bin` of ``u + half`` over ``2 half``, the same
    operations in the same order. The velocity cells and the object-vector cells use it.
    """
    return axis_bin(u + half, 2.0 * half, n)


@njit(cache=True, inline="always")
def cell_of(x, y, n, ex, ey):
    """Cell index ``row * n + col`` of position (x, y) in a map of resolution n.

    x, y: float64 pixels in the capture-box-centre frame; n: int64;
    ex, ey: float64 extent of the tiled square.  Returns int64 in [0, n*n).
    """
    return axis_bin(y, ey, n) * n + axis_bin(x, ex, n)


@njit(cache=True, inline="always")
def cells_of(x, y, ns, ex, ey, out):
    """Cells of (x, y) in every map of a set: ``out[m] = cell_of(x, y, ns[m], ...)``.

    ns: int64[M] resolutions; out: int64[M] (written in place, no allocation).
    """
    for m in range(ns.shape[0]):
        out[m] = cell_of(x, y, ns[m], ex, ey)
