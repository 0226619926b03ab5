"""MiniGrid (the ``minigrid`` package) brought to the horde: one adapter, nothing else.

A MiniGrid env is a W x H grid of squares (walls included) with an agent that has a square
and one of four directions, and acts by turning left, turning right or moving forward. The
adapter reads what the horde needs from the env's own state, ``env.unwrapped`` — the agent's
square ``agent_pos = (col, row)``, its direction ``agent_dir`` (0 east, 1 south, 2 west,
3 north) and the goal square in ``grid`` — none of which the egocentric observation holds:
this is privileged information, declared as such (docs/environments.md).

=============  ===============================================================================
extent         ``(S, S)`` with ``S = max(W, H)``: the agent on square (col, row) is at
               ``(col + 0.5, row + 0.5)``, so the place map ``N<S>`` has exactly one cell per
               square (the walls' cells, and on a non-square grid the missing rows or
               columns, are never entered)
heading        ``agent_dir * pi / 2`` (radians from +x towards +y; y points down, as rows do):
               the map suffix ``h4`` gives back ``agent_dir``
velocity       none (``v<V>`` maps are refused)
actions        0 left, 1 right, 2 forward (MiniGrid's own numbers); pickup, drop, toggle and
               done change nothing on a navigation task and are left out
EoIs           one, kind ``goal`` (weight +1): the goal square's centre, read at every reset
               (FourRooms moves it every episode); ``ended`` when the agent steps onto it
displacement   ``(S - 0.5, S - 0.5)``: an object-vector map ``O<2S-1>`` has one cell per
               offset in squares
success        the episode terminated with a positive reward (the goal reached)
=============  ===============================================================================

It can also plan (:meth:`MiniGridAdapter.shortest_path`): a shortest sequence of the three
actions from the env's state to the goal, by breadth-first search over (square, direction).
That is the navigation presets' ceiling, the agent ``oracle``: a controller that knows the
board, against which a learner's return is read (experiments.jobs.nav_run).
"""
from __future__ import annotations

import math
from collections import deque

from horde.observation import BODY_HEADING, EOI_ENDED, EOI_KIND

HEADING_OF_DIR = tuple(d * math.pi / 2 for d in range(4))
"""MiniGrid's agent_dir (0 east, 1 south, 2 west, 3 north) as a heading angle in radians."""
ACTIONS = (0, 1, 2)
ACTION_NAMES = ("left", "right", "forward")


class MiniGridAdapter:
    """The horde's view of one MiniGrid env (``gymnasium.make("MiniGrid-...")``, any wrappers)."""

    kinds = ("goal",)
    kind_weights = (1.0,)
    num_eois = 1
    velocity_max = None
    headings = True
    clips = False
    actions = ACTIONS
    action_names = ACTION_NAMES

    def __init__(self, env):
        u = getattr(env, "unwrapped", env)
        if not (hasattr(u, "agent_pos") and hasattr(u, "agent_dir") and hasattr(u, "width")):
            raise ValueError(f"MiniGridAdapter needs a MiniGrid env (agent_pos, agent_dir, grid), "
                             f"got {type(u).__name__}")
        self.env = env
        self.unwrapped = u
        side = float(max(u.width, u.height))
        self.extent = (side, side)
        self.displacement = (side - 0.5, side - 0.5)
        self.goal = (0, 0)

    # -- reading the env ------------------------------------------------------
    def find_goal(self) -> tuple[int, int]:
        """(col, row) of the goal square in the env's grid; ValueError if there is none."""
        grid = self.unwrapped.grid
        for i, cell in enumerate(grid.grid):
            if cell is not None and cell.type == "goal":
                return i % grid.width, i // grid.width
        raise ValueError(f"MiniGridAdapter: no goal square in the grid of "
                         f"{type(self.unwrapped).__name__}: a navigation task needs one")

    def _body(self, body) -> None:
        col, row = self.unwrapped.agent_pos
        body[0] = col + 0.5
        body[1] = row + 0.5
        body[2] = 0.0
        body[3] = 0.0
        body[BODY_HEADING] = HEADING_OF_DIR[int(self.unwrapped.agent_dir)]

    def _goal(self, eois, column: int, value: float) -> None:
        eois[0, 0] = self.goal[0] + 0.5
        eois[0, 1] = self.goal[1] + 0.5
        eois[0, column] = value

    def enterable(self, col: int, row: int) -> bool:
        """Whether moving forward onto square (col, row) puts the agent there and keeps it alive:
        empty, or an object it may overlap that is not lava (walls, closed doors and the like
        block, as MiniGrid's step does)."""
        grid = self.unwrapped.grid
        if not (0 <= col < grid.width and 0 <= row < grid.height):
            return False
        cell = grid.get(col, row)
        return cell is None or (cell.can_overlap() and cell.type != "lava")

    def shortest_path(self) -> tuple[int, ...]:
        """A shortest sequence of this adapter's actions (0 left, 1 right, 2 forward) that takes
        the agent from the env's current square and direction onto the goal square, by
        breadth-first search over (square, direction) with the actions tried in that order
        (so the plan is a function of the state alone); ValueError if the goal cannot be
        reached. Read from ``env.unwrapped`` (privileged: a controller that knows the board)."""
        from minigrid.core.constants import DIR_TO_VEC  # the square ahead, per agent_dir

        goal = self.find_goal()
        col, row = (int(v) for v in self.unwrapped.agent_pos)
        start = (col, row, int(self.unwrapped.agent_dir))
        parent = {start: None}
        frontier = deque([start])
        while frontier:
            state = frontier.popleft()
            c, r, d = state
            for a in ACTIONS:
                if a == 2:
                    nc, nr = c + int(DIR_TO_VEC[d][0]), r + int(DIR_TO_VEC[d][1])
                    if not self.enterable(nc, nr):
                        continue
                    nxt = (nc, nr, d)
                else:
                    nxt = (c, r, (d + (1 if a == 1 else -1)) % 4)
                if nxt in parent:
                    continue
                parent[nxt] = (state, a)
                if (nxt[0], nxt[1]) == goal:
                    plan = []
                    while parent[nxt] is not None:
                        nxt, a = parent[nxt]
                        plan.append(a)
                    return tuple(reversed(plan))
                frontier.append(nxt)
        raise ValueError(f"MiniGridAdapter: the goal {goal} cannot be reached from square "
                         f"{(col, row)} facing {start[2]} in {type(self.unwrapped).__name__}")

    # -- the adapter interface (horde.adapter) ----------------------------------
    def begin(self, obs, info, o) -> None:
        """After a reset: find the goal (it moves between episodes in some envs), read the body."""
        self.goal = self.find_goal()
        self.observe(obs, o)

    def observe(self, obs, o) -> None:
        self._body(o.body)
        self._goal(o.eois, EOI_KIND, 0.0)  # kind 0: the goal

    def after(self, obs, reward, terminated, truncated, info, o) -> bool:
        """The body after the step (MiniGrid never resets by itself, so its state is s');
        every step is a transition (a turn changes the heading, a bump into a wall the
        body's state not at all, which is a transition too)."""
        self._body(o.body_t)
        col, row = self.unwrapped.agent_pos
        self._goal(o.eois_t, EOI_ENDED, 1.0 if (col, row) == self.goal else 0.0)
        o.transition = True
        return True

    def success(self, reward, terminated, truncated, info) -> bool:
        return bool(terminated) and float(reward) > 0.0

    def env_action(self, a: int) -> int:
        return self.actions[a]

    def __repr__(self):
        return (f"MiniGridAdapter({type(self.unwrapped).__name__}, extent={self.extent}, "
                f"goal={self.goal})")

