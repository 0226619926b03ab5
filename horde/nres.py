"""NRES place-cell maps: position -> cell, multi-resolution sets, learner names.

A map of resolution N tiles the square the player's capture-box centre can
occupy, ``[0, ex] x [0, ey]`` with ``(ex, ey) = (W - 2r, H - 2r)``, into N x N
mutually exclusive cells (neorl-method.md, "NRES place-cell maps").  A position
maps to ``col = floor(x / ex * N)``, ``row = floor(y / ey * N)``, both clipped
to ``[0, N - 1]``, and to the cell index ``row * N + col`` (row-major).  The
same formula, clipped, maps the elements of interest (creeps), so every cell an
EoI can occupy is a cell the agent can reach.  Each cell of each map owns one
learner; a :class:`MapSet` names them with a stable global index
``learner_<i>`` (maps in the order given, cells row-major) and a readable label
``N7[row,col]``.  Both forms (and a plain int) are accepted wherever a learner
is named.  The cell lookup used in the hot loop is the compiled :func:`cell_of`;
the Python methods call the very same function, so the two never disagree.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Iterable, Sequence, Union

import numpy as np
from numba import njit

LearnerName = Union[int, np.integer, str]

_LABEL_RE = re.compile(r"^\s*N(\d+)\s*\[\s*(-?\d+)\s*,\s*(-?\d+)\s*\]\s*$")
_INDEX_RE = re.compile(r"^\s*learner_(\d+)\s*$")
_MAP_RE = re.compile(r"^N(\d+)$")


@njit(cache=True, inline="always")
def axis_bin(u, extent, n):
    """Interval of one coordinate: ``floor(u / extent * n)`` clipped to [0, n-1].

    u: float64 position (pixels); extent: float64 side of the tiled square;
    n: int64 resolution.  Returns int64.  The division comes before the
    multiplication, exactly as neorl-method.md writes it, so that Python and
    compiled callers agree to the bit.
    """
    b = math.floor(u / extent * n)
    if b < 0:
        return 0
    if b > n - 1:
        return n - 1
    return int(b)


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


def parse_map_name(name: str) -> int:
    """``"N7"`` -> 7.  Raises ValueError for anything else (including N0)."""
    if not isinstance(name, str):
        raise ValueError(f"map name must be a string like 'N7', got {name!r}")
    m = _MAP_RE.match(name.strip())
    if m is None:
        raise ValueError(f"bad map name {name!r}: expected 'N<k>' with k >= 1, e.g. 'N7'")
    n = int(m.group(1))
    if n < 1:
        raise ValueError(f"bad map name {name!r}: resolution must be >= 1")
    return n


def parse_resolutions(name: str) -> tuple[int, ...]:
    """``"N3+N7+N23"`` -> (3, 7, 23); ``"N10"`` -> (10,).

    Raises ValueError for an empty part, a bad part, N0, or a map listed twice.
    """
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"bad agent/map-set name {name!r}: expected e.g. 'N7' or 'N3+N7+N23'")
    parts = name.strip().split("+")
    res = []
    for part in parts:
        if not part.strip():
            raise ValueError(f"bad map-set name {name!r}: empty part between '+'")
        res.append(parse_map_name(part))
    dup = sorted({n for n in res if res.count(n) > 1})
    if dup:
        raise ValueError(
            f"bad map-set name {name!r}: map(s) {', '.join('N%d' % n for n in dup)} listed twice"
        )
    return tuple(res)


def validate_resolutions(resolutions: Iterable[int]) -> tuple[int, ...]:
    """Check a sequence of resolutions (ints >= 1, no duplicates); return it as a tuple."""
    try:
        res = tuple(resolutions)
    except TypeError:
        raise ValueError(f"resolutions must be a sequence of ints, got {resolutions!r}") from None
    if not res:
        raise ValueError("resolutions must hold at least one map, got an empty sequence")
    out = []
    for n in res:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise ValueError(f"resolution must be an int >= 1, got {n!r}")
        if n < 1:
            raise ValueError(f"resolution must be an int >= 1, got {n!r}")
        out.append(int(n))
    if len(set(out)) != len(out):
        dup = sorted({n for n in out if out.count(n) > 1})
        raise ValueError(f"resolutions {out}: map(s) {', '.join('N%d' % n for n in dup)} listed twice")
    return tuple(out)


def _validate_extent(extent) -> tuple[float, float]:
    try:
        ex, ey = (float(v) for v in extent)
    except (TypeError, ValueError):
        raise ValueError(f"extent must be a pair of positive floats (ex, ey), got {extent!r}") from None
    if not (ex > 0 and ey > 0 and math.isfinite(ex) and math.isfinite(ey)):
        raise ValueError(f"extent must be a pair of positive finite floats, got {extent!r}")
    return ex, ey


@dataclass(frozen=True)
class PlaceCellMap:
    """One NRES map: N x N cells over ``[0, ex] x [0, ey]``.

    n: resolution N (cells per axis); extent: (ex, ey) = (W - 2r, H - 2r), the
    square the player's capture-box centre lives in (GameParams.extent).
    """

    n: int
    extent: tuple[float, float] = (226.0, 226.0)

    def __post_init__(self):
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 1:
            raise ValueError(f"PlaceCellMap: n must be an int >= 1, got {self.n!r}")
        object.__setattr__(self, "n", int(self.n))
        object.__setattr__(self, "extent", _validate_extent(self.extent))

    @property
    def name(self) -> str:
        return f"N{self.n}"

    @property
    def num_cells(self) -> int:
        return self.n * self.n

    def cell(self, x: float, y: float) -> int:
        """Cell index (row-major) of position (x, y); same compiled code as the hot loop."""
        return int(cell_of(float(x), float(y), self.n, self.extent[0], self.extent[1]))

    def row_col(self, cell: int) -> tuple[int, int]:
        cell = self._check_cell(cell)
        return divmod(cell, self.n)

    def cell_index(self, row: int, col: int) -> int:
        if not (0 <= row < self.n and 0 <= col < self.n):
            raise ValueError(
                f"{self.name}: cell [{row},{col}] out of range; rows and cols are 0..{self.n - 1}"
            )
        return int(row) * self.n + int(col)

    def _check_cell(self, cell) -> int:
        if isinstance(cell, bool) or not isinstance(cell, (int, np.integer)) or not (
            0 <= cell < self.num_cells
        ):
            raise ValueError(f"{self.name}: cell {cell!r} out of range 0..{self.num_cells - 1}")
        return int(cell)


class MapSet:
    """An ordered multi-resolution set of maps and the names of their learners.

    resolutions: e.g. (3, 7, 23); extent: (ex, ey) as for PlaceCellMap.
    Learner ``i`` (global, ``learner_<i>``) belongs to map ``m`` with
    ``offsets[m] <= i < offsets[m + 1]``, cell ``i - offsets[m]``.

    Arrays for compiled code: ``ns: int64[M]`` resolutions and
    ``offsets: int64[M + 1]`` global learner offsets.
    """

    def __init__(self, resolutions: Sequence[int] | str = (3, 7, 23), extent=(226.0, 226.0)):
        if isinstance(resolutions, str):
            resolutions = parse_resolutions(resolutions)
        self.resolutions = validate_resolutions(resolutions)
        self.extent = _validate_extent(extent)
        self.maps = tuple(PlaceCellMap(n, self.extent) for n in self.resolutions)
        self.ns = np.array(self.resolutions, dtype=np.int64)
        self.offsets = np.zeros(len(self.resolutions) + 1, dtype=np.int64)
        self.offsets[1:] = np.cumsum(self.ns * self.ns)
        self._by_n = {n: m for m, n in enumerate(self.resolutions)}

    # -- basics ---------------------------------------------------------------
    @property
    def name(self) -> str:
        """Canonical name, e.g. ``"N3+N7+N23"``."""
        return "+".join(f"N{n}" for n in self.resolutions)

    @property
    def num_learners(self) -> int:
        return int(self.offsets[-1])

    def __len__(self) -> int:
        return len(self.maps)

    def __iter__(self):
        return iter(self.maps)

    def __repr__(self) -> str:
        return f"MapSet({self.name}, extent={self.extent})"

    def map_index(self, n: int) -> int:
        """Position of the map of resolution n in this set."""
        try:
            return self._by_n[int(n)]
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"no map N{n} in {self.name}; maps are {self.name}") from None

    def cells(self, x: float, y: float) -> np.ndarray:
        """int64[M]: the cell of (x, y) in each map (compiled lookup)."""
        out = np.empty(len(self.maps), dtype=np.int64)
        cells_of(float(x), float(y), self.ns, self.extent[0], self.extent[1], out)
        return out

    # -- learner names --------------------------------------------------------
    def valid_range(self) -> str:
        labels = ", ".join(f"N{n}[0..{n - 1},0..{n - 1}]" for n in self.resolutions)
        return f"learner_0 .. learner_{self.num_learners - 1}, or a label {labels}"

    def _unknown(self, name) -> ValueError:
        return ValueError(f"unknown learner {name!r} in {self.name}; valid: {self.valid_range()}")

    def learner_index(self, learner: LearnerName) -> int:
        """Global index of a learner named by int, ``"learner_<i>"``, ``"<i>"`` or ``"N7[r,c]"``."""
        if isinstance(learner, bool):
            raise self._unknown(learner)
        if isinstance(learner, (int, np.integer)):
            i = int(learner)
            if 0 <= i < self.num_learners:
                return i
            raise self._unknown(learner)
        if isinstance(learner, str):
            m = _INDEX_RE.match(learner)
            if m is None and learner.strip().isdigit():
                m = re.match(r"(\d+)", learner.strip())
            if m is not None:
                i = int(m.group(1))
                if 0 <= i < self.num_learners:
                    return i
                raise self._unknown(learner)  # the name as given, not the bare number
            m = _LABEL_RE.match(learner)
            if m is not None:
                n, row, col = (int(g) for g in m.groups())
                if n in self._by_n and 0 <= row < n and 0 <= col < n:
                    return int(self.offsets[self._by_n[n]]) + row * n + col
            raise self._unknown(learner)
        raise self._unknown(learner)

    def locate(self, learner: LearnerName) -> tuple[int, int]:
        """(map position m, cell k within that map) of a learner, any accepted name."""
        i = self.learner_index(learner)
        m = int(np.searchsorted(self.offsets, i, side="right")) - 1
        return m, i - int(self.offsets[m])

    def learner_name(self, learner: LearnerName) -> str:
        """``"learner_<i>"`` (the stable public id, PettingZoo's descriptor_index form)."""
        return f"learner_{self.learner_index(learner)}"

    def learner_label(self, learner: LearnerName) -> str:
        """``"N7[row,col]"`` (readable)."""
        m, k = self.locate(learner)
        n = self.resolutions[m]
        return f"N{n}[{k // n},{k % n}]"

    def learner_names(self) -> list[str]:
        return [f"learner_{i}" for i in range(self.num_learners)]

    def learner_labels(self) -> list[str]:
        return [f"N{n}[{k // n},{k % n}]" for n in self.resolutions for k in range(n * n)]
