"""The navigation job (experiments.jobs.nav_run): horde run minigrid-empty5 through batch.dispatch."""
import json

import numpy as np
import pytest

from experiments.cli import main
from experiments.episodes import load_episodes
from experiments.jobs.nav_run import run
from experiments.seeds import run_seed


def test_nav_preset_runs_resumes_and_records_every_episode(ray_session, tmp_path, capsys):
    out = tmp_path / "e5"
    args = ["run", "minigrid-empty5", "--runs", "2", "--steps", "1500", "--out", str(out),
            "--no-progress", "--workers", "2"]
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
    check(cfg)
    for agent in cfg.agents:
        r = run(cfg.env, cfg.adapter, agent, 300, 1, 1)
        assert sum(r.episodes.length) + r.tail == 300 and len(r.evaluation) == 1
