"""The game's clock as parameters: frame_skip (one decision, k frames) and a real fps, on hand-made boards."""
import math

import numpy as np
import pytest

from envs.waterworld import GameParams, WaterWorldEnv
from envs.waterworld import core
from envs.waterworld.core import ACTION_RIGHT, DEAD_BOARD, PLAY_ON, WON, game_step


def decide(kp, player, creeps, action, rng):
    """core.decide without tracking the streams' positions (``seen`` is left untouched)."""
    return core.decide(kp, player, creeps, action, rng, creeps, False)

P = GameParams()


def board(player=(100.0, 100.0, 0.0, 0.0), creeps=None):
    """By default one far-away GOOD creep at rest in the corner."""
    if creeps is None:
        creeps = [(200.0, 200.0, 1 / math.sqrt(2), 1 / math.sqrt(2), 0.0, 0.0, 1.0)]
    return np.array(player, dtype=np.float64), np.array(creeps, dtype=np.float64)


def rng_whose_first_draw(pred):
    for seed in range(1000):
        if pred(np.random.default_rng(seed).random()):
            return np.random.default_rng(seed)
    raise AssertionError("no seed found")


@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_thrust_is_held_for_k_frames(k):
    kp = GameParams(frame_skip=k).kernel_params()
    player, creeps = board()
    reward, g, b, status, frames = decide(kp, player, creeps, ACTION_RIGHT, np.random.default_rng(0))
    assert (reward, g, b, status, frames) == (0.0, 0, 0, PLAY_ON, k)
    # k frames of thrust: v <- (v + v0) * 0.975 and x <- x + (v + v0) dt, each frame
    x, v = 100.0, 0.0
    for _ in range(k):
        v += P.v0
        x += v * P.dt
        v *= 0.975
    assert player[0] == pytest.approx(x, rel=1e-12) and player[2] == pytest.approx(v, rel=1e-12)
    assert player[1] == 100.0 and player[3] == 0.0


def test_a_win_ends_the_decision_at_its_frame_with_rewards_summed():
    # The only GOOD creep sits just right of the player: caught on frame 1, its replacement
    # drawn BAD (the generator's first draw >= 0.5), so frame 1 wins: +1 + 5, and frames 2, 3
    # are not played (the player moved one frame only).
    creeps = [(120.0, 100.0, 1.0, 0.0, 0.0, 0.0, 1.0),
              (200.0, 40.0, 1.0, 0.0, 0.0, 0.0, -1.0)]
    kp = GameParams(frame_skip=3).kernel_params()
    player, c = board(creeps=creeps)
    reward, g, b, status, frames = decide(kp, player, c, ACTION_RIGHT, rng_whose_first_draw(lambda u: u >= 0.5))
    assert (reward, g, b, status, frames) == (6.0, 1, 0, WON, 1)
    assert player[0] == pytest.approx(100.0 + P.v0 * P.dt, rel=1e-12)


def test_rewards_and_captures_of_the_frames_are_summed():
    # Creeps at rest: a BAD one caught on frame 1 (x 101 vs 112), a GOOD one on frame 3
    # (x 107 vs 129, not yet at 104 on frame 2); a seed whose replacements keep that trace.
    creeps = [(112.0, 100.0, 1.0, 0.0, 0.0, 0.0, -1.0),
              (129.0, 100.0, 1.0, 0.0, 0.0, 0.0, 1.0),
              (30.0, 200.0, 1.0, 0.0, 0.0, 0.0, 1.0)]
    kp1 = P.kernel_params()
    want = [(-1.0, 0, 1, PLAY_ON), (0.0, 0, 0, PLAY_ON), (1.0, 1, 0, PLAY_ON)]
    for seed in range(200):
        ref_player, ref_c = board(creeps=creeps)
        ref_rng = np.random.default_rng(seed)
        if [game_step(kp1, ref_player, ref_c, ACTION_RIGHT, ref_rng) for _ in range(3)] == want:
            break
    else:
        raise AssertionError("no seed gives the designed trace")
    player, c = board(creeps=creeps)
    rng = np.random.default_rng(seed)
    got = decide(GameParams(frame_skip=3).kernel_params(), player, c, ACTION_RIGHT, rng)
    assert got == (0.0, 1, 1, PLAY_ON, 3)
    assert np.array_equal(player, ref_player) and np.array_equal(c, ref_c)
    assert rng.random() == ref_rng.random()
    # Tracked, the same decision (same draws, same board): each slot as its stream sees the
    # decision end — the BAD creep where it was caught on frame 1 (not where its replacement
    # went), the GOOD one where frame 3 caught it, the third where it ended.
    player, c = board(creeps=creeps)
    seen = np.full((3, 3), np.nan)
    tracked = core.decide(GameParams(frame_skip=3).kernel_params(), player, c, ACTION_RIGHT,
                          np.random.default_rng(seed), seen, True)
    assert tracked == got and np.array_equal(c, ref_c)
    assert seen.tolist() == [[112.0, 100.0, 1.0], [129.0, 100.0, 1.0], [30.0, 200.0, 0.0]]


def test_a_dead_board_plays_no_frame():
    player, c = board(creeps=[(200.0, 200.0, 1.0, 0.0, 0.0, 0.0, -1.0)])
    before = player.copy()
    got = decide(GameParams(frame_skip=4).kernel_params(), player, c, ACTION_RIGHT, np.random.default_rng(0))
    assert got == (0.0, 0, 0, DEAD_BOARD, 0)
    assert np.array_equal(player, before)


def test_k_frames_equal_k_game_steps_on_random_boards():
    """decide == k game_steps until the first that is over, bit for bit, state and generator."""
    k = 3
    kp, kp1 = GameParams(frame_skip=k).kernel_params(), P.kernel_params()
    setup = np.random.default_rng(5)
    for trial in range(300):
        rng_a = np.random.default_rng(trial)
        player, c = np.zeros(4), np.zeros((8, 7))
        core.deal_board(kp1, player, c, rng_a)
        player[:2] = setup.uniform(0, 226, 2)
        rng_b = np.random.default_rng(trial)
        rng_b.bit_generator.state = rng_a.bit_generator.state
        p2, c2 = player.copy(), c.copy()
        a = int(setup.integers(4))
        got = decide(kp, player, c, a, rng_a)
        tot, g, b, n = 0.0, 0, 0, 0
        for _ in range(k):
            r, gg, bb, status = game_step(kp1, p2, c2, a, rng_b)
            if status == DEAD_BOARD:
                break
            tot, g, b, n = tot + r, g + gg, b + bb, n + 1
            if status != PLAY_ON:
                break
        assert got == (tot, g, b, status, n)
        assert np.array_equal(player, p2) and np.array_equal(c, c2)
        assert rng_a.random() == rng_b.random()


def test_frame_skip_1_is_game_step_bit_for_bit():
    """The default: one decision is one frame, today's game_step (same state, draws, reward)."""
    kp = P.kernel_params()
    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    pa, ca = np.zeros(4), np.zeros((8, 7))
    core.deal_board(kp, pa, ca, rng_a)
    pb, cb = np.zeros(4), np.zeros((8, 7))
    core.deal_board(kp, pb, cb, rng_b)
    acts = np.random.default_rng(4).integers(0, 4, 20_000)
    for a in acts:
        r, g, b, s, f = decide(kp, pa, ca, int(a), rng_a)
        assert (r, g, b, s) == game_step(kp, pb, cb, int(a), rng_b)
        assert f == (0 if s == DEAD_BOARD else 1)
        if s != PLAY_ON:
            core.deal_board(kp, pa, ca, rng_a)
            core.deal_board(kp, pb, cb, rng_b)
    assert np.array_equal(pa, pb) and np.array_equal(ca, cb)


def test_fps_is_a_real_number_and_its_default_is_todays():
    assert GameParams(fps=41.667).dt == 1 / 41.667
    assert GameParams(fps=50.0).kernel_params().tobytes() == GameParams().kernel_params().tobytes()
    assert GameParams().dt == 0.02 and GameParams().decision_seconds == 0.02
    assert GameParams(fps=25, frame_skip=3).decision_seconds == pytest.approx(0.12)
    # dt moves the player by v * dt per frame
    player, c = board()
    core.move_player(GameParams(fps=41.667).kernel_params(), player, ACTION_RIGHT)
    assert player[0] == 100.0 + P.v0 / 41.667


@pytest.mark.parametrize("kwargs, words", [
    (dict(frame_skip=0), "frame_skip must be in \\[1, 1000\\], got 0"),
    (dict(frame_skip=1.5), "frame_skip must be an integer"),
    (dict(fps=0), "fps must be a number in \\(0, 10000\\].*got 0"),
    (dict(fps=-25.0), "fps must be a number in"),
    (dict(fps=float("inf")), "fps must be a finite number"),
])
def test_bad_clock_values_are_refused(kwargs, words):
    with pytest.raises(ValueError, match=words):
        GameParams(**kwargs)
    with pytest.raises(ValueError, match=words):
        WaterWorldEnv(**kwargs)


def test_gymnasium_env_takes_frame_skip_and_reports_frames():
    env = WaterWorldEnv(frame_skip=3)
    assert env.params.frame_skip == 3
    env.reset(seed=0)
    ref = WaterWorldEnv()
    ref.reset(seed=0)
    frames = []
    for t in range(300):
        a = t % 4
        obs, r, _, _, info = env.step(a)
        tot = 0.0
        for _ in range(info["frames"] or 1):  # the same thrust, frame by frame
            o, rr, _, _, ii = ref.step(a)
            tot += rr
        assert r == tot and np.array_equal(obs, o)
        frames.append(info["frames"])
    assert set(frames) <= {0, 1, 2, 3} and frames.count(3) > 250
    e = WaterWorldEnv()
    e.reset(seed=1)
    assert e.step(0)[4]["frames"] == 1
