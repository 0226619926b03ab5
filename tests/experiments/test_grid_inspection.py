"""A MiniGrid navigator's learners over the grid (experiments.views.grid_inspection, `horde inspect --grid`)."""
import json

import numpy as np
import pytest

from experiments.cli import main
from experiments.jobs.nav_run import run
from experiments.views import grid_inspection as gi

ENV = "MiniGrid-Empty-5x5-v0"


@pytest.fixture(scope="module")
def trained():
    """A horde that learnt Empty-5x5 for 3,000 steps (it reaches its goal by then)."""
    return run(ENV, "envs.minigrid:MiniGridAdapter", "N5h4", 3000, 4, keep_agent=True).agent.agent


def test_layout_reads_walls_goal_and_start():
    lay = gi.layout(ENV, 0)
    assert lay.wall.shape == (5, 5) and lay.wall[0].all() and lay.wall[:, 4].all()
    assert not lay.wall[1:4, 1:4].any()  # the 3 x 3 room inside the border
    assert lay.goal == (3, 3) and lay.start == (1, 1) and lay.start_dir == 0


def test_path_steps_count_forward_moves_around_walls():
    lay = gi.layout(ENV, 0)
    d = gi.path_steps(lay, lay.goal)
    assert d[3, 3] == 0 and d[1, 1] == 4 and d[1, 3] == 2 and d[0, 0] == -1
    lay.wall[2, 1:4] = True  # a wall across the room: the top row cannot reach the goal
    d = gi.path_steps(lay, lay.goal)
    assert (d[1, 1:4] == -1).all() and d[3, 1] == 2


def test_heading_values_are_the_learners_table_max_over_three_actions(trained):
    lay = gi.layout(ENV, 0)
    label = gi.goal_learner(trained, lay)
    assert label == "N5h4[3,3]"
    v = gi.heading_values(trained, label)
    q = np.asarray(trained.learner(label), np.float64)  # [s = (row * 5 + col) * 4 + h, a]
    assert v.shape == (4, 5, 5)
    assert v[0, 3, 2] == q[(3 * 5 + 2) * 4 + 0, :3].max() > 0  # west of the goal, facing it
    assert v[2, 3, 2] < v[0, 3, 2]  # facing away it must turn first
    assert (v[:, lay.wall] == 0).all()  # walls are never entered


def test_a_map_without_heading_is_refused():
    from horde.agents import NeoRLAgent

    a = NeoRLAgent(["N5"], extent=(5.0, 5.0), seed=0)
    with pytest.raises(ValueError, match="heading suffix"):
        gi.grid_map(a)


def test_horde_inspect_grid_from_a_checkpoint(tmp_path, trained, capsys):
    from horde.checkpoint import save

    out = tmp_path / "nav"
    (out / "N5h4").mkdir(parents=True)
    (out / "nav.json").write_text(json.dumps({"env": ENV, "kind": "episodic"}))
    ck = save(trained, out / "N5h4" / "run_0.agent.npz")
    assert main(["inspect", str(ck), "--grid", "--layout-seed", "2"]) == 0
    png = capsys.readouterr().out.strip()
    assert png.endswith("run_0.agent.grid_N5h4-3-3_seed2.png") and (tmp_path / png).stat().st_size > 5000
    assert main(["inspect", str(ck), "--grid", "--learner", "N5h4[1,2]", "--out",
                 str(tmp_path / "l.png")]) == 0
    assert (tmp_path / "l.png").is_file()
    assert main(["inspect", str(ck), "--grid", "--map", "5"]) == 2
    assert "not with --map" in capsys.readouterr().err
    lone = save(trained, tmp_path / "lone.agent.npz")
    assert main(["inspect", str(lone), "--grid"]) == 2
    assert "give --env" in capsys.readouterr().err
    assert main(["inspect", str(lone), "--map", "5", "--layout-seed", "1"]) == 2
    assert "go with --grid" in capsys.readouterr().err


def test_layouts_figure_draws_one_learner_over_several_layouts(trained):
    lays = [gi.layout("MiniGrid-FourRooms-v0", s) for s in (1, 2)]
    assert not np.array_equal(lays[0].wall, lays[1].wall)  # the gaps move between episodes
    fig = gi.plot_layouts(trained, [gi.layout(ENV, 0), gi.layout(ENV, 1)], "N5h4[3,3]")
    assert len(fig.axes) == 6  # 2 x 2 panels and two colour bars


def test_episode_layouts_are_the_layouts_a_run_played():
    """MiniGrid draws at reset only: the goals and starts a random policy met are the seed's."""
    from envs.minigrid import MiniGridAdapter
    from experiments.jobs.nav_run import make_env

    env = make_env("MiniGrid-FourRooms-v0")
    ad = MiniGridAdapter(env)
    rng = np.random.default_rng(0)
    env.reset(seed=21)
    met = [(ad.find_goal(), tuple(int(v) for v in ad.unwrapped.agent_pos))]
    for _ in range(1500):
        _, _, term, trunc, _ = env.step(int(rng.integers(3)))
        if term or trunc:
            env.reset()
            met.append((ad.find_goal(), tuple(int(v) for v in ad.unwrapped.agent_pos)))
    lays = gi.episode_layouts("MiniGrid-FourRooms-v0", 21, len(met))
    assert len(met) > 10 and [(l.goal, l.start) for l in lays] == met
    split = gi.success_by_room([True] * len(lays), lays)
    assert split["same"][0] + split["other"][0] <= len(lays) and split["other"][0] > 0
    assert gi.room(lays[0], (1, 1)) == 0 and gi.room(lays[0], (17, 17)) == 3
    assert gi.room(lays[0], (9, 4)) is None


def _copies_in_turn(env_id, seed, copies, steps, capture):
    """Step ``copies`` copies of the env in turn with random actions, one clock for all (copy 0
    first in each round), copy i reset with seed + i once; per ended episode (end step, what
    ``capture(adapter)`` read at its reset), in the order they ended."""
    from envs.minigrid import MiniGridAdapter
    from experiments.jobs.nav_run import make_env

    envs = [make_env(env_id) for _ in range(copies)]
    ads = [MiniGridAdapter(e) for e in envs]
    met = []
    for i, e in enumerate(envs):
        e.reset(seed=seed + i)
    at_reset = [capture(ad) for ad in ads]
    rng, clock = np.random.default_rng(1), 0
    while clock < steps:
        for i, e in enumerate(envs):
            _, _, term, trunc, _ = e.step(int(rng.integers(3)))
            clock += 1
            if term or trunc:
                met.append((clock, at_reset[i]))
                e.reset()
                at_reset[i] = capture(ads[i])
    return met


def test_copy_episode_layouts_are_the_layouts_copies_stepped_in_turn_played():
    """A run over copies (PPO's 8): the episode ending at step e was copy (e - 1) % copies's."""
    def capture(ad):
        return ad.find_goal(), tuple(int(v) for v in ad.unwrapped.agent_pos)

    met = _copies_in_turn("MiniGrid-FourRooms-v0", 40, 3, 2400, capture)
    ends = [e for e, _ in met]
    lays = gi.copy_episode_layouts("MiniGrid-FourRooms-v0", 40, ends, 3)
    assert len(met) > 20 and [(l.goal, l.start) for l in lays] == [m for _, m in met]
    assert len({(e - 1) % 3 for e in ends}) == 3  # every copy ended episodes
    wrong = gi.copy_episode_layouts("MiniGrid-FourRooms-v0", 40, ends, 1)
    assert [(l.goal, l.start) for l in wrong] != [m for _, m in met]
    one = gi.copy_episode_layouts("MiniGrid-FourRooms-v0", 40, ends[:5], 1)
    assert [(l.goal, l.start) for l in one] == [
        (l.goal, l.start) for l in gi.episode_layouts("MiniGrid-FourRooms-v0", 40, 5)]
    for bad in (0, 2.0, True):
        with pytest.raises(ValueError, match="copies"):
            gi.copy_episode_layouts("MiniGrid-FourRooms-v0", 40, ends, bad)
    with pytest.raises(ValueError, match="increasing"):
        gi.copy_episode_layouts("MiniGrid-FourRooms-v0", 40, [5, 5], 2)


def test_layout_moves_are_the_ceilings_episode_lengths():
    """``moves=True``: each layout's shortest path, which the ceiling plays in every episode."""
    r = run("MiniGrid-FourRooms-v0", "envs.minigrid:MiniGridAdapter", "oracle", 2000, 7)
    lengths = r.episodes.arrays()["length"]
    lays = gi.episode_layouts("MiniGrid-FourRooms-v0", 7, len(lengths), moves=True)
    assert len(lengths) > 50 and [l.moves for l in lays] == lengths.tolist()
    assert gi.episode_layouts("MiniGrid-FourRooms-v0", 7, 1)[0].moves is None


def test_copy_episode_layouts_match_stable_baselines3_s_dummy_vec_env():
    """The rule of copy_episode_layouts is DummyVecEnv's, seeded as nav_sb3 seeds PPO's copies."""
    pytest.importorskip("stable_baselines3", reason="needs the baselines extra (Stable-Baselines3)")
    from stable_baselines3.common.vec_env import DummyVecEnv

    from experiments.episodes import EpisodeLog
    from experiments.jobs import nav_sb3

    log, clock, seen = EpisodeLog(), [0], []
    recorder = nav_sb3._recorder_class()

    def factory():
        _, wrapped = nav_sb3.make_minigrid("MiniGrid-FourRooms-v0", "flat")
        rec = recorder(wrapped, log, clock, 3000)
        resets = []
        seen.append(resets)
        original = rec.reset

        def reset(**kwargs):
            out = original(**kwargs)
            u = rec.unwrapped
            resets.append((tuple(int(v) for v in u.agent_pos), int(u.agent_dir)))
            return out
        rec.reset = reset
        return rec

    venv = DummyVecEnv([factory] * 4)
    venv.seed(11)
    venv.reset()
    rng = np.random.default_rng(2)
    while clock[0] < 3000:
        venv.step(rng.integers(3, size=4))
    ends = log.arrays()["end"]
    lays = gi.copy_episode_layouts("MiniGrid-FourRooms-v0", 11, ends, 4)
    played, k = [], [0] * 4
    for e in ends:
        i = (int(e) - 1) % 4
        played.append(seen[i][k[i]])
        k[i] += 1
    assert len(ends) > 20 and [(l.start, l.start_dir) for l in lays] == played


def test_greedy_reach_follows_minigrid_motion():
    from horde.agents import NeoRLAgent

    a = NeoRLAgent(["N5h4"], extent=(5.0, 5.0), seed=0)
    q = a.learner("N5h4[1,3]")  # target: col 3, row 1
    q[:] = 0.0
    q[:, 2] = 1.0  # forward is best everywhere: the policy walks straight until a wall
    lay = gi.layout(ENV, 0)
    reach = gi.greedy_reach(a, "N5h4[1,3]", lay, max_steps=20)
    assert reach[0, 1, 1] and reach[0, 1, 2]  # facing east on the target's row
    assert reach[3, 3, 3] and reach[3, 2, 3]  # facing north below it
    assert not reach[1, 1, 1] and not reach[2, 1, 2]  # south or west: into a wall, for ever
    assert not reach[:, 1, 3].any() and not reach[:, lay.wall].any()  # the target, the walls


def test_greedy_reach_of_a_trained_horde_from_its_start(trained):
    lay = gi.layout(ENV, 0)
    reach = gi.greedy_reach(trained, gi.goal_learner(trained, lay), lay, max_steps=100)
    assert reach[lay.start_dir, lay.start[1], lay.start[0]]
