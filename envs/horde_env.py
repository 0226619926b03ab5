"""The horde as a PettingZoo ParallelEnv: one arbiter moves the body, every learner is an agent.

A neoRL agent is a multi-agent system (Leikanger 2021): one learner per cell of every
NRES map, each with its own reward signal (the place-cell cumulant ``c_k = [s' == k]``,
docs/method.md), and an arbiter whose thrust moves the one body in WaterWorld. This
module exposes exactly that to PettingZoo-speaking code. One idea: the env is a thin
door onto the compiled kernels — each ``step`` plays one compiled game step
(``envs.waterworld.core.env_step``, the Gymnasium env's kernel) and looks the body up
in every map (``horde.nres.cells_of``, the learners' own lookup); the dicts of
~600 entries around it are built by copying prepared dicts and touching only what
changed, so the API costs microseconds, not a loop over learners. No rule is written
here. The learners' Q-tables are not the env's business: a policy (for instance
``experiments.jobs.pettingzoo_policy.HordePolicy``) holds them.
"""
from __future__ import annotations

import operator
from collections.abc import Mapping
from itertools import repeat

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from numba import njit

from horde._jit import source_salt
from horde.maps import KERNEL_MODULES, Board, MapArrays, observe_streams
from horde.modalities import as_specs, maps_name, with_keep
from horde.nres import MapSet, PlaceCellMap, parse_map_name, validate_resolutions
from horde.modalities.heading import refuse_headings
from horde.modalities.velocity import VELOCITY_MAX

from .waterworld.core import DEAD_BOARD, PLAY_ON, deal_board, env_decide_boxed, write_observation
from .waterworld.env import Ending, WaterWorldEnv, check_render_mode, game_params_from, sync_rewards
from .waterworld.params import GameParams
from .waterworld.render import BoardView, draw_board
from horde.rngbox import BoxedRng

ARBITER = "arbiter_0"
"""The agent whose action moves the body."""
LEARNER_ACTIONS = 4
"""A learner's action space: the four thrusts (0 up, 1 left, 2 right, 3 down), never applied."""
NO_ACTION = -1
"""Recorded in ``learner_actions`` for a learner that sent no action (or None)."""
_INT_TYPES = frozenset((int, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16,
                        np.uint32, np.uint64, np.intp))
"""Action types the one-pass read takes as they are (exact types: bool is not among them)."""


class LearnerInfo(dict):
    """A learner's info: a read-only dict, shared by the learners of one map.

    Keys: ``next_cell`` (int, the body's post-move cell in the learner's map, read
    before any board reset: the s' of the transition; equal to the observation unless
    the board was reset), ``transition`` (bool, the body moved: False only on a board
    dealt without GOOD creeps, when no learner is paid), ``board_reset`` (bool).
    Being immutable, one object can serve a whole map and several steps safely; use
    ``dict(info)`` for a mutable copy.
    """

    __slots__ = ()

    def _read_only(self, *args, **kwargs):
        raise TypeError("learner infos are read-only (one dict is shared by the learners of a "
                        "map); use dict(info) for a mutable copy")

    __setitem__ = __delitem__ = __ior__ = _read_only
    clear = pop = popitem = setdefault = update = _read_only

    def __reduce__(self):
        return (LearnerInfo, (dict(self),))

    def __copy__(self):
        return self  # immutable

    def __deepcopy__(self, memo):
        return self


def _thrust(name, a, n, allowed, or_none=False) -> int:
    """Agent ``name``'s action ``a`` as an int in [0, n), or a ValueError saying what is allowed.

    The one rule for every agent's action: an integer (``operator.index``: Python and
    numpy integers, 0-d integer arrays), never a bool; a float or a string is refused.
    """
    try:
        if isinstance(a, (bool, np.bool_)):
            raise TypeError
        i = operator.index(a)
    except TypeError:
        raise ValueError(f"action of {name} must be an integer in [0, {n - 1}]"
                         f"{' or None' if or_none else ''}, got {a!r}") from None
    if not 0 <= i < n:
        raise ValueError(f"action {a!r} of {name} is out of range: {allowed}")
    return i


def _check_maps(maps, resolutions, params: GameParams):
    """The env's MapSpecs from ``maps=`` (any modality) or ``resolutions=`` (place maps)."""
    if maps is not None:
        specs = as_specs(maps)  # ValueError: bad name, empty, listed twice
    else:
        if isinstance(resolutions, str):
            specs = as_specs(resolutions)  # "N3+N7+N23"
        else:
            if isinstance(resolutions, (int, np.integer)) and not isinstance(resolutions, bool):
                resolutions = (resolutions,)
            specs = as_specs(validate_resolutions(resolutions))
    top = int(min(params.extent))
    too_fine = [sp for sp in specs if sp.n > top]
    if too_fine:
        raise ValueError(f"maps {maps_name(specs)}: {too_fine[0].name} is finer than one pixel "
                         f"per cell (the player's square is {params.extent}); use N <= {top}")
    return specs


def _build_observe_step(salt):
    @njit(cache=True)
    def observe_step(mi, mf, info, body_t, seen, st_t, kt_t, nst_t, player, eois, st, kt, nst):
        """After env_step: body_t = the post-move (x, y, vx, vy) from env_step's info; the
        maps' streams of s' (body_t, the EoIs as seen) and of the body as observed now."""
        salt  # cache key (horde._jit): recompile when a modality's kernels change
        for j in range(4):
            body_t[j] = info[j]
        observe_streams(mi, mf, body_t, seen, st_t, kt_t, nst_t)
        observe_streams(mi, mf, player, eois, st, kt, nst)

    return observe_step


_observe_step = _build_observe_step(source_salt(*KERNEL_MODULES))


class WaterWorldHordeEnv(ParallelEnv):
    """WaterWorld played by a horde: ``arbiter_0`` plus one agent per learner of every map.

    ``horde/waterworld_horde-v0`` (PettingZoo registry, on ``import envs``). The maps:
    ``maps="N3+N7v3+N23"`` (any modality, docs/method.md) or ``resolutions=(3, 7, 23)``
    (place maps, the default); maps with a velocity suffix read the body's velocity on a
    grid of half-width ``velocity_max`` (pixels/s, the agent's parameter).

    ==============  ==================================================================
    Agents          ``arbiter_0``, then ``learner_0 .. learner_{L-1}`` numbered as
                    ``horde.nres.MapSet`` numbers them: maps in the order given, cells
                    row-major (588 agents for the default maps (3, 7, 23)). An
                    object-vector map ``O<m>`` brings the learners it keeps
                    (``object_vector_keep``: by default its centre learner alone,
                    ``O11[5,5]``, the one the arbiter reads; (m - 1) / 2: all m²). Lookup:
                    ``learner_label("learner_12") == "N7[0,3]"``,
                    ``agent_name("N7[0,3]") == "learner_12"``,
                    ``learner_location("learner_12") == (7, 0, 3)``,
                    ``learner_target("learner_12") == ("N7", 3)``.
    Observation     arbiter: the Gymnasium env's ``Box(float64, (4 + 3C,))``
                    ``[x, y, vx, vy, c0_x, c0_y, c0_kind, ...]`` (a fresh array each step).
                    learner of map N: ``Discrete(N²)``, the body's cell ``row * N + col``
                    in that map, as a 0-d read-only ``int64`` array (shared by the
                    learners of a map); of map ``N<n>v<V>``: ``Discrete(N²V²)``, the
                    state ``cell * V² + velocity cell`` (horde.modalities.velocity). Pixel
                    positions map to cells by ``cell_of(x, y, map)``: the body's and
                    the creeps' observed x, y alike, no radius subtracted.
                    learner of an object-vector map ``O<m>`` (``O<m>v<V>``):
                    ``MultiDiscrete([m² (V²)] * C)``, its C streams' states, one per
                    creep: the cell of the creep's displacement from the body
                    (horde.modalities.object_vector), after the step as ``eois_before_reset``
                    gives it (a caught creep where it was caught) in ``next_cell``.
    Actions         arbiter: ``Discrete(4)`` thrust 0 up, 1 left, 2 right, 3 down
                    (``Discrete(5)`` with ``noop=True``), required every step.
                    learner: ``Discrete(4)``, the thrust the learner itself would choose.
                    Recorded (``infos["arbiter_0"]["learner_actions"]``, -1 if absent),
                    never applied: learners are off-policy observers of the body's
                    transitions, whoever chose the action. Optional (None = none);
                    out of range is an error. One rule for every action: an integer
                    (Python or numpy, or any ``__index__``), never a bool, a float or a
                    string; learners may send None.
    Rewards         arbiter: the game's reward (+1 GOOD, -1 BAD, +5 win by default).
                    learner k: 1.0 on every step whose post-move body (before any
                    board reset) is in its cell k, else 0.0 — one learner per map is
                    paid per step (a map with several streams pays each learner the
                    number of its streams in its target). On a dead-board step (a board dealt without GOOD creeps:
                    the body does not move, ``transition`` False) no learner is paid.
    Termination     never with ``ending="continuing"`` (the paper: boards are dealt anew
                    inside, reported by ``board_reset``); ``ending="episodic"``: every
                    agent terminates when no GOOD creep is left (PLE's game over).
    Truncation      every agent at ``max_cycles`` steps (default 150,000, the paper's
                    run length; None: never).
    Info            arbiter: ``captured_good``, ``captured_bad``, ``board_reset``,
                    ``transition``, ``player_before_reset``, ``eois_before_reset``,
                    ``kind_rewards`` (as the Gymnasium env), and
                    ``learner_actions`` (``int64[L]``). learner: a read-only
                    :class:`LearnerInfo` (``next_cell``: the learner's s', its
                    observation of the post-move body; ``transition``, ``board_reset``).
                    Reset: one key per agent (arbiter ``{}``; ``{"kind_rewards": ...}``
                    when ``swap_rewards_at`` is set: moving rewards, counted in cycles).
    Render modes    ``rgb_array`` (uint8[H, W, 3]), ``human`` (matplotlib window); the
                    board, the grid of any map (``render_grid=N``) and an optional
                    arrow (``render_arrow=(dx, dy)``, e.g. a policy's Q_tot direction).
    ==============  ==================================================================

    Randomness: only the game draws, from ``Generator(PCG64(seed))`` made by
    ``reset(seed=seed)`` (Gymnasium's ``np_random``), so for a seed the game is the
    Gymnasium env's and the fast loop's (docs/contracts.md).

    Version history: v0 — first release; ``maps=`` and ``velocity_max=`` added (place
    maps' agents, observations and rewards unchanged); ``object_vector_keep=`` added (an
    object-vector map's agents are its kept learners: by default one).
    """

    metadata = {"name": "waterworld_horde_v0", "render_modes": ["rgb_array", "human"],
                "render_fps": 50, "is_parallelizable": True}

    def __init__(self, resolutions=(3, 7, 23), max_cycles: int | None = 150_000,
                 render_mode: str | None = None, ending: str | Ending = Ending.CONTINUING,
                 render_grid: int | str | None = None, width: int = 250, height: int = 250,
                 num_creeps: int = 8, fps: float = 50, reward_good: float = 1.0,
                 reward_bad: float = -1.0, reward_win: float = 5.0, noop: bool = False,
                 params: GameParams | None = None, frame_skip: int = 1, *,
                 maps: str | None = None, velocity_max: float = VELOCITY_MAX,
                 swap_rewards_at: int | None = None, object_vector_keep: int = 0) -> None:
        self.params = params = game_params_from(
            params, width=width, height=height, num_creeps=num_creeps, fps=fps,
            reward_good=reward_good, reward_bad=reward_bad, reward_win=reward_win, noop=noop,
            frame_skip=frame_skip, swap_rewards_at=swap_rewards_at)
        self.ending = Ending.parse(ending)
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.max_cycles = self._check_max_cycles(max_cycles)
        if isinstance(object_vector_keep, bool) or not isinstance(
                object_vector_keep, (int, np.integer)) or object_vector_keep < 0:
            raise ValueError(f"object_vector_keep={object_vector_keep!r}: must be an int >= 0 "
                             "(cells around the centre whose learners an object-vector map "
                             "keeps; 0: the centre learner alone)")
        self.object_vector_keep = int(object_vector_keep)
        self.specs = with_keep(_check_maps(maps, resolutions, params), self.object_vector_keep)
        refuse_headings(self.specs, "WaterWorld's player")
        self.maps = maps_name(self.specs)
        self.resolutions = tuple(sp.n for sp in self.specs)
        self.mapset = MapSet(self.specs, params.extent)
        self._arrays = MapArrays(self.specs, Board(params.extent, velocity_max, params.radius),
                                 params.num_creeps)
        self.velocity_max = self._arrays.board.velocity_max
        self.render_grid = render_grid
        self._grid()  # a bad grid is a construction error, not a late render error
        self.render_arrow = None
        self.metadata = dict(self.metadata, render_fps=params.fps)

        # Fixed arrays for the compiled step.
        self._kp = params.kernel_params()
        self._kind_rewards = sync_rewards(params, self._kp, 0)
        self._continuing = self.ending is Ending.CONTINUING
        self._player = np.zeros(4, dtype=np.float64)
        self._creeps = np.zeros((params.num_creeps, 7), dtype=np.float64)
        self._obs = np.zeros(params.obs_size, dtype=np.float64)
        self._info = np.zeros(6, dtype=np.float64)
        self._seen = np.zeros((params.num_creeps, 3), dtype=np.float64)  # EoIs after: x, y, caught
        self._body_t = np.zeros(4, dtype=np.float64)
        # The EoIs as the maps read them: rows (x, y, kind) of the observation (a view).
        self._eois = self._obs[4:].reshape(params.num_creeps, 3)
        self._st, self._kt, self._nst = self._arrays.stream_buffers()
        self._st_t, self._kt_t, self._nst_t = self._arrays.stream_buffers()

        # Names, built once.
        self.learner_names = self.mapset.learner_names()
        self.possible_agents = [ARBITER] + self.learner_names
        self.agents = []
        self._agent_set = frozenset(self.possible_agents)
        self._num_learners = len(self.learner_names)
        self._offsets = [int(o) for o in self.mapset.offsets]
        self._map_agents = [self.learner_names[self._offsets[m]:self._offsets[m + 1]]
                            for m in range(len(self.specs))]
        self._learner_index = {name: i for i, name in enumerate(self.learner_names)}
        # One C-level pass over the actions dict (picklable; one learner needs no getter).
        self._get_learner_actions = (operator.itemgetter(*self.learner_names)
                                     if self._num_learners > 1 else None)

        # Spaces, built once: the same objects on every call (PettingZoo's tests check it).
        # A learner observes its map's streams: one state (Discrete) or one per stream.
        arbiter_obs = WaterWorldEnv._build_observation_space(params)
        self.state_space = arbiter_obs
        self.observation_spaces = {ARBITER: arbiter_obs}
        self.action_spaces = {ARBITER: spaces.Discrete(params.num_actions)}
        self._streams = [sp.modality.streams(params.num_creeps) for sp in self.specs]
        for m, sp in enumerate(self.specs):
            space = (spaces.Discrete(sp.num_states) if self._streams[m] == 1 else
                     spaces.MultiDiscrete(np.full(self._streams[m], sp.num_states, np.int64)))
            for name in self._map_agents[m]:
                self.observation_spaces[name] = space
                self.action_spaces[name] = spaces.Discrete(LEARNER_ACTIONS)

        # Learner observations of one-stream maps: immutable 0-d int64 arrays, one per
        # state value, made on first use and shared.
        self._cell_obs: dict[int, np.ndarray] = {}
        self._zero_rewards = dict.fromkeys(self.possible_agents, 0.0)
        self._all_false = dict.fromkeys(self.possible_agents, False)

        self._rng = None
        self._boxed = BoxedRng()  # _rng, boxed for the per-step kernel (horde.rngbox)
        self._seed = None
        self._cycles = 0
        self._done = True  # until reset()
        self._view = BoardView(params.fps, title="WaterWorld horde")
        self.learner_actions = np.full(self._num_learners, NO_ACTION, dtype=np.int64)

    def _learner_obs(self, m: int, st: np.ndarray):
        """The observation of map m's learners: a shared 0-d array (one stream) or a fresh one."""
        if self._streams[m] == 1:
            c = int(st[m, 0])
            a = self._cell_obs.get(c)
            if a is None:
                a = self._cell_obs[c] = self._frozen_cell(c)
            return a
        a = st[m, :self._streams[m]].copy()
        a.flags.writeable = False
        return a

    @staticmethod
    def _frozen_cell(c: int) -> np.ndarray:
        a = np.array(c, dtype=np.int64)
        a.flags.writeable = False
        return a

    @staticmethod
    def _check_max_cycles(max_cycles):
        if max_cycles is None:
            return None
        if isinstance(max_cycles, bool) or not isinstance(max_cycles, (int, np.integer)) \
                or max_cycles < 1:
            raise ValueError(f"max_cycles must be an int >= 1 or None, got {max_cycles!r}")
        return int(max_cycles)

    # -- spaces and names --------------------------------------------------------
    def observation_space(self, agent):
        try:
            return self.observation_spaces[agent]
        except (KeyError, TypeError):
            raise self._unknown_agent(agent) from None

    def action_space(self, agent):
        try:
            return self.action_spaces[agent]
        except (KeyError, TypeError):
            raise self._unknown_agent(agent) from None

    def _unknown_agent(self, agent) -> ValueError:
        return ValueError(f"unknown agent {agent!r}: agents are {ARBITER!r} and "
                          f"{self.mapset.valid_range()}")

    def agent_name(self, learner) -> str:
        """The agent name ``learner_<i>`` of a learner given by name, label ``N7[r,c]`` or index."""
        return self.mapset.learner_name(learner)

    def learner_label(self, learner) -> str:
        """``"N7[row,col]"`` of a learner given by agent name, label or index."""
        return self.mapset.learner_label(learner)

    def learner_location(self, learner) -> tuple[int, int, int]:
        """``(N, row, col)``: the map's resolution and the target cell whose arrival pays this learner."""
        m, k = self.mapset.target(learner)
        cols = self.specs[m].modality.target_grid(self.specs[m].n)[1]
        return self.specs[m].n, k // cols, k % cols

    def learner_target(self, learner) -> tuple[str, int]:
        """``(map name, k)``: the learner's map (``"N7v3"``) and its target index k in it."""
        m, k = self.mapset.target(learner)
        return self.specs[m].name, k

    def map_agents(self, map_) -> list[str]:
        """The agent names of the learners of a map (by name ``"N7v3"`` or resolution), in target order."""
        return list(self._map_agents[self.mapset.map_index(map_)])

    def cell_of(self, x: float, y: float, map_="N7") -> int:
        """The place cell ``row * N + col`` of a pixel position in the grid of a place map.

        The same formula serves the body (``observation[0:2]``, its capture-box centre)
        and the creeps (their ``x, y`` in the observation, as the game keeps them): no
        radius is subtracted; ``col = floor(x / ex * N)`` clipped to [0, N - 1], with
        ``(ex, ey) = params.extent = (W - 2r, H - 2r)``, rows likewise (docs/method.md).
        ``map_`` is any place map, by name or resolution, not only the env's.
        """
        n = parse_map_name(map_) if isinstance(map_, str) else map_
        return PlaceCellMap(n, self.params.extent).cell(x, y)

    @property
    def cycles(self) -> int:
        """Steps played since the last reset."""
        return self._cycles

    # -- the API -----------------------------------------------------------------
    def _observe(self, body, st, kt, nst, eois=None) -> None:
        """Every map's streams for the body (x, y, vx, vy) and the EoIs (horde.maps)."""
        observe_streams(self._arrays.mi, self._arrays.mf, body,
                        self._eois if eois is None else eois, st, kt, nst)

    def reset(self, seed: int | None = None, options: dict | None = None):
        if seed is not None or self._rng is None:
            self._rng, self._seed = seeding.np_random(seed)
        self._kind_rewards = sync_rewards(self.params, self._kp, 0)
        deal_board(self._kp, self._player, self._creeps, self._rng)
        write_observation(self._player, self._creeps, self._obs)
        self._observe(self._player, self._st, self._kt, self._nst)
        self.agents = self.possible_agents[:]
        self._cycles = 0
        self._done = False
        self.render_arrow = None
        self.learner_actions = np.full(self._num_learners, NO_ACTION, dtype=np.int64)
        # The prepared dicts that each step copies: learners' observation and info values.
        obs_values = [None]
        info_values = [None]
        self._cur_obs = []
        self._info_keys = []
        for m in range(len(self.specs)):
            o = self._learner_obs(m, self._st)
            info = LearnerInfo(next_cell=self._next_value(o), transition=False, board_reset=False)
            self._cur_obs.append(o)
            self._info_keys.append((self._key(o), False, False))
            obs_values.extend(repeat(o, len(self._map_agents[m])))
            info_values.extend(repeat(info, len(self._map_agents[m])))
        self._obs_dict = dict(zip(self.possible_agents, obs_values))
        self._info_dict = dict(zip(self.possible_agents, info_values))
        observations = self._obs_dict.copy()
        observations[ARBITER] = self._obs.copy()
        infos = self._info_dict.copy()
        infos[ARBITER] = {} if self.params.swap_rewards_at is None else {
            "kind_rewards": self._kind_rewards}
        if self.render_mode == "human":
            self.render()
        return observations, infos

    @staticmethod
    def _key(o: np.ndarray):
        return int(o) if o.ndim == 0 else o.tobytes()

    @staticmethod
    def _next_value(o: np.ndarray):
        return int(o) if o.ndim == 0 else o

    def step(self, actions):
        if self._done:
            raise RuntimeError("step() called before reset() or after every agent finished: "
                               "call reset()")
        action = self._check_actions(actions)
        # The Gymnasium env's compiled step, then the maps' own observation kernel: first
        # of the post-move body (before any new deal: s', what pays), then of the body as
        # observed. Plain calls of the kernels, so no compiled cache here can go stale.
        reward, status, _ = env_decide_boxed(self._kp, self._player, self._creeps, action,
                                             self._boxed(self._rng), self._continuing, self._obs,
                                             self._info, self._seen)
        # s': the post-move body and the EoIs as the streams see them, before any new deal;
        # then the body as observed (one compiled call for both: horde.maps.observe_streams)
        body_t = self._body_t
        a = self._arrays
        _observe_step(a.mi, a.mf, self._info, body_t, self._seen, self._st_t, self._kt_t,
                      self._nst_t, self._player, self._eois, self._st, self._kt, self._nst)
        self._cycles += 1
        if self.params.swap_rewards_at is not None:
            self._kind_rewards = sync_rewards(self.params, self._kp, self._cycles)
        transition = status != DEAD_BOARD
        over = status != PLAY_ON
        board_reset = over and self._continuing

        # Touch only the maps whose observation (or learner info) changed: rare for coarse maps.
        obs_dict, info_dict = self._obs_dict, self._info_dict
        learner_obs, cell_obs, streams = self._learner_obs, self._cell_obs, self._streams
        st, st_t = self._st, self._st_t
        first, first_t = st[:, 0].tolist(), st_t[:, 0].tolist()
        for m in range(len(self.specs)):
            if streams[m] == 1:  # one state per map: its shared 0-d array (made on first use)
                c, c_t = first[m], first_t[m]
                o = cell_obs.get(c)
                if o is None:
                    o = learner_obs(m, st)
                o_t = cell_obs.get(c_t)
                if o_t is None:
                    o_t = learner_obs(m, st_t)
                key = (c_t, transition, board_reset)
            else:
                o = learner_obs(m, st)
                o_t = learner_obs(m, st_t)  # s': post-move, before any new deal
                key = (self._key(o_t), transition, board_reset)
            if o is not self._cur_obs[m]:
                self._cur_obs[m] = o
                obs_dict.update(zip(self._map_agents[m], repeat(o)))
            if key != self._info_keys[m]:
                self._info_keys[m] = key
                info = LearnerInfo(next_cell=self._next_value(o_t), transition=transition,
                                   board_reset=board_reset)
                info_dict.update(zip(self._map_agents[m], repeat(info)))
        observations = obs_dict.copy()
        observations[ARBITER] = self._obs.copy()

        rewards = self._zero_rewards.copy()
        rewards[ARBITER] = float(reward)
        if transition:  # the body moved: each stream of each map pays the target it is in
            names, offsets = self.learner_names, self._offsets
            kt, nst = self._kt_t.tolist(), self._nst_t.tolist()
            for m in range(len(self.specs)):
                row, base = kt[m], offsets[m]
                for j in range(nst[m]):
                    if row[j] >= 0:  # < 0: a target without a learner (horde.maps)
                        rewards[names[base + row[j]]] += 1.0

        terminated = over and not self._continuing
        truncated = self.max_cycles is not None and self._cycles >= self.max_cycles
        if terminated or truncated:
            terminations = dict.fromkeys(self.possible_agents, terminated)
            truncations = dict.fromkeys(self.possible_agents, truncated)
            self.agents = []
            self._done = True
        else:
            terminations = self._all_false.copy()
            truncations = self._all_false.copy()

        infos = info_dict.copy()
        infos[ARBITER] = {"captured_good": int(self._info[4]), "captured_bad": int(self._info[5]),
                          "board_reset": board_reset, "transition": transition,
                          "player_before_reset": body_t.copy(),
                          "eois_before_reset": self._seen[:, :2].copy(),
                          "learner_actions": self.learner_actions,
                          "kind_rewards": self._kind_rewards}
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _check_actions(self, actions) -> int:
        """The arbiter's thrust; records the learners' actions in ``learner_actions``."""
        if not isinstance(actions, Mapping):
            raise ValueError("actions must be a dict agent -> action, got "
                             f"{type(actions).__name__}")
        if ARBITER not in actions:
            raise ValueError(f"actions must hold {ARBITER!r}: the arbiter's thrust moves the body")
        action = self._arbiter_action(actions[ARBITER])
        recorded = None
        if len(actions) == len(self.possible_agents):
            # The usual case, every agent answered: one C-level pass, taken only when every
            # value is a plain integer (the rule of _thrust: no bool, float or string), so
            # both paths accept and refuse the same actions. With as many keys as agents, a
            # missing learner (KeyError) means an unknown key, reported below.
            get = self._get_learner_actions
            try:
                values = get(actions) if get is not None else (actions[self.learner_names[0]],)
            except KeyError:
                values = None
            if values is not None and _INT_TYPES.issuperset(map(type, values)):
                recorded = np.fromiter(values, np.int64, self._num_learners)
        if recorded is None and not actions.keys() <= self._agent_set:
            unknown = ", ".join(sorted(map(repr, actions.keys() - self._agent_set)))
            raise ValueError(f"unknown agent(s) {unknown} in actions: agents are {ARBITER!r} "
                             f"and {self.mapset.valid_range()}")
        if recorded is None:
            recorded = np.full(self._num_learners, NO_ACTION, dtype=np.int64)
            index = self._learner_index
            for name, a in actions.items():
                if name != ARBITER and a is not None:
                    recorded[index[name]] = self._learner_action(name, a)
        elif recorded.size and (recorded.min() < 0 or recorded.max() >= LEARNER_ACTIONS):
            bad = int(np.flatnonzero((recorded < 0) | (recorded >= LEARNER_ACTIONS))[0])
            name = self.learner_names[bad]
            self._learner_action(name, actions[name])  # raises, saying what is allowed
        self.learner_actions = recorded
        return action

    def _arbiter_action(self, a) -> int:
        n = self.action_spaces[ARBITER].n
        noop = ", 4 NOOP" if n == 5 else ""
        return _thrust(ARBITER, a, n, f"thrusts are 0..{n - 1} (0 up, 1 left, 2 right, 3 down{noop})")

    @staticmethod
    def _learner_action(name, a) -> int:
        return _thrust(name, a, LEARNER_ACTIONS,
                       f"learners' actions are thrusts 0..{LEARNER_ACTIONS - 1}", or_none=True)

    def state(self) -> np.ndarray:
        """The global state: the game's observation vector (the arbiter's observation)."""
        return self._obs.copy()

    # -- rendering ---------------------------------------------------------------
    def _grid(self):
        g = self.render_grid
        if g is None:
            return None
        if isinstance(g, str):
            g = parse_map_name(g)
        top = int(min(self.params.extent))
        if isinstance(g, bool) or not isinstance(g, (int, np.integer)) or not 1 <= g <= top:
            raise ValueError(f"render_grid must be None, 'N<k>' or an int in [1, {top}], "
                             f"got {self.render_grid!r}")
        return int(g)

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode= "
                                  "to the env")
            return None
        arrow = self.render_arrow
        if arrow is not None:
            dx, dy = (float(v) for v in arrow)
            arrow = (dx, dy)
        return self._view.present(draw_board(self.params, self._player, self._creeps,
                                             grid=self._grid(), arrow=arrow), self.render_mode)

    def close(self):
        self._view.close()

    def __setstate__(self, state):
        self.__dict__.update(state)
        for a in self._cell_obs.values():  # pickle keeps the sharing, not the read-only flag
            a.flags.writeable = False
        for o in self._cur_obs if hasattr(self, "_cur_obs") else ():
            o.flags.writeable = False
        self._eois = self._obs[4:].reshape(self.params.num_creeps, 3)  # a view again


def parallel_env(**kwargs) -> WaterWorldHordeEnv:
    """The ParallelEnv (PettingZoo's classic factory name)."""
    return WaterWorldHordeEnv(**kwargs)


def env(**kwargs):
    """The AEC form: ``parallel_to_aec(parallel_env(**kwargs))``."""
    return parallel_to_aec(parallel_env(**kwargs))


raw_env = parallel_env
