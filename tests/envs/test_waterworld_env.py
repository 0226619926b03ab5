"""The Gymnasium door: API conformance, seeding, info, modes, rendering, bad input, fidelity."""
import warnings

import gymnasium
import numpy as np
import pytest

import envs  # noqa: F401  (registers horde/WaterWorld-v0)
from envs.waterworld import GameParams, WaterWorldEnv, WaterWorldState, fidelity


def test_passes_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("horde/WaterWorld-v0")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_registered_with_keywords():
    env = gymnasium.make("horde/WaterWorld-v0", width=256, height=256, num_creeps=5, fps=30,
                         render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    assert obs.shape == (4 + 3 * 5,) and obs.dtype == np.float64
    assert env.unwrapped.params == GameParams(width=256, height=256, num_creeps=5, fps=30)
    assert env.render().shape == (256, 256, 3)
    assert env.action_space == gymnasium.spaces.Discrete(4)
    assert gymnasium.make("horde/WaterWorld-v0", noop=True).action_space.n == 5


def trajectory(seed, steps=10_000):
    env = WaterWorldEnv()
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed + 1000)
    out = [obs]
    rewards = []
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(int(rng.integers(4)))
        out.append(obs)
        rewards.append(r)
    return np.array(out), np.array(rewards)


def test_same_seed_same_10000_step_trajectory_and_different_seeds_differ():
    a, ra = trajectory(7)
    b, rb = trajectory(7)
    c, _ = trajectory(8)
    assert np.array_equal(a, b) and np.array_equal(ra, rb)
    assert not np.array_equal(a[:, 4:], c[:, 4:])
    assert np.abs(ra).sum() > 0  # captures happened: the test exercises the whole game


def test_observations_stay_inside_the_space():
    env = WaterWorldEnv()
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    for i in range(5000):
        obs, *_ = env.step(2 if (i // 300) % 2 else 1)  # long thrusts: top speed and walls
        assert env.observation_space.contains(obs), obs[:4]


def test_info_counts_and_continuing_board_reset():
    env = WaterWorldEnv()
    env.reset(seed=0)
    # Leave one GOOD creep, right on the player (which a right thrust from v = -v0 keeps
    # still), and make its replacement BAD by trying seeds.
    for seed in range(100):
        env.reset(seed=seed)
        st = env.get_state()
        st.player[:] = (100.0, 100.0, -env.params.v0, 0.0)
        st.creeps[:, 6] = -1.0
        st.creeps[:, 0:2] = (30.0, 200.0)
        st.creeps[0, :] = (100.0, 100.0, 0.0, 1.0, 0.0, 0.0, 1.0)
        st.creeps[1, :] = (104.0, 96.0, 0.0, 1.0, 0.0, 0.0, -1.0)
        env.set_state(st)
        obs, reward, term, trunc, info = env.step(2)
        if info["board_reset"]:
            break
    assert reward == 1.0 - 1.0 + 5.0 and not term and not trunc
    assert info["captured_good"] == 1 and info["captured_bad"] == 1
    assert info["transition"] is True
    assert np.array_equal(info["player_before_reset"], [100.0, 100.0, 0.0, 0.0])  # x, y, vx, vy
    assert tuple(obs[:4]) == (125.0, 125.0, 0.0, 0.0)  # the fresh board
    assert env.get_state().resets == 1


def test_episodic_mode_terminates_when_no_good_creep_is_left():
    env = WaterWorldEnv(ending="episodic")
    env.reset(seed=0)
    st = env.get_state()
    st.creeps[:, 6] = -1.0  # a board without GOOD creeps: over at once
    env.set_state(st)
    obs, reward, term, trunc, info = env.step(0)
    assert term and reward == 0.0 and not info["transition"]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


def test_continuing_mode_deals_again_after_a_dead_board():
    env = WaterWorldEnv()
    env.reset(seed=0)
    st = env.get_state()
    st.creeps[:, 6] = -1.0
    env.set_state(st)
    obs, reward, term, trunc, info = env.step(0)
    assert not term and reward == 0.0 and info["board_reset"] and not info["transition"]
    assert not np.array_equal(env.get_state().creeps, st.creeps)


def test_state_save_restore_compare(tmp_path):
    env = WaterWorldEnv()
    env.reset(seed=3)
    for _ in range(50):
        env.step(1)
    saved = env.get_state()
    saved.save(tmp_path / "board.npz")
    loaded = WaterWorldState.load(tmp_path / "board.npz")
    assert loaded == saved
    obs1 = [env.step(a)[0] for a in (0, 1, 2, 3)]
    env.set_state(loaded)
    assert env.get_state() == saved
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(Exception):
        WaterWorldState.load(tmp_path / "junk.npz")
    del obs1


def test_rgb_array_render_and_grid_overlay():
    env = WaterWorldEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (250, 250, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) >= 3  # background, player, creeps
    gridded = WaterWorldEnv(render_mode="rgb_array", grid=5)
    gridded.reset(seed=0)
    g = gridded.render()
    assert (g != frame).any()
    # 6 vertical grid lines at multiples of (W - 2r) / 5 = 45.2 px
    col = int(round(2 * 226 / 5))
    assert (g[:, col] != 255).any()


def test_human_render_runs_headless():
    import matplotlib

    matplotlib.use("Agg")
    env = WaterWorldEnv(render_mode="human")
    env.reset(seed=0)
    env.step(0)
    assert env._view._fig is not None  # a window was opened for the frames
    import pickle

    clone = pickle.loads(pickle.dumps(env))  # the window is not part of the state
    assert clone._view._fig is None and clone.get_state() == env.get_state()
    env.close()
    assert env._view._fig is None


@pytest.mark.parametrize("kwargs, name", [
    (dict(width=-1), "width"), (dict(num_creeps=0), "num_creeps"), (dict(fps=0), "fps"),
    (dict(height=10**6), "height"), (dict(reward_good=float("nan")), "reward_good"),
    (dict(ending="sometimes"), "ending"), (dict(render_mode="ascii"), "render_mode"),
    (dict(grid=0), "grid"),
])
def test_bad_parameters_are_named(kwargs, name):
    with pytest.raises(ValueError, match=name):
        WaterWorldEnv(**kwargs)


def test_bad_action_is_refused_with_the_valid_range():
    env = WaterWorldEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"\[0, 3\].*7"):
        env.step(7)
    with pytest.raises(ValueError):
        env.step(4)  # NOOP only exists with noop=True
    env5 = WaterWorldEnv(noop=True)
    env5.reset(seed=0)
    env5.step(4)


# PLE's own counts per 10,000 random-thrust steps, mean and standard error over its runs, at two
# settings (envs.waterworld.fidelity.PLE_RANDOM_THRUSTS; how they were recorded: docs/waterworld-rules.md).
# Our game runs the same protocol (independent runs, each a fresh board played 10,000 steps) and each
# count must lie within 3 combined standard errors (both samples' s.e. in quadrature) of PLE's.
FIDELITY_Z = 3.0


def _fidelity_z(width, fps, runs, seed):
    reference = fidelity.reference_for(width, fps)
    params = GameParams(width=width, height=width, num_creeps=8, fps=fps)
    return fidelity.z_scores(reference, fidelity.random_thrust_counts(params, runs, seed))


def test_statistical_fidelity_to_ple_under_random_thrusts():
    z = _fidelity_z(256, 30, runs=50, seed=20211)  # 500,000 steps
    assert all(abs(v) < FIDELITY_Z for v in z.values()), z


def test_statistical_fidelity_to_ple_at_the_papers_setting():
    z = _fidelity_z(250, 50, runs=100, seed=20212)  # 250 x 250 at 50 fps: 1,000,000 steps
    assert all(abs(v) < FIDELITY_Z for v in z.values()), z


def test_fidelity_check_tells_the_two_settings_apart():
    # The check has power: the paper's setting measured against PLE's 256 x 256 / 30 fps counts fails it.
    params = GameParams()  # 250 x 250, 50 fps
    z = fidelity.z_scores(fidelity.reference_for(256, 30), fidelity.random_thrust_counts(params, 50, seed=20213))
    assert abs(z["good"]) > FIDELITY_Z and abs(z["bad"]) > FIDELITY_Z, z


def test_fidelity_refuses_an_unrecorded_setting_and_too_few_runs():
    with pytest.raises(ValueError, match=r"no PLE reference for 300 x 300 at 50 fps; recorded: 256 x 256 at 30"):
        fidelity.reference_for(300, 50)
    with pytest.raises(ValueError, match=r"runs=1: need an int >= 2"):
        fidelity.random_thrust_counts(GameParams(), 1)
