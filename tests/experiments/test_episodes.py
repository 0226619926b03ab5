"""Episodic results on disk (experiments.episodes) and the MiniGrid baselines that write them."""
import numpy as np
import pytest

from experiments.episodes import (EpisodeLog, EpisodicResult, episodes_complete, load_episodes,
                                  window_rates, write_episodes)

SB3_REASON = "the baselines extra (pip install -e '.[baselines]') is not installed"


def _result(steps=25):
    log = EpisodeLog()
    log.add(4, 0.9, 4, True)
    log.add(14, 0.0, 10, False)
    log.add(20, 0.5, 6, True)
    return EpisodicResult(steps=steps, episodes=log, tail=steps - 20, seconds=1.0, cpu_seconds=0.5)


def test_write_load_round_trip_and_completeness(tmp_path):
    write_episodes(tmp_path, "N5h4", 0, _result(), seed=7)
    d = load_episodes(tmp_path / "N5h4" / "run_0.npz")
    assert d["episode_end"].tolist() == [4, 14, 20] and d["episode_length"].tolist() == [4, 10, 6]
    assert d["episode_success"].tolist() == [True, False, True] and d["tail"] == 5
    assert d["steps"] == 25 and d["seed"] == 7 and d["kind"] == "episodic"
    assert d["eval_return"].shape == (0,)
    assert episodes_complete(tmp_path, "N5h4", 0, 25)
    assert not episodes_complete(tmp_path, "N5h4", 0, 30)  # another budget
    assert not episodes_complete(tmp_path, "N5h4", 1, 25)  # absent


def test_a_result_must_account_for_every_step():
    with pytest.raises(ValueError, match="budget"):
        _result().__class__(steps=25, episodes=_result().episodes, tail=0, seconds=0.0)


def test_window_rates_bin_episodes_by_the_step_they_end_in():
    d = {"steps": 25, "episode_end": np.array([4, 14, 20]), "episode_success": np.array([1, 0, 1]),
         "episode_return": np.array([0.9, 0.0, 0.5])}
    succ, ret, n = window_rates(d, window=10)
    assert n.tolist() == [1, 2, 0]
    assert succ[:2].tolist() == [1.0, 0.5] and np.isnan(succ[2])
    assert ret[:2].tolist() == [0.9, 0.25]


def test_random_policy_records_every_step():
    from experiments.jobs.nav_sb3 import random_run

    r = random_run("MiniGrid-Empty-Random-5x5-v0", 600, seed=3)
    e = r.episodes.arrays()
    assert e["length"].sum() + r.tail == 600 and len(e["end"]) > 2
    assert (np.diff(e["end"]) == e["length"][1:]).all()  # one env: ends are the running sum
    # MiniGrid pays 1 - 0.9 t / max_steps on success, nothing otherwise
    assert np.allclose(e["return"][e["success"]], 1 - 0.9 * e["length"][e["success"]] / 100)
    assert (e["return"][~e["success"]] == 0).all()
    assert random_run("MiniGrid-Empty-Random-5x5-v0", 600, seed=3).episodes.end == r.episodes.end


@pytest.mark.parametrize("view", ["flat", "full"])
def test_ppo_with_rl_zoo_settings_plays_exactly_its_budget(view):
    pytest.importorskip("stable_baselines3", reason=SB3_REASON)
    from experiments.jobs.nav_sb3 import run

    r = run("MiniGrid-Empty-Random-5x5-v0", view, 1024, seed=2, eval_episodes=3)
    e = r.episodes.arrays()
    assert e["length"].sum() + r.tail == 1024 and len(r.evaluation) == 3
    assert e["end"].max() <= 1024 and (np.diff(e["end"]) > 0).all()
    with pytest.raises(ValueError, match="multiple of n_envs"):
        run("MiniGrid-Empty-Random-5x5-v0", view, 1001, seed=2)
