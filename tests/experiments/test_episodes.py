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


@pytest.mark.parametrize("view", ["flat", "full"])
def test_ppos_observation_is_declared_float32_and_holds_the_flat_wrappers_values(view):
    """FlatObsWrapper declares uint8; PPO's rollout buffer (SB3 >= 2.7.1) stores the declared dtype,
    so the normalised observations must arrive in a float box (experiments.jobs.nav_sb3)."""
    import gymnasium as gym
    from minigrid.wrappers import FlatObsWrapper, FullyObsWrapper

    from experiments.jobs.nav_sb3 import make_minigrid

    _, env = make_minigrid("MiniGrid-Empty-Random-5x5-v0", view)
    bare = gym.make("MiniGrid-Empty-Random-5x5-v0")
    bare = FlatObsWrapper(FullyObsWrapper(bare) if view == "full" else bare)
    assert bare.observation_space.dtype == np.uint8
    assert env.observation_space.dtype == np.float32
    assert env.observation_space.shape == bare.observation_space.shape
    obs, ref = env.reset(seed=5)[0], bare.reset(seed=5)[0]
    for _ in range(6):
        assert obs.dtype == np.float32 and np.array_equal(obs, ref.astype(np.float32))
        obs, ref = env.step(2)[0], bare.step(2)[0]


def test_ppo_learns_from_the_normalised_observations_it_acted_on(monkeypatch):
    """What PPO's update reads is the normalised observation (floats in [-10, 10]), not its
    uint8 wrap-round: the cause of PPO's decline below random before the float32 declaration."""
    pytest.importorskip("stable_baselines3", reason=SB3_REASON)
    import stable_baselines3 as sb3

    from experiments.jobs.nav_sb3 import run

    seen = []
    train = sb3.PPO.train

    def spy(self):
        seen.append(self.rollout_buffer.observations.copy())
        return train(self)

    monkeypatch.setattr(sb3.PPO, "train", spy)
    run("MiniGrid-Empty-Random-5x5-v0", "flat", 2048, seed=2, eval_episodes=0)  # 2 rollouts
    assert seen, "PPO never updated"
    b = seen[0]
    assert b.dtype == np.float32
    assert b.min() < 0 and b.max() <= 10.0 and b.min() >= -10.0


def _digest(r):
    """Everything a PPO run's file would hold of its learning: the episodes and the evaluation."""
    return ([v.tolist() for v in r.episodes.arrays().values()]
            + [v.tolist() for v in r.evaluation.arrays().values()] + [r.tail])


def test_a_ppo_run_stopped_part_way_resumes_from_its_snapshot_bit_for_bit(monkeypatch, tmp_path):
    """A run killed between two rollouts (here: in its second update) and started again with
    the same snapshot file ends exactly as the uninterrupted run; writing snapshots changes
    nothing; a snapshot of another run is refused. And no run leaves SB3's empty log
    directory (``<tempdir>/SB3-<date>``) behind."""
    pytest.importorskip("stable_baselines3", reason=SB3_REASON)
    import tempfile

    import stable_baselines3 as sb3

    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))

    from experiments.jobs.nav_sb3 import run

    env, steps = "MiniGrid-Empty-Random-5x5-v0", 3072  # 3 rollouts of 8 x 128 steps
    ref = run(env, "full", steps, seed=4, eval_episodes=5)
    snap = tmp_path / "run_0.snapshot.pkl"
    assert _digest(run(env, "full", steps, seed=4, eval_episodes=5, snapshot=snap,
                       snapshot_seconds=0)) == _digest(ref)
    snap.unlink()

    train, calls = sb3.PPO.train, []

    def dies_in_its_second_update(self):
        calls.append(self.num_timesteps)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return train(self)

    monkeypatch.setattr(sb3.PPO, "train", dies_in_its_second_update)
    with pytest.raises(KeyboardInterrupt):
        run(env, "full", steps, seed=4, eval_episodes=5, snapshot=snap, snapshot_seconds=0)
    assert snap.is_file()  # written before the second rollout, after the first update
    monkeypatch.setattr(sb3.PPO, "train", train)
    resumed = run(env, "full", steps, seed=4, eval_episodes=5, snapshot=snap, snapshot_seconds=0)
    assert _digest(resumed) == _digest(ref) and len(ref.episodes) > 5
    with pytest.raises(ValueError, match="snapshot of another run"):
        run(env, "flat", steps, seed=4, eval_episodes=5, snapshot=snap)
    snap.write_bytes(b"not a pickle")
    with pytest.raises(ValueError, match="not a readable PPO snapshot"):
        run(env, "full", steps, seed=4, eval_episodes=5, snapshot=snap)
    with pytest.raises(ValueError, match="snapshot_seconds"):
        run(env, "full", steps, seed=4, snapshot=snap, snapshot_seconds=-1)
    assert not list((tmp_path / "tmp").iterdir())  # SB3's logger made no directory
