"""Farama's Multi Particle Environments (the ``mpe2`` package, PettingZoo API) brought to the
horde: one adapter per MPE agent, nothing else.

An MPE world is a plane with point-mass agents and landmarks; an agent acts by pushing
itself left, right, down or up (or not at all) and the world integrates (``dt`` 0.1, damping
0.25, push 5: under a held push the speed tends to 2 units/s, 0.2 units per step). Positions
are unbounded; agents and landmarks start uniform in ``[-1, 1]²``. The adapter serves one
agent of a ParallelEnv (``simple_v3``, ``simple_spread_v4``; ``continuous_actions=False``,
full observability) and reads:

- from ``env.unwrapped`` (privileged: ``simple_v3``'s observation does not hold the agent's
  position): the agent's position and velocity, ``world.agents[i].state.p_pos``/``p_vel``;
- from the agent's own observation: every landmark relative to the agent, and on
  ``simple_spread`` every other agent relative to it (EoIs are the agent's position plus
  these offsets).

=============  ===============================================================================
extent         ``(2 L, 2 L)`` with ``L = HALF_WIDTH`` (1.5): world point ``(x, y)`` is at
               ``(x + L, y + L)``. Places beyond ``[-L, L]²`` are clipped by the maps to their
               edge cells, so an edge cell holds its square and everything outside beyond it
               (``clips = True``). ``L`` leaves half a unit (2.5 steps at full speed) around
               the square where agents and landmarks start; how often agents leave it is
               not measured (docs/environments.md).
velocity       ``p_vel`` as it is (units/s), ``velocity_max`` 2.0 (the held push's limit)
actions        MPE's discrete actions: 0 no-op, 1 left, 2 right, 3 down, 4 up. ``ACTIONS`` lists
               the ones the horde uses by default: the four moves (``MOVES``), chosen over all five
               (``ALL_ACTIONS``) on the selection seed (docs/environments.md)
EoIs           simple_v3: the landmark, kind ``landmark`` (+1). simple_spread, by ``rule``:
               ``"all"``: every landmark ``landmark`` (+1) and every other agent ``agent``
               (-1, collisions); ``"claim"``: the landmark this agent claims ``claimed`` (+1),
               the other landmarks ``landmark`` (0), the other agents ``agent`` (-1). Claims
               are a greedy matching every agent computes alike from its own observation: the
               closest (agent, landmark) pair is matched first, then the closest pair of the
               rest, and so on (each agent weights the landmark nearest to it that no closer
               agent claims)
success        simple_v3: the agent came within ``NEIGHBOURHOOD`` (0.1, MPE2's capture radius)
               of the landmark at some step of the episode; simple_spread: every landmark has
               an agent within 0.1 of it at the episode's last step (MPE2's "occupied")
=============  ===============================================================================
"""
from __future__ import annotations

import math

import numpy as np

from horde.observation import EOI_ENDED, EOI_KIND

HALF_WIDTH = 1.5
"""The clipped world ``[-L, L]²`` the place maps tile (L in MPE's units)."""
VELOCITY_MAX = 2.0
"""Half-width of the velocity grid (units/s): the speed a held push tends to (0.5 / 0.25)."""
NEIGHBOURHOOD = 0.1
"""The distance to a landmark that counts as reaching it (MPE2's ``CAPTURE_RADIUS``)."""
MPE_ACTION_NAMES = ("none", "left", "right", "down", "up")
"""MPE's five discrete actions, in its own numbers 0 .. 4."""
MOVES = (1, 2, 3, 4)
"""The four moves, without the no-op."""
ALL_ACTIONS = (0, 1, 2, 3, 4)
"""All five of MPE's discrete actions, the no-op first."""
ACTIONS = MOVES
"""The MPE actions the horde chooses among by default, horde action a -> MPE action ACTIONS[a]:
the four moves, which beat all five on the selection seed (docs/environments.md, "The no-op")."""
RULES = ("all", "claim")


def claims(agents: np.ndarray, landmarks: np.ndarray) -> np.ndarray:
    """Greedy matching of agents to landmarks by distance: int64[n_agents], the landmark each
    agent claims (-1 where landmarks ran out). The closest pair is matched first, ties by
    (agent, landmark) index, so every agent computing it from the same geometry agrees."""
    a = np.asarray(agents, dtype=np.float64).reshape(-1, 2)
    m = np.asarray(landmarks, dtype=np.float64).reshape(-1, 2)
    d = np.hypot(a[:, None, 0] - m[None, :, 0], a[:, None, 1] - m[None, :, 1])
    out = np.full(a.shape[0], -1, dtype=np.int64)
    taken = np.zeros(m.shape[0], dtype=bool)
    for flat in np.argsort(d, axis=None, kind="stable"):
        i, j = divmod(int(flat), m.shape[0])
        if out[i] < 0 and not taken[j]:
            out[i], taken[j] = j, True
    return out


class MPEAdapter:
    """The horde's view of one agent of an MPE ParallelEnv (``mpe2.simple_v3.parallel_env(...)``).

    env: the ParallelEnv (any wrapper with ``unwrapped``); agent: its name (``"agent_0"``);
    rule: how simple_spread's EoIs are weighted (``"all"`` or ``"claim"``, module docstring);
    actions: the MPE actions the horde chooses among (None: ``ACTIONS``, the four moves).
    """

    headings = False
    clips = True
    velocity_max = VELOCITY_MAX

    def __init__(self, env, agent: str = "agent_0", rule: str = "all",
                 actions: tuple[int, ...] | None = None):
        u = getattr(env, "unwrapped", env)
        world = getattr(u, "world", None)
        if world is None or not hasattr(u, "scenario"):
            raise ValueError(f"MPEAdapter needs an mpe2 env (world, scenario), got {type(u).__name__}")
        if getattr(u, "continuous_actions", False):
            raise ValueError("MPEAdapter needs discrete actions: make the env with continuous_actions=False")
        names = [a.name for a in world.agents]
        if agent not in names:
            raise ValueError(f"agent {agent!r} is not one of the env's agents {names}")
        if rule not in RULES:
            raise ValueError(f"rule={rule!r}: must be one of {', '.join(RULES)}")
        acts = tuple(int(a) for a in (ACTIONS if actions is None else actions))
        if not acts or any(a not in range(5) for a in acts) or len(set(acts)) != len(acts):
            raise ValueError(f"actions={actions!r}: must be distinct MPE actions in 0..4")
        sc = u.scenario
        for attr in ("num_agent_neighbors", "num_landmark_neighbors", "radius"):
            if getattr(sc, attr, None) is not None:
                raise ValueError(f"MPEAdapter reads the fully observed layout: {attr}="
                                 f"{getattr(sc, attr)!r} must be None")
        self.env, self.unwrapped, self.world = env, u, world
        self.agent = agent
        self.index = names.index(agent)
        self.rule = rule
        self.actions = acts
        self.action_names = tuple(MPE_ACTION_NAMES[a] for a in acts)
        self.n_landmarks = len(world.landmarks)
        self.n_others = len(world.agents) - 1
        # simple_v3's observation: [vel, landmark - pos]; simple_spread's: [vel, pos,
        # landmarks - pos, others - pos, comm]. The others' offsets exist only when agents collide.
        self.spread = self.n_others > 0
        self.landmark_at = 4 if self.spread else 2
        self.others_at = self.landmark_at + 2 * self.n_landmarks
        if not self.spread:
            self.kinds, self.kind_weights = ("landmark",), (1.0,)
        elif rule == "all":
            self.kinds, self.kind_weights = ("landmark", "agent"), (1.0, -1.0)
        else:
            self.kinds, self.kind_weights = ("claimed", "landmark", "agent"), (1.0, 0.0, -1.0)
        self.num_eois = self.n_landmarks + self.n_others
        side = 2.0 * HALF_WIDTH
        self.extent = (side, side)
        self.displacement = (side, side)
        self.reached = False

    # -- reading the env ------------------------------------------------------
    def position(self) -> np.ndarray:
        """The agent's world position (a copy), from env.unwrapped."""
        return np.array(self.world.agents[self.index].state.p_pos, dtype=np.float64)

    def _body(self, body) -> None:
        st = self.world.agents[self.index].state
        body[0] = float(st.p_pos[0]) + HALF_WIDTH
        body[1] = float(st.p_pos[1]) + HALF_WIDTH
        body[2] = float(st.p_vel[0])
        body[3] = float(st.p_vel[1])
        body[4] = 0.0

    def offsets(self, obs) -> tuple[np.ndarray, np.ndarray]:
        """(landmarks, others) relative to the agent, float64[L, 2] and [A - 1, 2], from its observation."""
        ob = np.asarray(obs, dtype=np.float64)
        lm = ob[self.landmark_at:self.others_at].reshape(-1, 2)
        ot = ob[self.others_at:self.others_at + 2 * self.n_others].reshape(-1, 2)
        return lm, ot

    def _eois(self, obs, eois, column: int, kinds: bool) -> None:
        st = self.world.agents[self.index].state
        px, py = float(st.p_pos[0]) + HALF_WIDTH, float(st.p_pos[1]) + HALF_WIDTH
        lm, ot = self.offsets(obs)
        n = self.n_landmarks
        eois[:n, 0] = px + lm[:, 0]
        eois[:n, 1] = py + lm[:, 1]
        eois[n:, 0] = px + ot[:, 0]
        eois[n:, 1] = py + ot[:, 1]
        if not kinds:
            eois[:, column] = 0.0
            return
        if not self.spread:
            eois[:, EOI_KIND] = 0.0
        elif self.rule == "all":
            eois[:n, EOI_KIND] = 0.0
            eois[n:, EOI_KIND] = 1.0
        else:
            me_first = np.vstack([np.zeros((1, 2)), ot])  # the agent is row 0 of its own frame
            mine = claims(me_first, lm)[0]
            eois[:n, EOI_KIND] = 1.0
            if mine >= 0:
                eois[mine, EOI_KIND] = 0.0
            eois[n:, EOI_KIND] = 2.0

    # -- the adapter interface (horde.adapter) ----------------------------------
    def begin(self, obs, info, o) -> None:
        self.reached = False
        self.observe(obs, o)

    def observe(self, obs, o) -> None:
        self._body(o.body)
        self._eois(obs, o.eois, EOI_KIND, True)

    def after(self, obs, reward, terminated, truncated, info, o) -> bool:
        """The body after the world's step (a ParallelEnv never resets by itself, so the
        world holds s'); every step is a transition."""
        self._body(o.body_t)
        self._eois(obs, o.eois_t, EOI_ENDED, False)
        lm, _ = self.offsets(obs)
        if np.any(np.hypot(lm[:, 0], lm[:, 1]) < NEIGHBOURHOOD):
            self.reached = True
        o.transition = True
        return True

    def success(self, reward, terminated, truncated, info) -> bool:
        """simple_v3: the landmark's neighbourhood was reached this episode; simple_spread:
        every landmark is occupied now (call it after the episode's last step)."""
        if not self.spread:
            return self.reached
        return occupied(self.world) == self.n_landmarks

    def env_action(self, a: int) -> int:
        return self.actions[a]

    def __repr__(self):
        return (f"MPEAdapter({self.unwrapped.metadata.get('name', '?')}, {self.agent}, "
                f"rule={self.rule!r}, actions={self.action_names})")


def occupied(world) -> int:
    """Landmarks with some agent within NEIGHBOURHOOD of them (MPE2's benchmark count)."""
    n = 0
    for lm in world.landmarks:
        d = min(math.dist(a.state.p_pos, lm.state.p_pos) for a in world.agents)
        n += d < NEIGHBOURHOOD
    return int(n)
