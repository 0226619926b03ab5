"""The MiniGrid adapter's translation, on hand-made grids (envs.minigrid)."""
import math

import gymnasium as gym
import minigrid  # noqa: F401  (the nav extra, included by the test extra)
import numpy as np
import pytest
from minigrid.core.grid import Grid
from minigrid.core.mission import MissionSpace
from minigrid.core.world_object import Goal, Wall
from minigrid.minigrid_env import MiniGridEnv

from envs.minigrid import MiniGridAdapter
from horde.adapter import check_adapter
from horde.nres import cell_of
from horde.observation import BODY_HEADING, Observation

LEFT, RIGHT, FORWARD = 0, 1, 2


class HandGrid(MiniGridEnv):
    """6 x 5, walls around, one inner wall at (3, 1), the goal at (4, 3); the agent at (1, 1) facing east."""

    def __init__(self, **kwargs):
        super().__init__(mission_space=MissionSpace(mission_func=lambda: "get to the green goal square"),
                         width=6, height=5, max_steps=50, **kwargs)

    def _gen_grid(self, width, height):
        self.grid = Grid(width, height)
        self.grid.wall_rect(0, 0, width, height)
        self.grid.set(3, 1, Wall())
        self.put_obj(Goal(), 4, 3)
        self.agent_pos = (1, 1)
        self.agent_dir = 0


def _begin(env):
    obs, info = env.reset(seed=0)
    ad = MiniGridAdapter(env)
    o = Observation(ad.num_eois)
    ad.begin(obs, info, o)
    return ad, o


def _step(env, ad, o, action):
    obs, reward, terminated, truncated, info = env.step(ad.actions[action])
    moved = ad.after(obs, reward, terminated, truncated, info, o)
    return reward, terminated, truncated, moved


def test_the_adapter_is_complete():
    check_adapter(MiniGridAdapter(HandGrid()))
    assert MiniGridAdapter(HandGrid()).actions == (0, 1, 2)  # left, right, forward; pickup.. left out


def test_body_cell_heading_and_goal_on_a_hand_made_grid():
    env = HandGrid()
    ad, o = _begin(env)
    assert ad.extent == (6.0, 6.0)  # square: max(W, H), so N6 has one cell per grid square
    assert o.body.tolist() == [1.5, 1.5, 0.0, 0.0, 0.0]
    assert o.eois.tolist() == [[4.5, 3.5, 0.0]]  # the goal square's centre, kind 0 ("goal")
    # the place cell of the body in N6 is the grid square's row * 6 + col
    assert cell_of(o.body[0], o.body[1], 6, *ad.extent) == 1 * 6 + 1
    assert cell_of(o.eois[0, 0], o.eois[0, 1], 6, *ad.extent) == 3 * 6 + 4
    _step(env, ad, o, FORWARD)
    assert o.body_t[:2].tolist() == [2.5, 1.5]
    assert cell_of(o.body_t[0], o.body_t[1], 6, *ad.extent) == 1 * 6 + 2
    # a wall at (3, 1): forward does not move the body; it is still a transition (s' = s)
    ad.observe(None, o)
    _, _, _, moved = _step(env, ad, o, FORWARD)
    assert moved and o.transition
    assert o.body_t[:2].tolist() == [2.5, 1.5] and tuple(env.unwrapped.agent_pos) == (2, 1)
    # turning changes the heading only: east 0, south pi/2, west pi, north 3 pi/2
    for action, d in ((RIGHT, 1), (RIGHT, 2), (LEFT, 1), (LEFT, 0), (LEFT, 3)):
        _step(env, ad, o, action)
        assert env.unwrapped.agent_dir == d
        assert o.body_t[BODY_HEADING] == pytest.approx(d * math.pi / 2)
        assert o.body_t[:2].tolist() == [2.5, 1.5]


def test_reaching_the_goal_ends_its_stream_and_is_a_success():
    env = HandGrid()
    ad, o = _begin(env)
    # (1,1) east -> right (south) -> forward x2 to (1,3) -> left (east) -> forward x3 to (4,3)
    plan = [RIGHT, FORWARD, FORWARD, LEFT, FORWARD, FORWARD]
    for a in plan:
        r, term, trunc, _ = _step(env, ad, o, a)
        assert not term and o.eois_t[0, 2] == 0.0
        ad.observe(None, o)
    r, term, trunc, _ = _step(env, ad, o, FORWARD)
    assert term and r > 0 and ad.success(r, term, trunc, {})
    assert o.body_t[:2].tolist() == [4.5, 3.5] and o.eois_t[0].tolist() == [4.5, 3.5, 1.0]
    assert not ad.success(0.0, False, True, {})  # a truncated episode is no success


def test_the_goal_is_read_anew_at_every_reset():
    env = gym.make("MiniGrid-FourRooms-v0")
    ad, o = _begin(env)
    goals = set()
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        ad.begin(obs, info, o)
        g = tuple(int(v) for v in np.floor(o.eois[0, :2]))
        assert env.unwrapped.grid.get(*g).type == "goal"
        goals.add(g)
    assert len(goals) > 1  # FourRooms moves its goal between episodes
    assert ad.extent == (19.0, 19.0)


def test_an_env_without_a_goal_is_refused():
    class NoGoal(HandGrid):
        def _gen_grid(self, width, height):
            super()._gen_grid(width, height)
            self.grid.set(4, 3, None)

    env = NoGoal()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="no goal square"):
        MiniGridAdapter(env).begin(None, {}, Observation(1))
    with pytest.raises(ValueError, match="needs a MiniGrid env"):
        MiniGridAdapter(object())


# --------------------------------------------------------------------------- the planner (the ceiling)
def test_the_shortest_path_on_empty_5x5_is_its_five_moves():
    env = gym.make("MiniGrid-Empty-5x5-v0")
    env.reset(seed=0)  # the agent at (1, 1) facing east, the goal at (3, 3)
    assert MiniGridAdapter(env).shortest_path() == (FORWARD, FORWARD, RIGHT, FORWARD, FORWARD)


def _play(env_id, seed, actions):
    """Reset env_id with seed, play actions; the step count at which it terminated (or None)."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    for k, a in enumerate(actions, 1):
        _, reward, terminated, truncated, _ = env.step(a)
        if terminated:
            return k if reward > 0 else None
        if truncated:
            return None
    return None


@pytest.mark.parametrize("env_id,seeds", [("MiniGrid-Empty-Random-5x5-v0", range(12)),
                                          ("MiniGrid-FourRooms-v0", range(6))])
def test_a_plan_reaches_the_goal_on_its_last_move_in_the_real_env(env_id, seeds):
    for seed in seeds:
        env = gym.make(env_id)
        env.reset(seed=seed)
        plan = MiniGridAdapter(env).shortest_path()
        assert _play(env_id, seed, plan) == len(plan), (env_id, seed, plan)


def test_no_shorter_sequence_reaches_the_goal():
    """Every sequence of the three actions one move shorter than the plan fails (exhaustive)."""
    import itertools

    for seed in range(4):
        env = gym.make("MiniGrid-Empty-Random-5x5-v0")
        env.reset(seed=seed)
        k = len(MiniGridAdapter(env).shortest_path())
        if k < 2:
            continue
        for seq in itertools.product((LEFT, RIGHT, FORWARD), repeat=k - 1):
            assert _play("MiniGrid-Empty-Random-5x5-v0", seed, seq) is None, (seed, seq)


def test_an_enclosed_goal_is_refused_by_the_planner():
    env = gym.make("MiniGrid-Empty-5x5-v0")
    env.reset(seed=0)
    u = env.unwrapped
    u.grid.set(2, 3, Wall())
    u.grid.set(3, 2, Wall())  # with the outer walls the goal (3, 3) is closed in
    with pytest.raises(ValueError, match=r"goal \(3, 3\) cannot be reached"):
        MiniGridAdapter(env).shortest_path()
