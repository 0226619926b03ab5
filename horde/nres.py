"""NRES place-cell maps: position -> cell, multi-resolution sets, learner names.

A map of resolution N tiles the square the player's capture-box centre can
occupy, ``[0, ex] x [0, ey]`` with ``(ex, ey) = (W - 2r, H - 2r)``, into N x N
mutually exclusive cells (docs/method.md, "NRES place-cell maps").  A position
maps to ``col = floor(x / ex * N)``, ``row = floor(y / ey * N)``, both clipped
to ``[0, N - 1]``, and to the cell index ``row * N + col`` (row-major).  The
same formula, clipped, maps the elements of interest (creeps), so every cell an
EoI can occupy is a cell the agent can reach.  Each cell of each map owns one
learner; a :class:`MapSet` names them with a stable global index
``learner_<i>`` (maps in the order given, cells row-major) and a readable label
``N7[row,col]``.  Both forms (and a plain int) are accepted wherever a learner
is named.  The cell lookup used in the hot loop is the compiled :func:`cell_of`
(``horde.cells``, re-exported here); the Python methods call the very same
function, so the two never disagree.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Iterable, Sequence, Union

import numpy as np

from horde.cells import axis_bin, cell_of, cells_of, centred_bin  # noqa: F401 (the kernels' home)
from horde.modalities import as_specs, parse_map, parse_maps

LearnerName = Union[int, np.integer, str]

_LABEL_RE = re.compile(r"^\s*([A-Za-z]+\d+(?:v\d+)?(?:h\d+)?)\s*\[\s*(-?\d+)\s*,\s*(-?\d+)\s*\]\s*$")
_INDEX_RE = re.compile(r"^\s*learner_(\d+)\s*$")


def parse_map_name(name: str) -> int:
    """``"N7"`` -> 7: the resolution of a place map. Raises ValueError for anything else."""
    spec = parse_map(name)
    if not spec.is_place or spec.v_given:
        raise ValueError(f"bad map name {name!r}: expected a place map 'N<k>' with k >= 1, e.g. 'N7'")
    return spec.n


def parse_resolutions(name: str) -> tuple[int, ...]:
    """``"N3+N7+N23"`` -> (3, 7, 23); ``"N10"`` -> (10,): a set of place maps only.

    Raises ValueError for an empty part, a bad part, N0, a map listed twice, or a map
    of another modality (for those use ``horde.modalities.parse_maps``).
    """
    specs = parse_maps(name)
    other = [s.name for s in specs if not s.is_place or s.v_given]
    if other:
        raise ValueError(f"bad map-set name {name!r}: {', '.join(other)} is not a plain place map "
                         "'N<k>' (resolutions name place maps only)")
    return tuple(s.n for s in specs)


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
    """An ordered set of maps (any modalities) and the names of their learners.

    maps: a name (``"N3+N7v3+N23"``), resolutions (place maps, e.g. (3, 7, 23)) or
    MapSpecs (horde.modalities); extent: (ex, ey) as for PlaceCellMap. Learner ``i``
    (global, ``learner_<i>``) belongs to map ``m`` with
    ``offsets[m] <= i < offsets[m + 1]``, in column ``j = i - offsets[m]`` of the map's
    table, aimed at target ``specs[m].learners[j]`` (``j`` itself for place maps: every
    cell owns a learner; an object-vector map keeps the ones its ``MapSpec.keep`` names,
    by default its centre learner alone). Its label is ``<map>[row,col]`` of its target
    (``N7[2,4]``, ``N7v3[2,4]``: a place map's targets are its cells, whatever its
    velocity suffix; ``O11[5,5]``).

    Arrays: ``ns: int64[M]`` resolutions and ``offsets: int64[M + 1]`` global learner
    offsets. ``maps[m]`` is the PlaceCellMap of a place map's target cells.
    """

    def __init__(self, maps: Sequence[int] | str = (3, 7, 23), extent=(226.0, 226.0)):
        self.specs = as_specs(maps)
        self.extent = _validate_extent(extent)
        self.resolutions = tuple(s.n for s in self.specs)
        self.maps = tuple(PlaceCellMap(s.n, self.extent) if s.is_place else None
                          for s in self.specs)
        self.ns = np.array(self.resolutions, dtype=np.int64)
        self.offsets = np.zeros(len(self.specs) + 1, dtype=np.int64)
        self.offsets[1:] = np.cumsum([s.num_learners for s in self.specs])
        self._by_name = {s.name: m for m, s in enumerate(self.specs)}
        self._grids = [s.modality.target_grid(s.n) for s in self.specs]

    # -- basics ---------------------------------------------------------------
    @property
    def name(self) -> str:
        """Canonical name, e.g. ``"N3+N7+N23"``."""
        return "+".join(s.name for s in self.specs)

    @property
    def num_learners(self) -> int:
        return int(self.offsets[-1])

    @property
    def place_only(self) -> bool:
        """Whether every map is a plain place map ``N<n>`` (the paper's agents)."""
        return all(s.is_place and s.v == 1 for s in self.specs)

    def __len__(self) -> int:
        return len(self.specs)

    def __iter__(self):
        return iter(self.specs)

    def __repr__(self) -> str:
        return f"MapSet({self.name}, extent={self.extent})"

    def map_index(self, map_) -> int:
        """Position in this set of a map given by name (``"N7v3"``) or by resolution n.

        A bare n names the place map ``N<n>`` (or the only map of resolution n).
        """
        if isinstance(map_, str):
            try:
                key = parse_map(map_).key
            except ValueError as exc:
                raise ValueError(f"{exc}; maps of this agent are {self.name}") from None
            for m, s in enumerate(self.specs):
                if s.key == key:
                    return m
            raise ValueError(f"no map {map_.strip()} in {self.name}; maps are {self.name}")
        if isinstance(map_, bool) or not isinstance(map_, (int, np.integer)):
            raise ValueError(f"a map is named like 'N7' (or by its resolution), got {map_!r}; "
                             f"maps are {self.name}")
        n = int(map_)
        hits = [m for m, s in enumerate(self.specs) if s.n == n]
        plain = [m for m in hits if self.specs[m].is_place and self.specs[m].v == 1]
        if plain:
            return plain[0]
        if len(hits) == 1:
            return hits[0]
        if not hits:
            raise ValueError(f"no map N{n} in {self.name}; maps are {self.name}")
        raise ValueError(f"resolution {n} is ambiguous in {self.name}: name the map, e.g. "
                         f"{self.specs[hits[0]].name!r}")

    def cells(self, x: float, y: float) -> np.ndarray:
        """int64[M]: the place cell of (x, y) in each map's grid (compiled lookup)."""
        out = np.empty(len(self.specs), dtype=np.int64)
        cells_of(float(x), float(y), self.ns, self.extent[0], self.extent[1], out)
        return out

    # -- learner names --------------------------------------------------------
    def _label_range(self, m: int) -> str:
        s, (rows, cols) = self.specs[m], self._grids[m]
        if s.keeps_all:
            return f"{s.name}[0..{rows - 1},0..{cols - 1}]"
        ks = s.learners
        r0, r1, c0, c1 = ks[0] // cols, ks[-1] // cols, ks[0] % cols, ks[-1] % cols
        span = (f"{s.name}[{r0},{c0}]" if len(ks) == 1 else
                f"{s.name}[{r0}..{r1},{c0}..{c1}]")
        return f"{span} (the learners it keeps, object_vector_keep={s.keep})"

    def valid_range(self) -> str:
        labels = ", ".join(self._label_range(m) for m in range(len(self.specs)))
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
                map_name, row, col = m.group(1), int(m.group(2)), int(m.group(3))
                pos = self._by_name.get(map_name)
                if pos is None:
                    try:
                        pos = self.map_index(map_name)
                    except ValueError:
                        pos = None
                if pos is not None:
                    rows, cols = self._grids[pos]
                    if 0 <= row < rows and 0 <= col < cols:
                        j = self.specs[pos].column(row * cols + col)
                        if j is None:
                            s = self.specs[pos]
                            raise ValueError(
                                f"learner {learner!r} was not kept: {s.name} keeps "
                                f"{self._label_range(pos)}; keep more with "
                                f"object_vector_keep (AgentConfig, --set), e.g. "
                                f"{max(abs(row - rows // 2), abs(col - cols // 2))} for this "
                                f"one, {rows // 2} for all {rows * cols}")
                        return int(self.offsets[pos]) + j
            raise self._unknown(learner)
        raise self._unknown(learner)

    def locate(self, learner: LearnerName) -> tuple[int, int]:
        """(map position m, column j of its table) of a learner, any accepted name."""
        i = self.learner_index(learner)
        m = int(np.searchsorted(self.offsets, i, side="right")) - 1
        return m, i - int(self.offsets[m])

    def target(self, learner: LearnerName) -> tuple[int, int]:
        """(map position m, target k within that map) of a learner: the cell that pays it
        (its column j for place maps; ``specs[m].learners[j]`` in general)."""
        m, j = self.locate(learner)
        return m, self.specs[m].learners[j]

    def learner_name(self, learner: LearnerName) -> str:
        """``"learner_<i>"`` (the stable public id, PettingZoo's descriptor_index form)."""
        return f"learner_{self.learner_index(learner)}"

    def learner_label(self, learner: LearnerName) -> str:
        """``"N7[row,col]"`` (readable): the map and the learner's target cell."""
        m, k = self.target(learner)
        cols = self._grids[m][1]
        return f"{self.specs[m].name}[{k // cols},{k % cols}]"

    def learner_names(self) -> list[str]:
        return [f"learner_{i}" for i in range(self.num_learners)]

    def learner_labels(self) -> list[str]:
        return [f"{s.name}[{k // c},{k % c}]" for s, (r, c) in zip(self.specs, self._grids)
                for k in s.learners]
