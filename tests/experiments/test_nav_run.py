"""The navigation job (experiments.jobs.nav_run): horde run minigrid-empty5 through batch.dispatch."""
import json
import sys
from dataclasses import replace

import numpy as np
import pytest

from experiments.cli import main
from experiments.episodes import load_episodes
from experiments.jobs.nav_run import SB3_VIEWS, run
from experiments.seeds import run_seed


def test_nav_preset_runs_resumes_and_records_every_episode(ray_session, tmp_path, capsys):
    out = tmp_path / "e5"
    args = ["run", "minigrid-empty5", "--runs", "2", "--steps", "1500", "--out", str(out),
            "--no-progress", "--workers", "2", "--agents", "N5h4,random"]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "4 runs done, 0 already on disk, 0 failed" in text and text.count(" 2 runs;") == 2
    meta = json.loads((out / "nav.json").read_text())
    assert meta["env"] == "MiniGrid-Empty-Random-5x5-v0" and meta["agents"] == ["N5h4", "random"]
    for agent in ("N5h4", "random"):
        for i in range(2):
            d = load_episodes(out / agent / f"run_{i}.npz")
            assert d["seed"] == run_seed(0, agent, i) and d["steps"] == 1500
            assert int(d["episode_length"].sum()) + d["tail"] == 1500
            assert np.array_equal(np.cumsum(d["episode_length"]), d["episode_end"])
            assert d["eval_success"].size == 20
            # a run file is the plain run with its seed, whichever worker wrote it
            r = run("MiniGrid-Empty-Random-5x5-v0", "envs.minigrid:MiniGridAdapter", agent, 1500,
                    d["seed"], 20)
            assert np.array_equal(np.asarray(r.episodes.ret), d["episode_return"])
    assert main(args) == 0
    assert "0 runs done, 4 already on disk" in capsys.readouterr().out


def test_nav_preset_refuses_what_it_cannot_run(tmp_path, capsys):
    base = ["run", "minigrid-empty5", "--out", str(tmp_path / "x"), "--no-progress"]
    assert main(base + ["--agents", "N5v3"]) == 2
    assert "no velocity" in capsys.readouterr().err
    assert main(base + ["--set", "alpha=0.2"]) == 2
    assert "--set" in capsys.readouterr().err


@pytest.mark.parametrize("preset", ["minigrid-empty5", "minigrid-empty16", "minigrid-fourrooms"])
def test_every_nav_preset_plays(preset):
    from experiments.config import NAV_PRESETS
    from experiments.jobs.nav_run import check

    cfg = NAV_PRESETS[preset]
    assert {"random", "oracle", "ppo", "ppo-full"} <= set(cfg.agents)
    ours = tuple(a for a in cfg.agents if a not in SB3_VIEWS)  # PPO: the tests below
    check(replace(cfg, agents=ours))
    for agent in ours:
        r = run(cfg.env, cfg.adapter, agent, 300, 1, 1)
        assert sum(r.episodes.length) + r.tail == 300 and len(r.evaluation) == 1


def test_ppo_agents_without_the_extra_are_refused_before_ray(tmp_path, monkeypatch, capsys):
    from experiments.jobs import batch

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # as if not installed
    monkeypatch.setattr(batch, "init_ray", lambda *a, **k: pytest.fail("Ray started"))
    out = tmp_path / "x"
    assert main(["run", "minigrid-empty5", "--agents", "N5h4,ppo-full", "--out", str(out),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "'ppo-full' needs Stable-Baselines3" in err and 'pip install -e ".[baselines]"' in err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_ppo_budget_must_fill_its_eight_copies(tmp_path, capsys):
    assert main(["run", "minigrid-empty5", "--agents", "ppo", "--steps", "1001", "--out",
                 str(tmp_path / "x"), "--no-progress"]) == 2
    assert "steps=1001: agent 'ppo' needs a multiple of 8" in capsys.readouterr().err


def test_random_of_nav_sb3_is_the_presets_random_agent():
    from experiments.jobs.nav_sb3 import random_run

    a = random_run("MiniGrid-Empty-Random-5x5-v0", 800, 11, eval_episodes=2)
    b = run("MiniGrid-Empty-Random-5x5-v0", "envs.minigrid:MiniGridAdapter", "random", 800, 11, 2)
    assert a.episodes.end == b.episodes.end and a.episodes.ret == b.episodes.ret
    assert a.evaluation.ret == b.evaluation.ret and len(a.episodes) > 3


def test_checkpoint_saves_the_trained_horde_and_nothing_for_random(ray_session, tmp_path):
    from horde.checkpoint import load

    out = tmp_path / "ck"
    assert main(["run", "minigrid-empty5", "--agents", "N5h4,random", "--runs", "1", "--steps",
                 "700", "--out", str(out), "--no-progress", "--workers", "1", "--checkpoint"]) == 0
    d = load_episodes(out / "N5h4" / "run_0.npz")
    saved = load(out / "N5h4" / "run_0.agent.npz")
    again = run("MiniGrid-Empty-Random-5x5-v0", "envs.minigrid:MiniGridAdapter", "N5h4", 700,
                d["seed"], 20, keep_agent=True)
    assert np.array_equal(saved.q, again.agent.agent.q) and saved.q.max() > 0
    assert not (out / "random" / "run_0.agent.npz").exists()
    # resuming with --checkpoint: everything is there, nothing runs again
    assert main(["run", "minigrid-empty5", "--agents", "N5h4,random", "--runs", "1", "--steps",
                 "700", "--out", str(out), "--no-progress", "--workers", "1", "--checkpoint"]) == 0


SB3_REASON = "Stable-Baselines3 is the optional extra: pip install -e '.[baselines]'"


def test_ppo_agents_run_through_the_preset(ray_session, tmp_path):
    pytest.importorskip("stable_baselines3", reason=SB3_REASON)
    from experiments.jobs import nav_sb3

    out = tmp_path / "ppo"
    assert main(["run", "minigrid-empty5", "--agents", "ppo,ppo-full", "--runs", "1", "--steps",
                 "1024", "--out", str(out), "--no-progress", "--workers", "1"]) == 0
    for agent, view in (("ppo", "flat"), ("ppo-full", "full")):
        d = load_episodes(out / agent / "run_0.npz")
        assert d["seed"] == run_seed(0, agent, 0) and d["steps"] == 1024
        assert int(d["episode_length"].sum()) + d["tail"] == 1024 and d["eval_success"].size == 20
        # the run file is nav_sb3's run with the run's seed (the view the agent names)
        r = nav_sb3.run("MiniGrid-Empty-Random-5x5-v0", view, 1024, d["seed"], eval_episodes=20)
        assert np.array_equal(np.asarray(r.episodes.end), d["episode_end"])
        assert not (out / agent / "run_0.snapshot.pkl").exists()  # removed with the run file


def test_oracle_plays_a_shortest_path_every_episode_and_learns_nothing():
    """The ceiling (ShortestPathPolicy): every episode succeeds in the planner's number of steps."""
    import gymnasium as gym

    from envs.minigrid import MiniGridAdapter
    from experiments.jobs.nav_run import is_horde, make_policy

    from experiments.jobs.nav_run import EVAL_SEED_OFFSET

    for env_id, steps in (("MiniGrid-Empty-Random-5x5-v0", 600), ("MiniGrid-FourRooms-v0", 400)):
        r = run(env_id, "envs.minigrid:MiniGridAdapter", "oracle", steps, 3, eval_episodes=8)
        e, ev = r.episodes.arrays(), r.evaluation.arrays()
        assert e["success"].all() and len(r.evaluation) == 8 and ev["success"].all()
        # the same episodes replayed, training's and the evaluation's (its own env and seed):
        # each one's length is the planner's from its start
        for seed, lengths in ((3, e["length"]), (3 + EVAL_SEED_OFFSET, ev["length"])):
            env = gym.make(env_id)
            env.reset(seed=seed)
            for length in lengths:
                plan = MiniGridAdapter(env).shortest_path()
                assert len(plan) == length, (env_id, seed)
                for a in plan:
                    env.step(a)
                env.reset()
        max_steps = gym.make(env_id).unwrapped.max_steps
        assert np.allclose(e["return"], 1 - 0.9 * e["length"] / max_steps)
    assert not is_horde("oracle")

    class Blind:
        pass

    with pytest.raises(ValueError, match="agent 'oracle' needs an adapter that can plan"):
        make_policy("oracle", Blind(), 0)
