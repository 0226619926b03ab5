"""Agents: NeoRLAgent (maps + OVF learners + arbiter) and BrownianAgent.

An agent is a small set of arrays (the flat float32 tables, the maps'
resolutions and offsets, scratch buffers) plus the compiled kernels of
horde.learners and horde.arbiter.  The API door, ``act(observation)`` and
``learn(observation, action, next_observation, info)``, calls exactly the
kernels the fast loop of experiments.jobs.run calls, with the agent's own
generator, so both doors take the same decisions from the same draws.
Agents are named ``brownian``, a map ``N<k>`` (place cells), ``N<k>v<V>`` (place
x velocity cells), ``O<m>`` / ``O<m>v<V>`` (object-vector cells, horde.modalities.object_vector)
or a ``+``-joined set such as ``N3+N7v3+N23+O11`` (horde.modalities);
a whole agent's configuration is one :class:`AgentConfig`.
Everything a user wants to look at stays visible: ``table(map)`` is the map's
``Q[s, a, k]`` (A = ``num_actions`` actions: 4, WaterWorld's thrusts, unless the agent
is built for another env's actions), ``learner(name)`` a single learner's ``Q_k[s, a]`` (views,
never copies), and ``value_map`` / ``policy_map`` / ``q_field`` render them
on the grid.  The API door reads an env's observations through the agent's adapter
(horde.adapter: the env's own when built with it, ``make_agent(config, env)``; else
``horde.adapter.default_adapter()``), which translates them into the neutral observation
(horde.observation); the agent weighs each EoI by its kind's priority.
"""
from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from horde.rngbox import BoxedRng
from horde import arbiter, learners
from horde.adapter import default_adapter
from horde.arbiter import LEARNED, ORACLE, PRIORITIES, PRIORITY_RATE, Scale, priorities_code
from horde.learners import schedule_code, schedule_params
from horde.maps import Board, MapArrays, check_num_actions
from horde.modalities import MapSpec, maps_name, parse_maps, with_keep
from horde.modalities.velocity import VELOCITY_MAX, check_velocity_max
from horde.modalities.heading import refuse_headings
from horde.nres import MapSet
from horde.observation import BODY_VX, BODY_VY, Observation

BROWNIAN = "brownian"
ALPHA_MIN = 0.001
"""Default floor of the ``visits`` step-size schedule (chosen on the selection seed,
docs/long-runs.md)."""
ALPHA_POWER = 1.0
"""Default exponent of the ``visits`` step-size schedule (chosen on the selection seed)."""
ALPHA_DELAY = 10.0
"""Default n₀ of the ``visits`` step-size schedule (chosen on the selection seed)."""


class LearnOn(str, enum.Enum):
    """When a map's learners learn."""

    STEP = "step"
    """Every step with a body transition (neorl-method.md; the default)."""
    CELL_CHANGE = "cell_change"
    """Only on steps where the body's cell in that map changed (an event-driven horde)."""

    @classmethod
    def parse(cls, value) -> "LearnOn":
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"learn_on={value!r}: must be one of "
                             f"{', '.join(repr(e.value) for e in cls)}") from None


def agent_generator(seed) -> np.random.Generator:
    """The agent's generator for run seed s: ``Generator(PCG64(SeedSequence(s, spawn_key=(0,))))``.

    Independent of the game's generator ``Generator(PCG64(s))`` (docs/contracts.md).
    seed None gives fresh OS entropy.
    """
    if seed is None:
        return np.random.Generator(np.random.PCG64(np.random.SeedSequence()))
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative int or None, got {seed!r}")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed), spawn_key=(0,))))


def _real(name, value, lo, hi, lo_open=False):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"AgentConfig.{name}={value!r}: must be a number in "
                         f"{'(' if lo_open else '['}{lo}, {hi}]")
    v = float(value)
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi
    if not ok:
        raise ValueError(f"AgentConfig.{name}={value!r} out of range "
                         f"{'(' if lo_open else '['}{lo}, {hi}]")
    return v


@dataclass(frozen=True)
class AgentConfig:
    """One agent's whole configuration (defaults: docs/method.md)."""

    name: str = "N3+N7+N23"
    """``brownian``, a map ``N<k>`` (k >= 1), ``N<k>v<V>`` (place x velocity), ``O<m>`` / ``O<m>v<V>`` (object-vector cells, m odd >= 3), or a ``+``-joined set of distinct maps, e.g. ``N3+N7v3+N23+O11``."""
    alpha: float = 0.1
    """Learning rate α of every learner, in (0, 1]."""
    gamma: float = 0.9
    """Discount γ of every learner, in [0, 1]."""
    terminate: bool = True
    """Horde-style termination: a learner's episode ends on every step whose move ends in its cell."""
    scale: str = "area"
    """Weight of a map in Q_tot: ``area`` (its receptive field, the board's area over a cell's:
    N² for place maps, the paper), ``n`` (its square root: N) or ``one`` (1)."""
    epsilon: float = 0.0
    """Probability of a uniformly random thrust instead of the greedy one, in [0, 1]."""
    velocity_max: float = VELOCITY_MAX
    """Half-width (pixels/s) of the velocity grid of maps with a velocity suffix ``v<V>``, > 0."""
    learn_on: str = "step"
    """``step`` (every transition) or ``cell_change`` (a map learns only when its cell changed)."""
    object_vector_weight: float = 1.0
    """Factor on the scale of object-vector maps (``O<m>``) in Q_tot, >= 0 (1: scaled as place maps)."""
    priorities: str = "static"
    """The EoI weights (w_GOOD, w_BAD): ``static`` (the game's rewards at the start, fixed),
    ``oracle`` (the rewards the game pays now, told by the env) or ``learned`` (from 0, by
    least mean squares of each step's reward on its captures by kind; docs/moving-rewards.md)."""
    priority_rate: float = PRIORITY_RATE
    """LMS rate of ``learned`` priorities, in (0, 1] (unused otherwise)."""
    bad_scale: float = 1.0
    """Factor on the ``static`` priority of a BAD creep, in [0, 100]: the arbiter weighs it
    ``bad_scale`` × its reward (1: the reward itself, the method's rule). A lever on the
    repulsion of BAD creeps that pins long runs to the walls (docs/long-runs.md); ``static``
    priorities only."""
    object_vector_keep: int = 0
    """Learners an object-vector map ``O<m>`` keeps: those whose target lies within this many
    cells of the centre on both axes ((2k + 1)² of them). 0: the centre learner alone, the one
    the arbiter reads (every decision is the same whatever is kept); (m - 1) / 2 or more: all m²,
    for ``horde inspect`` of the others. Ignored by other maps."""
    alpha_schedule: str = "constant"
    """Step size of each update: ``constant`` (α, every update) or ``visits``
    (``max(alpha_min, α · (1 + (n − 1) / alpha_delay)^−alpha_power)``, n the number of updates
    of that (state, thrust) in that map so far, this one included; with alpha_delay = 1 it is
    ``max(alpha_min, α · n^−alpha_power)``; horde.learners.step_size)."""
    alpha_min: float = ALPHA_MIN
    """Floor of the ``visits`` schedule's step size, in [0, alpha] (unused by ``constant``)."""
    alpha_power: float = ALPHA_POWER
    """Exponent of the ``visits`` schedule, in (0, 1] (unused by ``constant``)."""
    alpha_delay: float = ALPHA_DELAY
    """n₀ of the ``visits`` schedule, >= 1: the updates of a pair over which its α stays near α
    before it decays (1: from the second update on; unused by ``constant``)."""

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise ValueError(f"AgentConfig.name={self.name!r}: must be a string such as "
                             "'brownian', 'N7' or 'N3+N7+N23'")
        if self.name.strip().lower() == BROWNIAN:
            object.__setattr__(self, "name", BROWNIAN)
        else:
            try:
                specs = parse_maps(self.name)
            except ValueError as exc:
                raise ValueError(f"AgentConfig.name={self.name!r}: {exc}; allowed: 'brownian', "
                                 "'N<k>' with k >= 1, 'N<k>v<V>', 'O<m>' with m odd >= 3, "
                                 "'O<m>v<V>', or '+'-joined distinct maps"
                                 ) from None
            object.__setattr__(self, "name", maps_name(specs))
        try:
            object.__setattr__(self, "velocity_max", check_velocity_max(self.velocity_max))
        except ValueError as exc:
            raise ValueError(f"AgentConfig.{exc}") from None
        object.__setattr__(self, "alpha", _real("alpha", self.alpha, 0.0, 1.0, lo_open=True))
        object.__setattr__(self, "gamma", _real("gamma", self.gamma, 0.0, 1.0))
        object.__setattr__(self, "epsilon", _real("epsilon", self.epsilon, 0.0, 1.0))
        object.__setattr__(self, "object_vector_weight",
                           _real("object_vector_weight", self.object_vector_weight, 0.0, 1e6))
        if not isinstance(self.terminate, (bool, np.bool_)):
            raise ValueError(f"AgentConfig.terminate={self.terminate!r}: must be True or False")
        object.__setattr__(self, "terminate", bool(self.terminate))
        try:
            sc = Scale.parse(self.scale)
        except ValueError as exc:
            raise ValueError(f"AgentConfig.{exc}") from None
        object.__setattr__(self, "scale", sc.value)
        try:
            object.__setattr__(self, "learn_on", LearnOn.parse(self.learn_on).value)
        except ValueError as exc:
            raise ValueError(f"AgentConfig.{exc}") from None
        try:
            object.__setattr__(self, "priorities", PRIORITIES[priorities_code(self.priorities)])
        except ValueError as exc:
            raise ValueError(f"AgentConfig.{exc}") from None
        object.__setattr__(self, "priority_rate",
                           _real("priority_rate", self.priority_rate, 0.0, 1.0, lo_open=True))
        object.__setattr__(self, "bad_scale", _real("bad_scale", self.bad_scale, 0.0, 100.0))
        if self.bad_scale != 1.0 and self.priorities != "static":
            raise ValueError(f"AgentConfig.bad_scale={self.bad_scale!r} with "
                             f"priorities={self.priorities!r}: the factor applies to static "
                             "priorities only (use priorities=static, or bad_scale=1)")
        keep = self.object_vector_keep
        if isinstance(keep, bool) or not isinstance(keep, (int, np.integer)) or keep < 0:
            raise ValueError(f"AgentConfig.object_vector_keep={keep!r}: must be an int >= 0 "
                             "(cells around the centre whose learners an object-vector map "
                             "keeps; 0: the centre learner alone)")
        object.__setattr__(self, "object_vector_keep", int(keep))
        try:
            schedule_code(self.alpha_schedule)
        except ValueError as exc:
            raise ValueError(f"AgentConfig.{exc}") from None
        object.__setattr__(self, "alpha_power",
                           _real("alpha_power", self.alpha_power, 0.0, 1.0, lo_open=True))
        object.__setattr__(self, "alpha_min", _real("alpha_min", self.alpha_min, 0.0, 1.0))
        object.__setattr__(self, "alpha_delay", _real("alpha_delay", self.alpha_delay, 1.0, 1e12))
        if self.alpha_schedule != "constant" and self.alpha_min > self.alpha:
            raise ValueError(f"AgentConfig.alpha_min={self.alpha_min!r} is above "
                             f"alpha={self.alpha!r}: the {self.alpha_schedule} schedule's floor "
                             "must be in [0, alpha]")

    @property
    def is_brownian(self) -> bool:
        return self.name == BROWNIAN

    @property
    def maps(self) -> tuple[MapSpec, ...]:
        """The maps (horde.modalities.MapSpec, each keeping ``object_vector_keep``'s learners);
        () for brownian."""
        return () if self.is_brownian else with_keep(parse_maps(self.name),
                                                    self.object_vector_keep)

    @property
    def resolutions(self) -> tuple[int, ...]:
        """The maps' resolutions; () for brownian."""
        return tuple(s.n for s in self.maps)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "AgentConfig":
        """The config of a dict written by to_dict (a missing field takes its default:
        files written before the field existed)."""
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"AgentConfig: unknown field(s) {sorted(unknown)}; fields are {sorted(known)}")
        return cls(**d)


def _check_rng(rng, seed):
    if rng is not None:
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        return rng
    return agent_generator(seed)


class BrownianAgent:
    """Control: a uniformly random thrust every step (docs/method.md, "Arbiter")."""

    name = BROWNIAN
    resolutions: tuple[int, ...] = ()

    def __init__(self, seed=None, *, rng: np.random.Generator | None = None):
        self.rng = _check_rng(rng, seed)
        self.steps = 0
        self.config = AgentConfig(name=BROWNIAN)

    def act(self, observation=None) -> int:
        return int(arbiter.random_action(self.rng))

    def learn(self, observation, action, next_observation, info=None, *, reward=None) -> bool:
        """Nothing to learn; counts body transitions like NeoRLAgent does."""
        if info is not None and not info.get("transition", True):
            return False
        self.steps += 1
        return True

    def __repr__(self):
        return f"BrownianAgent(steps={self.steps})"


def _board_extent(board) -> tuple[float, float]:
    """The player's square (ex, ey) of a board given as a pair, a GameParams or an env."""
    for attr in ("unwrapped", "params"):
        inner = getattr(board, attr, None)
        if inner is not None and inner is not board:
            return _board_extent(inner)
    ext = getattr(board, "extent", board)
    try:
        ex, ey = (float(v) for v in ext)
    except (TypeError, ValueError):
        raise ValueError(f"extent must be (W - 2r, H - 2r) as a pair of floats, a GameParams or "
                         f"an env, got {board!r}") from None
    return ex, ey


class NeoRLAgent:
    """A horde of Q-learners on NRES maps (any modalities), steered by superposition.

    maps: e.g. "N3+N7+N23", "N3+N7v3", (3, 7, 23) or MapSpecs; alpha, gamma, terminate,
    scale, epsilon, velocity_max, object_vector_weight, object_vector_keep: see AgentConfig
    (the keep applies to every map given, overriding a MapSpec's own); extent: (W − 2r, H − 2r), the
    square the player lives in (``GameParams.extent``; a GameParams or an env is taken
    too); seed: run seed (the agent draws from agent_generator(seed)) or pass rng;
    eoi_weights: the initial priorities (w_GOOD, w_BAD), the reward of each EoI kind
    (paper: +1, −1; default (0, 0) for ``priorities="learned"``); priorities,
    priority_rate: see AgentConfig (the current weights are ``w``: float64[2]);
    num_eois: EoIs per step (sizes the buffers; the API door adapts to the
    observation); radius: the creeps' radius r (pixels), read by object-vector maps
    (default: the GameParams' or env's given as extent, else ``horde.maps.DEFAULT_RADIUS``
    on the default extent; on any other plain extent an object-vector map asks for it);
    num_actions: A, the actions of every table ``Q[s, A, k]``, of the visit counts and of
    the arbiter's choice (default 4, WaterWorld's thrusts; an env's adapter gives its own
    through ``horde.navigation.make_navigator``). It is the env's, not the agent's config:
    checkpoints store it beside the extent. adapter: what translates the env's observations
    for :meth:`act` and :meth:`learn` (horde.adapter; default: the env's when ``extent`` is
    an env that offers one, else ``horde.adapter.default_adapter()``, made on first use).

    Arrays (the state the compiled kernels work on): ``q: float32[total]`` all
    tables; ``mi, mf`` the compiled map arrays (horde.maps); ``qoff: int64[M + 1]``;
    ``ns: int64[M]``; ``scales: float64[M]``.
    """

    def __init__(self, resolutions=(3, 7, 23), alpha=0.1, gamma=0.9, terminate=True,
                 scale="area", epsilon=0.0, extent=(226.0, 226.0), seed=None, *,
                 rng: np.random.Generator | None = None, eoi_weights=None,
                 tables: np.ndarray | None = None, velocity_max=VELOCITY_MAX, num_eois=8,
                 learn_on="step", radius=None, object_vector_weight=1.0,
                 priorities="static", priority_rate=PRIORITY_RATE, object_vector_keep=0,
                 bad_scale=1.0,
                 alpha_schedule="constant", alpha_min=ALPHA_MIN, alpha_power=ALPHA_POWER,
                 alpha_delay=ALPHA_DELAY, counts: np.ndarray | None = None,
                 num_actions: int = learners.NUM_THRUSTS, adapter=None):
        name = MapSet(resolutions, _board_extent(extent)).name
        self.config = AgentConfig(name=name, alpha=alpha, gamma=gamma,
                                  terminate=terminate, scale=scale, epsilon=epsilon,
                                  velocity_max=velocity_max, learn_on=learn_on,
                                  object_vector_weight=object_vector_weight,
                                  priorities=priorities, priority_rate=priority_rate,
                                  object_vector_keep=object_vector_keep, bad_scale=bad_scale,
                                  alpha_schedule=alpha_schedule, alpha_min=alpha_min,
                                  alpha_power=alpha_power, alpha_delay=alpha_delay)
        self.mapset = MapSet(self.config.maps, _board_extent(extent))
        self.specs = self.mapset.specs
        self.resolutions = self.mapset.resolutions
        self.extent = self.mapset.extent
        self.ns = self.mapset.ns
        if radius is None:
            params = _board_params(extent)
            radius = None if params is None else params.radius
        self.num_actions = check_num_actions(num_actions)
        """A: the actions of the tables ``Q[s, a, k]`` and of the arbiter's choice."""
        self.arrays = MapArrays(self.specs, Board(self.extent, self.config.velocity_max, radius),
                                num_eois, self.num_actions)
        self.mi, self.mf, self.qoff = self.arrays.mi, self.arrays.mf, self.arrays.qoff
        self.headed = any(sp.h > 1 for sp in self.specs)
        """Whether a map has a heading suffix (then only the neutral observation's door,
        ``horde.navigation``, can drive it: the WaterWorld vector has no heading)."""
        total = self.arrays.total_floats
        if tables is None:
            try:
                self.q = np.zeros(total, dtype=np.float32)
            except MemoryError:
                raise MemoryError(
                    f"{self.name}: its learner tables need {total * 4 / 2**30:.2f} GiB "
                    f"({total:,} float32: per map states x {self.num_actions} actions x "
                    "learners), more than "
                    "this machine can allocate; choose coarser maps") from None
        else:
            # Adopt the given buffer as is (checkpoint loading): never copy 1 GB.
            if (not isinstance(tables, np.ndarray) or tables.dtype != np.float32 or tables.ndim != 1
                    or not tables.flags.c_contiguous or tables.size != total):
                raise ValueError(f"tables must be a C-contiguous float32[{total}] "
                                 f"array for {self.mapset.name}")
            if not tables.flags.writeable:
                raise ValueError("tables must be writeable")
            self.q = tables
        self.scales = arbiter.map_scales(self.specs, self.config.scale, self.arrays.board)
        for m, sp in enumerate(self.specs):
            if sp.prefix == "O":  # the object-vector maps' weight against the place maps
                self.scales[m] *= self.config.object_vector_weight
        self.alpha32 = np.float32(self.config.alpha)
        self.schedule_code = schedule_code(self.config.alpha_schedule)
        self.schedule_params = schedule_params(self.config.alpha, self.config.alpha_min,
                                               self.config.alpha_power, self.config.alpha_delay)
        shape = learners.visit_counts(self.specs, self.num_actions).shape
        if counts is None:
            self.counts = np.zeros(shape, dtype=np.int64)
        else:
            if (not isinstance(counts, np.ndarray) or counts.dtype != np.int64
                    or counts.shape != shape or not counts.flags.c_contiguous):
                raise ValueError(f"counts must be a C-contiguous int64{list(shape)} array for "
                                 f"{self.mapset.name}")
            self.counts = counts if counts.flags.writeable else counts.copy()
        self.gamma32 = np.float32(self.config.gamma)
        if eoi_weights is None:
            eoi_weights = (0.0, 0.0) if self.config.priorities == "learned" else (1.0, -1.0)
        self.w = np.array([float(eoi_weights[0]), float(eoi_weights[1])], dtype=np.float64)
        if not np.isfinite(self.w).all():
            raise ValueError(f"eoi_weights must be two finite numbers (w_GOOD, w_BAD), got {eoi_weights!r}")
        self.priority_code = priorities_code(self.config.priorities)
        self.rng = _check_rng(rng, seed)
        self.steps = 0
        # Scratch buffers shared with the kernels: no allocation per step.
        self._y = np.zeros(self.arrays.max_learners, dtype=np.float32)
        self._qtot = np.zeros(self.num_actions, dtype=np.float64)
        self._boxed = BoxedRng()  # self.rng, boxed for the per-step kernel (horde.rngbox)
        self._st, self._kt, self._nst = self.arrays.stream_buffers()  # at decision time
        self._st_t, self._kt_t, self._nst_t = self.arrays.stream_buffers()  # after the step
        self.adapter = _board_adapter(extent) if adapter is None else adapter
        """Translates the env's observations (None: ``default_adapter()`` on first use)."""
        self._o = Observation(self.arrays.num_eois)  # the API door's neutral observation
        self._o.needs_eois_t = self.arrays.reads_eois
        self._resize_eois(self.arrays.num_eois)

    def _resize_eois(self, c: int) -> None:
        self._eois = np.zeros((c, 3), dtype=np.float64)  # the EoIs (x, y, w) the arbiter reads
        self._es, self._ek = self.arrays.eoi_buffers(c)
        if self._st.shape[1] < self.arrays.stream_buffers(c)[0].shape[1]:
            # maps with one stream per EoI: the kernels write C streams
            self._st, self._kt, self._nst = self.arrays.stream_buffers(c)
            self._st_t, self._kt_t, self._nst_t = self.arrays.stream_buffers(c)

    # -- config ---------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.mapset.name

    @property
    def alpha(self) -> float:
        return self.config.alpha

    @property
    def gamma(self) -> float:
        return self.config.gamma

    @property
    def terminate(self) -> bool:
        return self.config.terminate

    @property
    def epsilon(self) -> float:
        return self.config.epsilon

    @property
    def velocity_max(self) -> float:
        return self.config.velocity_max

    @property
    def radius(self) -> float:
        """The creeps' radius r of the board (pixels): object-vector maps span W - r = ex + r."""
        return self.arrays.board.radius

    @property
    def num_learners(self) -> int:
        return self.mapset.num_learners

    @property
    def eoi_weights(self) -> tuple[float, float]:
        """The current priorities (w_GOOD, w_BAD): the arbiter's weight of each EoI kind."""
        return float(self.w[0]), float(self.w[1])

    def __repr__(self):
        c = self.config
        vel = "" if all(sp.v == 1 for sp in self.specs) else f", velocity_max={c.velocity_max}"
        acts = "" if self.num_actions == learners.NUM_THRUSTS else f", num_actions={self.num_actions}"
        return (f"NeoRLAgent({self.name}, alpha={c.alpha}, gamma={c.gamma}, terminate={c.terminate}, "
                f"scale={c.scale!r}, epsilon={c.epsilon}{vel}{acts}, steps={self.steps})")

    # -- views ----------------------------------------------------------------
    def _map_pos(self, map_) -> int:
        return self.mapset.map_index(map_)

    def spec(self, map_) -> MapSpec:
        """The MapSpec of a map named "N7v3" (or by resolution)."""
        return self.specs[self._map_pos(map_)]

    def table(self, map_) -> np.ndarray:
        """float32[S, A, K] = Q[s, a, j] of a map named "N7" / "N7v3" or 7 (a view); column j
        is the learner aimed at target ``spec(map).learners[j]`` (j itself for place maps)."""
        m = self._map_pos(map_)
        return learners.map_table(self.q, self.qoff, m, self.specs[m])

    def visits(self, map_) -> np.ndarray:
        """int64[S, A]: how many updates each (state, action) of a map has had (a view).

        All learners of a map update on the same transitions, so one count per map and
        state-action; the ``visits`` step-size schedule keeps and reads it
        (horde.learners.visit). Under ``constant`` nothing is counted: it stays 0.
        """
        m = self._map_pos(map_)
        s_ = self.specs[m].num_states
        return self.counts[m, : s_ * self.num_actions].reshape(s_, self.num_actions)

    def learner(self, learner) -> np.ndarray:
        """float32[S, A] = Q_k[s, a] of one learner (``learner_<i>``, ``N7[r,c]`` or int; a view)."""
        m, k = self.mapset.locate(learner)
        return learners.learner_table(self.q, self.qoff, m, self.specs[m], k)

    def _state_grid(self, m: int) -> tuple[int, ...]:
        """Shape of map m's states as a grid: (N, N), or (V, V, N, N) with a velocity suffix."""
        sp = self.specs[m]
        rows, cols = sp.modality.base_grid(sp.n)
        return (rows, cols) if sp.v == 1 else (rows, cols, sp.v, sp.v)

    def _grid_order(self, a: np.ndarray, m: int) -> np.ndarray:
        shape = self._state_grid(m)
        a = a.reshape(shape)
        # s = base * V² + v: (row, col, vrow, vcol) -> (vrow, vcol, row, col), a V x V mosaic
        return a if len(shape) == 2 else a.transpose(2, 3, 0, 1)

    def value_map(self, learner) -> np.ndarray:
        """V_k(s) = max_a Q_k(s, a) on the state grid: float32[N, N] indexed [row, col] of the
        body's cell, or float32[V, V, N, N] [vrow, vcol, row, col] for a velocity map."""
        m, _ = self.mapset.locate(learner)
        return self._grid_order(self.learner(learner).max(axis=1), m)

    def policy_map(self, learner) -> np.ndarray:
        """argmax_a Q_k(s, a) on the state grid (int64, lowest action index on ties); shapes
        as value_map."""
        m, _ = self.mapset.locate(learner)
        return self._grid_order(self.learner(learner).argmax(axis=1).astype(np.int64), m)

    def q_tot(self, body, eois) -> np.ndarray:
        """float64[A]: Q_tot for the body (x, y[, vx, vy]) and EoIs (x, y, w) — the arbiter's kernels."""
        e = arbiter.as_eois(eois)
        b = np.zeros(4, dtype=np.float64)
        given = np.asarray(body, dtype=np.float64).ravel()
        if given.size not in (2, 4):
            raise ValueError(f"body must be (x, y) or (x, y, vx, vy), got {body!r}")
        b[:given.size] = given
        st, kt, nst = self.arrays.stream_buffers(e.shape[0])
        es, ek = self.arrays.eoi_buffers(e.shape[0])
        out = np.zeros(self.num_actions, dtype=np.float64)
        arbiter.observe_streams(self.mi, self.mf, b, e, st, kt, nst)
        arbiter.observe_eois(self.mi, self.mf, e, st, es, ek)
        arbiter.q_total(self.q, self.mi, es, ek, e, self.scales, out)
        return out

    def q_field(self, eois, resolution: int | None = None, maps=None,
                velocity=(0.0, 0.0)) -> np.ndarray:
        """float64[R, R, A]: Q_tot for the body at the centre of each cell of an R x R grid.

        eois: rows (x, y, w) (or (x, y), w = 1) — the EoIs' positions and weights.
        resolution: R, default the finest map's N; maps: maps to superpose, by name or
        resolution (default all; e.g. ``[7]`` for N7's scaled contribution alone);
        velocity: the body's (vx, vy) in pixels/s, read by maps with a velocity suffix.
        Indexed [row, col, action]; computed by the arbiter's compiled superposition.
        """
        e = arbiter.as_eois(eois)
        r = max(self.resolutions) if resolution is None else int(resolution)
        if r < 1:
            raise ValueError(f"resolution must be >= 1, got {resolution!r}")
        try:
            vx, vy = (float(v) for v in velocity)
        except (TypeError, ValueError):
            raise ValueError(f"velocity must be (vx, vy) in pixels/s, got {velocity!r}") from None
        pos = list(range(len(self.specs))) if maps is None else [
            self._map_pos(n.name if isinstance(n, MapSpec) else n) for n in maps]
        mi = np.ascontiguousarray(self.mi[pos])
        mf = np.ascontiguousarray(self.mf[pos])
        scales = np.ascontiguousarray(self.scales[pos])
        st, kt, nst = (b[pos] for b in self.arrays.stream_buffers(e.shape[0]))
        es, ek = (b[pos] for b in self.arrays.eoi_buffers(e.shape[0]))
        ex, ey = self.extent
        out = np.zeros((r, r, self.num_actions), dtype=np.float64)
        body = np.zeros(4, dtype=np.float64)
        body[2], body[3] = vx, vy
        for row in range(r):
            for col in range(r):
                body[0], body[1] = (col + 0.5) * ex / r, (row + 0.5) * ey / r
                arbiter.observe_streams(mi, mf, body, e, st, kt, nst)
                arbiter.observe_eois(mi, mf, e, st, es, ek)
                arbiter.q_total(self.q, mi, es, ek, e, scales, out[row, col])
        return out

    # -- the API door ---------------------------------------------------------
    def _check_body(self, x: float, y: float, what: str) -> None:
        ex, ey = self.extent
        if not (-1e-9 <= x <= ex + 1e-9 and -1e-9 <= y <= ey + 1e-9):
            raise ValueError(
                f"{what} puts the body at ({x:g}, {y:g}), outside this agent's board "
                f"[0, {ex:g}] x [0, {ey:g}]: the agent was built for another board size; "
                "build it with the env's extent, e.g. make_agent(config, env)")

    def _observe(self, observation) -> Observation:
        """The neutral observation of an env's observation (the adapter's translation), with
        the EoIs weighed by the priorities into ``_eois``."""
        if self.adapter is None:
            self.adapter = default_adapter()
        ad = self.adapter
        if self.headed and not ad.headings:
            refuse_headings(self.specs, f"{type(ad).__name__}'s body")
        o = self._o
        ad.observe(observation, o)
        if o.num_eois != self._eois.shape[0]:
            self._resize_eois(o.num_eois)
        self._check_body(float(o.body[0]), float(o.body[1]), "the observation")
        arbiter.weigh_eois(o.eois, self.w, self._eois)
        return o

    def eois_from_observation(self, observation) -> np.ndarray:
        """float64[C, 3]: the EoI rows (x, y, w) the arbiter reads for an env's observation
        (the adapter's EoIs, each weighed by its kind's priority)."""
        self._observe(observation)
        return self._eois.copy()

    def act(self, observation) -> int:
        """Greedy action (WaterWorld: thrust 0 up, 1 left, 2 right, 3 down) by superposition;
        the fast loop's kernel."""
        o = self._observe(observation)
        return int(arbiter.act_boxed(self.q, self.mi, self.mf, o.body, self._eois, self.scales,
                                     self.config.epsilon, self.rng_box, self._st,
                                     self._kt, self._nst, self._es, self._ek, self._qtot))

    @property
    def rng_box(self):
        """``rng`` boxed for compiled per-step calls (``horde.rngbox``; remade if
        ``rng`` is replaced): what :meth:`act` and the PettingZoo policy pass."""
        return self._boxed(self.rng)

    def begin(self, info=None) -> None:
        """After ``env.reset()``: an oracle reads the rewards the game pays from its info.

        ``info["kind_rewards"]`` = (reward of a GOOD creep, of a BAD one) now; the envs put
        it in the reset info when they move rewards. Nothing to do otherwise.
        """
        if self.priority_code == ORACLE and info is not None and "kind_rewards" in info:
            self._tell_rewards(info)

    def _tell_rewards(self, info) -> None:
        kr = info["kind_rewards"]
        self.w[0], self.w[1] = float(kr[0]), float(kr[1])

    def _learn_priorities(self, info, reward) -> None:
        """The priorities' update from one env step (before the learners': on every step)."""
        if self.priority_code == LEARNED:
            if reward is None or info is None or "captured_good" not in info:
                raise ValueError("priorities='learned' learns from the step's reward and captures: "
                                 "call learn(..., info, reward=reward) with the env's step info")
            arbiter.learn_priorities(self.w, float(reward), int(info["captured_good"]),
                                     int(info["captured_bad"]), self.config.priority_rate)
        elif self.priority_code == ORACLE:
            if info is None or "kind_rewards" not in info:
                raise ValueError("priorities='oracle' is told the rewards by the env: "
                                 "learn(..., info) needs info['kind_rewards'] (the env's step info)")
            self._tell_rewards(info)

    def learn(self, observation, action, next_observation, info=None, *, reward=None) -> bool:
        """Update every learner from the body transition observation -> next_observation.

        The adapter translates the step (horde.adapter, ``after``): on WaterWorld,
        ``info["transition"]`` False (dead board, status 2) means no transition: nothing is
        learnt; s' is ``info["player_before_reset"]`` (the post-move x, y, vx, vy, before any
        new board; needed when ``info["board_reset"]`` says next_observation shows a new
        board) or else next_observation's body. Maps whose streams read the EoIs after the
        step (object-vector cells) read them from ``info["eois_before_reset"]`` (an EoI that
        ended where it ended), always.

        Priorities: ``learned`` takes one LMS step on ``reward`` (the step's reward) and
        ``info["captured_good"]``, ``info["captured_bad"]``; ``oracle`` reads
        ``info["kind_rewards"]`` (what the game pays from the next step on).
        Returns whether a transition was learnt.
        """
        self._learn_priorities(info, reward)
        a = int(action)
        if not 0 <= a < self.num_actions:
            if self.num_actions == learners.NUM_THRUSTS:
                raise ValueError(f"action {action!r} is not a thrust 0..3 (the neoRL agent never "
                                 "uses NOOP)")
            raise ValueError(f"action {action!r} is not one of this agent's actions "
                             f"0..{self.num_actions - 1}")
        o = self._observe(observation)
        if not self.adapter.after(next_observation, reward, False, False, info, o):
            return False
        if any(sp.v > 1 for sp in self.specs) and not np.isfinite(
                o.body_t[[BODY_VX, BODY_VY]]).all():
            raise ValueError(f"{type(self.adapter).__name__} gave no velocity after the step, "
                             "which maps with a velocity suffix read: s' must hold (x, y, vx, vy)")
        # place maps do not read the EoIs after the step; the streams of maps that do, each
        # EoI where the step left it (where its stream ended, not where the env put it anew)
        eois_t = o.eois_t if self.arrays.reads_eois else self._eois
        self._check_body(float(o.body_t[0]), float(o.body_t[1]), "the next observation")
        self.learn_transition(o.body, self._eois, a, o.body_t, eois_t)
        return True

    def learn_transition(self, body, eois, action: int, body_t, eois_t) -> None:
        """Every learner learns from one transition given in the horde's own terms: the body
        (x, y, vx, vy) and the EoI rows (x, y, w) at decision time, the action taken, and the
        body and EoIs after it (the fast loop's kernels; the doors translate to this)."""
        # s: the streams at decision time (the same kernel act ran).
        arbiter.observe_streams(self.mi, self.mf, body, eois, self._st, self._kt, self._nst)
        learners.learn_from_body(self.q, self.mi, self.mf, body_t, eois_t, self._st, self._kt,
                                 action, self._st_t, self._kt_t, self._nst_t, self.alpha32,
                                 self.gamma32, self.config.terminate, self._y,
                                 self.config.learn_on == LearnOn.CELL_CHANGE, self.counts,
                                 self.schedule_code, self.schedule_params)
        self.steps += 1


def make_agent(config: AgentConfig, extent=(226.0, 226.0), seed=None, *, eoi_weights=None,
               num_eois=None, radius=None, adapter=None):
    """The agent a config names, drawing from agent_generator(seed).

    extent: the board — (W − 2r, H − 2r), a GameParams or an env (then the EoIs' kinds'
    rewards give the EoI weights, their number the buffers and their radius the
    object-vector grids, unless given; an env that offers ``horde_adapter()`` gives the
    agent its adapter); radius, adapter: see NeoRLAgent.
    """
    if isinstance(config, str):
        config = AgentConfig(name=config)
    if not isinstance(config, AgentConfig):
        raise ValueError(f"config must be an AgentConfig, got {type(config).__name__}")
    params = _board_params(extent)
    if eoi_weights is None:
        eoi_weights = initial_priorities(config, params)
    if num_eois is None:
        num_eois = params.num_creeps if params is not None else 8
    if config.is_brownian:
        return BrownianAgent(seed=seed)
    return NeoRLAgent(config.maps, alpha=config.alpha, gamma=config.gamma,
                      terminate=config.terminate, scale=config.scale, epsilon=config.epsilon,
                      extent=extent if params is not None else _board_extent(extent), seed=seed,
                      eoi_weights=eoi_weights,
                      velocity_max=config.velocity_max, num_eois=num_eois,
                      learn_on=config.learn_on, object_vector_weight=config.object_vector_weight,
                      priorities=config.priorities, priority_rate=config.priority_rate,
                      object_vector_keep=config.object_vector_keep, radius=radius,
                      bad_scale=config.bad_scale, adapter=adapter,
                      **schedule_kwargs(config))


def schedule_kwargs(config: AgentConfig) -> dict:
    """The step-size schedule's keyword arguments of NeoRLAgent, from a config."""
    return {"alpha_schedule": config.alpha_schedule, "alpha_min": config.alpha_min,
            "alpha_power": config.alpha_power, "alpha_delay": config.alpha_delay}


def initial_priorities(config: AgentConfig, params=None) -> tuple[float, float]:
    """The priorities (w_GOOD, w_BAD) an agent starts with on a game (a GameParams or None).

    static: the rewards at the start; oracle: the rewards the game pays on its first step
    (swapped if ``swap_rewards_at`` is 0); learned: (0, 0).
    """
    if config.priorities == "learned":
        return 0.0, 0.0
    rg, rb = (float(params.reward_good), float(params.reward_bad)) if params is not None else (1.0, -1.0)
    if config.bad_scale != 1.0:  # static only (AgentConfig refuses it with other priorities)
        rb = rb * config.bad_scale
    swapped0 = config.priorities == "oracle" and params is not None and \
        getattr(params, "swapped", lambda steps: False)(0)
    return (rb, rg) if swapped0 else (rg, rb)


def _board_params(board):
    """The GameParams-like object behind a board argument (an env or GameParams), else None."""
    for attr in ("unwrapped", "params"):
        inner = getattr(board, attr, None)
        if inner is not None and inner is not board:
            return _board_params(inner)
    return board if hasattr(board, "extent") and hasattr(board, "num_creeps") else None


def _board_adapter(board):
    """The adapter an env offers (``horde_adapter()``, on the env or its unwrapped self), else None."""
    for b in (board, getattr(board, "unwrapped", None)):
        hook = getattr(b, "horde_adapter", None)
        if callable(hook):
            return hook()
    return None
