"""Agents: NeoRLAgent (maps + OVF learners + arbiter) and BrownianAgent.

An agent is a small set of arrays (the flat float32 tables, the maps'
resolutions and offsets, scratch buffers) plus the compiled kernels of
horde.learners and horde.arbiter.  The API door, ``act(observation)`` and
``learn(observation, action, next_observation, info)``, calls exactly the
kernels the fast loop of experiments.run calls, with the agent's own
generator, so both doors take the same decisions from the same draws.
Agents are named ``brownian``, ``N<k>`` or a ``+``-joined set such as
``N3+N7+N23``; a whole agent's configuration is one :class:`AgentConfig`.
Everything a user wants to look at stays visible: ``table(map)`` is the map's
``Q[s, a, k]``, ``learner(name)`` a single learner's ``Q_k[s, a]`` (views,
never copies), and ``value_map`` / ``policy_map`` / ``q_field`` render them
on the grid.  Observation layout (docs/contracts.md): float64
``[x, y, vx, vy, c0x, c0y, c0kind, c1x, ...]``, length 4 + 3C.
"""
from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from horde import arbiter, learners
from horde.arbiter import Scale
from horde.nres import MapSet, cells_of, parse_map_name, parse_resolutions

BROWNIAN = "brownian"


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
    """One agent's whole configuration (defaults: neorl-method.md)."""

    name: str = "N3+N7+N23"
    """``brownian``, ``N<k>`` (k >= 1), or a ``+``-joined set of distinct maps, e.g. ``N3+N7+N23``."""
    alpha: float = 0.1
    """Learning rate α of every learner, in (0, 1]."""
    gamma: float = 0.9
    """Discount γ of every learner, in [0, 1]."""
    terminate: bool = True
    """Horde-style termination: a learner's episode ends when the agent enters its cell."""
    scale: str = "area"
    """Weight of a map in Q_tot: ``area`` (N², the paper), ``n`` (N) or ``one`` (1)."""
    epsilon: float = 0.0
    """Probability of a uniformly random thrust instead of the greedy one, in [0, 1]."""
    learn_on: str = "step"
    """``step`` (every transition) or ``cell_change`` (a map learns only when its cell changed)."""

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise ValueError(f"AgentConfig.name={self.name!r}: must be a string such as "
                             "'brownian', 'N7' or 'N3+N7+N23'")
        if self.name.strip().lower() == BROWNIAN:
            object.__setattr__(self, "name", BROWNIAN)
        else:
            try:
                res = parse_resolutions(self.name)
            except ValueError as exc:
                raise ValueError(f"AgentConfig.name={self.name!r}: {exc}; allowed: 'brownian', "
                                 "'N<k>' with k >= 1, or '+'-joined distinct maps") from None
            object.__setattr__(self, "name", "+".join(f"N{n}" for n in res))
        object.__setattr__(self, "alpha", _real("alpha", self.alpha, 0.0, 1.0, lo_open=True))
        object.__setattr__(self, "gamma", _real("gamma", self.gamma, 0.0, 1.0))
        object.__setattr__(self, "epsilon", _real("epsilon", self.epsilon, 0.0, 1.0))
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

    @property
    def is_brownian(self) -> bool:
        return self.name == BROWNIAN

    @property
    def resolutions(self) -> tuple[int, ...]:
        """The maps' resolutions; () for brownian."""
        return () if self.is_brownian else parse_resolutions(self.name)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "AgentConfig":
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
    """Control: a uniformly random thrust every step (neorl-method.md, "Arbiter")."""

    name = BROWNIAN
    resolutions: tuple[int, ...] = ()

    def __init__(self, seed=None, *, rng: np.random.Generator | None = None):
        self.rng = _check_rng(rng, seed)
        self.steps = 0
        self.config = AgentConfig(name=BROWNIAN)

    def act(self, observation=None) -> int:
        return int(arbiter.random_action(self.rng))

    def learn(self, observation, action, next_observation, info=None) -> bool:
        """Nothing to learn; counts body transitions like NeoRLAgent does."""
        if info is not None and not info.get("transition", True):
            return False
        self.steps += 1
        return True

    def __repr__(self):
        return f"BrownianAgent(steps={self.steps})"


class NeoRLAgent:
    """A horde of place-cell Q-learners on NRES maps, steered by superposition.

    resolutions: maps, e.g. (3, 7, 23) or "N3+N7+N23"; alpha, gamma, terminate,
    scale, epsilon: see AgentConfig; extent: (W − 2r, H − 2r), the square the
    player lives in (GameParams.extent); seed: run seed (the agent draws from
    agent_generator(seed)) or pass rng; eoi_weights: (w_GOOD, w_BAD), the
    reward of each creep kind (paper: +1, −1).

    Arrays (the state the compiled kernels work on): ``q: float32[total]``
    all tables; ``qoff: int64[M + 1]``; ``ns: int64[M]``; ``scales: float64[M]``.
    """

    def __init__(self, resolutions=(3, 7, 23), alpha=0.1, gamma=0.9, terminate=True,
                 scale="area", epsilon=0.0, extent=(226.0, 226.0), seed=None, *,
                 rng: np.random.Generator | None = None, eoi_weights=(1.0, -1.0),
                 tables: np.ndarray | None = None, learn_on="step"):
        self.mapset = MapSet(resolutions, extent)
        self.config = AgentConfig(name=self.mapset.name, alpha=alpha, gamma=gamma,
                                  terminate=terminate, scale=scale, epsilon=epsilon,
                                  learn_on=learn_on)
        self.resolutions = self.mapset.resolutions
        self.extent = self.mapset.extent
        self.ns = self.mapset.ns
        self.qoff = learners.table_offsets(self.resolutions)
        if tables is None:
            self.q = learners.allocate_tables(self.resolutions)
        else:
            # Adopt the given buffer as is (checkpoint loading): never copy 1 GB.
            if (not isinstance(tables, np.ndarray) or tables.dtype != np.float32 or tables.ndim != 1
                    or not tables.flags.c_contiguous or tables.size != int(self.qoff[-1])):
                raise ValueError(f"tables must be a C-contiguous float32[{int(self.qoff[-1])}] "
                                 f"array for {self.mapset.name}")
            if not tables.flags.writeable:
                raise ValueError("tables must be writeable")
            self.q = tables
        self.scales = arbiter.map_scales(self.resolutions, self.config.scale)
        self.alpha32 = np.float32(self.config.alpha)
        self.gamma32 = np.float32(self.config.gamma)
        self.eoi_weights = (float(eoi_weights[0]), float(eoi_weights[1]))
        self._eois = np.zeros((0, 3), dtype=np.float64)  # the API door's EoI buffer
        self.rng = _check_rng(rng, seed)
        self.steps = 0
        m = len(self.resolutions)
        # Scratch buffers shared with the kernels: no allocation per step.
        self._s = np.zeros(m, dtype=np.int64)
        self._s_t = np.zeros(m, dtype=np.int64)
        self._y = np.zeros(int(self.ns.max() ** 2), dtype=np.float32)
        self._qtot = np.zeros(learners.NUM_THRUSTS, dtype=np.float64)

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
    def num_learners(self) -> int:
        return self.mapset.num_learners

    def __repr__(self):
        c = self.config
        return (f"NeoRLAgent({self.name}, alpha={c.alpha}, gamma={c.gamma}, terminate={c.terminate}, "
                f"scale={c.scale!r}, epsilon={c.epsilon}, steps={self.steps})")

    # -- views ----------------------------------------------------------------
    def _map_pos(self, map_) -> int:
        if isinstance(map_, str):
            return self.mapset.map_index(parse_map_name(map_))
        return self.mapset.map_index(map_)

    def table(self, map_) -> np.ndarray:
        """float32[N², 4, N²] = Q[s, a, k] of a map named "N7" or 7 (a view)."""
        m = self._map_pos(map_)
        return learners.map_table(self.q, self.qoff, m, self.resolutions[m])

    def learner(self, learner) -> np.ndarray:
        """float32[N², 4] = Q_k[s, a] of one learner (``learner_<i>``, ``N7[r,c]`` or int; a view)."""
        m, k = self.mapset.locate(learner)
        return learners.learner_table(self.q, self.qoff, m, self.resolutions[m], k)

    def value_map(self, learner) -> np.ndarray:
        """float32[N, N]: V_k(s) = max_a Q_k(s, a), indexed [row, col] of the agent's cell."""
        m, _ = self.mapset.locate(learner)
        n = self.resolutions[m]
        return self.learner(learner).max(axis=1).reshape(n, n)

    def policy_map(self, learner) -> np.ndarray:
        """int64[N, N]: argmax_a Q_k(s, a) per cell [row, col] (lowest thrust index on ties)."""
        m, _ = self.mapset.locate(learner)
        n = self.resolutions[m]
        return self.learner(learner).argmax(axis=1).astype(np.int64).reshape(n, n)

    def q_field(self, eois, resolution: int | None = None, maps=None) -> np.ndarray:
        """float64[R, R, 4]: Q_tot for the agent at the centre of each cell of an R x R grid.

        eois: rows (x, y, w) (or (x, y), w = 1) — the EoIs' positions and weights.
        resolution: R, default the finest map's N; maps: resolutions to superpose
        (default all; e.g. ``[7]`` for N7's scaled contribution alone). Indexed
        [row, col, thrust]; computed by the arbiter's compiled superposition.
        """
        e = arbiter.as_eois(eois)
        r = max(self.resolutions) if resolution is None else int(resolution)
        if r < 1:
            raise ValueError(f"resolution must be >= 1, got {resolution!r}")
        pos = [self._map_pos(n) for n in (self.resolutions if maps is None else maps)]
        ns, scales = self.ns[pos], self.scales[pos]
        qoff = np.ascontiguousarray(self.qoff[pos])  # q_total reads each map's start only
        ex, ey = self.extent
        out = np.zeros((r, r, learners.NUM_THRUSTS), dtype=np.float64)
        s = np.zeros(len(pos), dtype=np.int64)
        for row in range(r):
            for col in range(r):
                x, y = (col + 0.5) * ex / r, (row + 0.5) * ey / r
                cells_of(x, y, ns, ex, ey, s)
                arbiter.q_total(self.q, qoff, ns, ex, ey, s, e, scales, out[row, col])
        return out

    # -- the API door ---------------------------------------------------------
    def _observed_eois(self, observation) -> tuple[np.ndarray, np.ndarray]:
        """(the observation as float64, the agent's EoI buffer filled from it)."""
        obs = np.asarray(observation, dtype=np.float64)
        if obs.ndim != 1 or obs.size < 4 or (obs.size - 4) % 3:
            raise ValueError(f"observation must be float[4 + 3C] (x, y, vx, vy, creeps...), "
                             f"got shape {obs.shape}")
        c = (obs.size - 4) // 3
        if self._eois.shape[0] != c:
            self._eois = np.zeros((c, 3), dtype=np.float64)
        arbiter.eois_from_observation(obs, self.eoi_weights[0], self.eoi_weights[1], self._eois)
        return obs, self._eois

    def eois_from_observation(self, observation) -> np.ndarray:
        """float64[C, 3] rows (x, y, w) from the observation's creep block (x, y, kind)."""
        return self._observed_eois(observation)[1].copy()

    def act(self, observation) -> int:
        """Greedy thrust (0 up, 1 left, 2 right, 3 down) by superposition; the fast loop's kernel."""
        obs, eois = self._observed_eois(observation)
        return int(arbiter.act(self.q, self.qoff, self.ns, self.extent[0], self.extent[1],
                               float(obs[0]), float(obs[1]), eois, self.scales,
                               self.config.epsilon, self.rng, self._s, self._qtot))

    def learn(self, observation, action, next_observation, info=None) -> bool:
        """Update every learner from the body transition observation -> next_observation.

        info (the env's step info) decides what the transition is:
        ``info["transition"]`` False (dead board, status 2) means no transition:
        nothing is learnt; ``info["board_reset"]`` True means next_observation
        already shows the new board, so s' is ``info["player_before_reset"]``
        (the post-move position), never the centre the reset put the player at.
        Returns whether a transition was learnt.
        """
        if info is not None and not info.get("transition", True):
            return False
        a = int(action)
        if not 0 <= a < learners.NUM_THRUSTS:
            raise ValueError(f"action {action!r} is not a thrust 0..3 (the neoRL agent never uses NOOP)")
        obs = np.asarray(observation, dtype=np.float64)
        if info is not None and info.get("board_reset", False):
            if "player_before_reset" not in info:
                raise ValueError("info['board_reset'] is set but info['player_before_reset'] is "
                                 "missing: the post-move position is needed as s'")
            x_t, y_t = (float(v) for v in np.asarray(info["player_before_reset"])[:2])
        else:
            nxt = np.asarray(next_observation, dtype=np.float64)
            x_t, y_t = float(nxt[0]), float(nxt[1])
        ex, ey = self.extent
        cells_of(float(obs[0]), float(obs[1]), self.ns, ex, ey, self._s)
        learners.learn_from_positions(self.q, self.qoff, self.ns, ex, ey, self._s, a, x_t, y_t,
                                      self._s_t, self.alpha32, self.gamma32, self.config.terminate,
                                      self._y, self.config.learn_on == LearnOn.CELL_CHANGE)
        self.steps += 1
        return True


def make_agent(config: AgentConfig, extent=(226.0, 226.0), seed=None, *, eoi_weights=(1.0, -1.0)):
    """The agent a config names, drawing from agent_generator(seed)."""
    if isinstance(config, str):
        config = AgentConfig(name=config)
    if not isinstance(config, AgentConfig):
        raise ValueError(f"config must be an AgentConfig, got {type(config).__name__}")
    if config.is_brownian:
        return BrownianAgent(seed=seed)
    return NeoRLAgent(config.resolutions, alpha=config.alpha, gamma=config.gamma,
                      terminate=config.terminate, scale=config.scale, epsilon=config.epsilon,
                      extent=extent, seed=seed, eoi_weights=eoi_weights, learn_on=config.learn_on)
