"""One or more tests per rule of docs/waterworld-rules.md, on the compiled kernels themselves."""
import math

import numpy as np
import pytest

from envs.waterworld import GameParams, WaterWorldState
from envs.waterworld import core
from envs.waterworld.core import (ACTION_DOWN, ACTION_LEFT, ACTION_NOOP, ACTION_RIGHT, ACTION_UP,
                                  CDX, CDY, CJITTER, CKIND, CSPEED, CX, CY, DEAD_BOARD, PLAY_ON,
                                  WON, game_step)

P = GameParams()  # 250 x 250, r = 12, v0 = 62.5, dt = 0.02
KP = P.kernel_params()
R = P.radius
XMAX = P.width - 2 * R  # 226


def board(player=(100.0, 100.0, 0.0, 0.0), creeps=None):
    """A hand-made state: by default one far-away GOOD creep at rest in the corner."""
    if creeps is None:
        creeps = [(200.0, 200.0, 1 / math.sqrt(2), 1 / math.sqrt(2), 0.0, 0.0, 1.0)]
    return np.array(player, dtype=np.float64), np.array(creeps, dtype=np.float64)


def rng_whose_first_draw(pred):
    """A generator whose next uniform draw satisfies pred (to steer a replacement's kind)."""
    for seed in range(1000):
        if pred(np.random.default_rng(seed).random()):
            return np.random.default_rng(seed)
    raise AssertionError("no seed found")


def test_constants_of_the_papers_setting():
    assert (P.width, P.height, P.num_creeps, P.fps) == (250, 250, 8, 50)
    assert R == round(0.047 * 250) == 12
    assert P.v0 == 62.5 and P.dt == 0.02
    assert GameParams(width=256).radius == 12
    assert P.num_actions == 4 and GameParams(noop=True).num_actions == 5
    assert (P.reward_good, P.reward_bad, P.reward_win) == (1.0, -1.0, 5.0)


# -- player -------------------------------------------------------------------------
def test_thrust_directions():
    for action, (ex, ey) in {ACTION_UP: (0, -1), ACTION_LEFT: (-1, 0), ACTION_RIGHT: (1, 0),
                             ACTION_DOWN: (0, 1), ACTION_NOOP: (0, 0)}.items():
        player, _ = board()
        core.move_player(KP, player, action)
        assert player[0] == pytest.approx(100.0 + ex * P.v0 * P.dt)
        assert player[1] == pytest.approx(100.0 + ey * P.v0 * P.dt)
        assert player[2] == pytest.approx(ex * P.v0 * 0.975)
        assert player[3] == pytest.approx(ey * P.v0 * 0.975)


def test_velocity_decays_by_0975_per_step_away_from_walls():
    player, _ = board(player=(100.0, 100.0, 30.0, -20.0))
    for k in range(1, 6):
        core.move_player(KP, player, ACTION_NOOP)
        assert player[2] == pytest.approx(30.0 * 0.975 ** k, rel=1e-12)
        assert player[3] == pytest.approx(-20.0 * 0.975 ** k, rel=1e-12)


def test_right_wall_uses_greater_or_equal():
    # new x lands exactly on W - 2r: x's test is `>=`, so it clamps and stops.
    player, _ = board(player=(XMAX - 1.25, 100.0, 0.0, 0.0))
    core.move_player(KP, player, ACTION_RIGHT)  # v = 62.5, dx = 1.25 exactly
    assert player[0] == XMAX and player[2] == 0.0


def test_bottom_wall_uses_strict_greater():
    # the same landing on H - 2r in y: y's test is a strict `>`, so no clamp, v decays.
    player, _ = board(player=(100.0, XMAX - 1.25, 0.0, 0.0))
    core.move_player(KP, player, ACTION_DOWN)
    assert player[1] == XMAX and player[3] == 62.5 * 0.975


def test_walls_clamp_and_stop_beyond():
    player, _ = board(player=(XMAX - 1.0, XMAX - 1.0, 0.0, 0.0))
    core.move_player(KP, player, ACTION_RIGHT)
    core.move_player(KP, player, ACTION_DOWN)
    assert player[0] == XMAX and player[1] == XMAX and player[3] == 0.0
    player, _ = board(player=(1.0, 1.0, 0.0, 0.0))
    core.move_player(KP, player, ACTION_LEFT)
    core.move_player(KP, player, ACTION_UP)
    assert tuple(player) == (0.0, 0.0, 0.0, 0.0)


def test_left_wall_landing_on_zero_is_not_a_hit():
    player, _ = board(player=(1.25, 1.25, 0.0, 0.0))
    core.move_player(KP, player, ACTION_LEFT)
    assert player[0] == 0.0 and player[2] == -62.5 * 0.975  # `< 0` is strict on both axes


# -- creeps -------------------------------------------------------------------------
def test_creep_moves_along_its_direction():
    _, creeps = board(creeps=[(100.0, 100.0, 0.6, 0.8, 50.0, 0.3, 1.0)])
    core.move_creeps(KP, creeps)
    assert creeps[0, CX] == pytest.approx(100.0 + 0.6 * 50.0 * 0.02)
    assert creeps[0, CY] == pytest.approx(100.0 + 0.8 * 50.0 * 0.02)
    assert (creeps[0, CDX], creeps[0, CDY]) == (0.6, 0.8)


def test_creep_bounces_with_jitter_kick_then_renormalises():
    j = 0.5
    s = 1 / math.sqrt(2)
    _, creeps = board(creeps=[(P.width - R - 0.1, 100.0, s, s, 50.0, j, 1.0)])
    core.move_creeps(KP, creeps)
    assert creeps[0, CX] == P.width - R  # clamped to W - r
    ux, uy = -s * (1 + 0.5 * j), s
    n = math.hypot(ux, uy)
    assert creeps[0, CDX] == pytest.approx(ux / n) and creeps[0, CDY] == pytest.approx(uy / n)
    assert math.hypot(creeps[0, CDX], creeps[0, CDY]) == pytest.approx(1.0)


def test_creep_lower_wall_test_is_inclusive():
    # pos + d <= r bounces (PLE's `<=`), so landing exactly on r counts as a hit.
    _, creeps = board(creeps=[(100.0, R + 1.0, 0.0, -1.0, 50.0, 0.0, 1.0)])
    core.move_creeps(KP, creeps)  # d = -1.0: lands on r exactly
    assert creeps[0, CY] == R and creeps[0, CDY] == 1.0


def test_spawn_ranges_kinds_and_speeds():
    rng = np.random.default_rng(3)
    player, creeps = board(creeps=np.zeros((2000, 7)))
    for i in range(creeps.shape[0]):
        core.spawn_creep(KP, player, creeps, i, rng)
    lo, hi = 1.5 * R, P.height - 1.5 * R
    assert creeps[:, CX].min() >= lo and creeps[:, CX].max() <= hi
    assert creeps[:, CY].min() >= lo and creeps[:, CY].max() <= hi
    assert set(np.unique(creeps[:, CKIND])) == {-1.0, 1.0}
    assert abs((creeps[:, CKIND] > 0).mean() - 0.5) < 0.05
    assert np.allclose(np.abs(creeps[:, CDX]), 1 / math.sqrt(2))
    assert np.allclose(np.abs(creeps[:, CDY]), 1 / math.sqrt(2))
    assert creeps[:, CSPEED].min() >= 0 and creeps[:, CSPEED].max() < P.v0
    assert creeps[:, CJITTER].min() >= 0 and creeps[:, CJITTER].max() < 1


def test_spawn_uses_the_height_for_x_too():
    # PLE quirk: both coordinates are drawn in [1.5r, H - 1.5r], whatever W.
    p = GameParams(width=400, height=100)
    kp = p.kernel_params()
    rng = np.random.default_rng(0)
    player, creeps = np.zeros(4), np.zeros((500, 7))
    for i in range(500):
        core.spawn_creep(kp, player, creeps, i, rng)
    r = p.radius
    assert creeps[:, CX].max() <= p.height - 1.5 * r


# -- capture --------------------------------------------------------------------------
def test_round_half_away_from_zero():
    vals = [0.5, 1.5, 2.5, -0.5, -2.5, 2.49999, 100.5]
    assert [core.round_half_away(v) for v in vals] == [1, 2, 3, -1, -3, 2, 101]


@pytest.mark.parametrize("px, cx, caught", [
    (100.0, 123.0, True),     # |100 - 123| = 23 < 24
    (100.0, 124.0, False),    # 24 is not < 2r
    (100.49, 123.49, True),   # rounds to 100 and 123
    (100.0, 123.5, False),    # 123.5 rounds up to 124
    (100.5, 124.49, True),    # 101 vs 124: 23
    (100.0, 76.5, True),      # 77: 23 (half rounds away from zero)
    (100.0, 76.49, False),    # 76: 24
])
def test_capture_boxes_use_rounded_centres(px, cx, caught):
    # The player sits still (v = -v0 then a right thrust cancels it exactly).
    player, creeps = board(player=(px, 100.0, -P.v0, 0.0),
                           creeps=[(cx, 100.0, 0.0, 1.0, 0.0, 0.0, 1.0),
                                   (30.0, 200.0, 0.0, 1.0, 0.0, 0.0, 1.0)])
    reward, g, b, status = game_step(KP, player, creeps, ACTION_RIGHT, np.random.default_rng(0))
    assert player[0] == px
    assert (g == 1) == caught and b == 0
    assert reward == (1.0 if caught else 0.0)


def test_capture_pays_by_kind_and_replaces_the_creep():
    player, creeps = board(player=(100.0, 100.0, -P.v0, 0.0),
                           creeps=[(105.0, 100.0, 0.0, 1.0, 0.0, 0.0, -1.0),
                                   (95.0, 95.0, 0.0, 1.0, 0.0, 0.0, 1.0),
                                   (30.0, 200.0, 0.0, 1.0, 0.0, 0.0, 1.0)])
    before = creeps.copy()
    reward, g, b, status = game_step(KP, player, creeps, ACTION_RIGHT, np.random.default_rng(1))
    assert (g, b, reward, status) == (1, 1, 0.0, PLAY_ON)
    assert not np.array_equal(creeps[0], before[0]) and not np.array_equal(creeps[1], before[1])
    assert np.array_equal(creeps[2], before[2])
    # the replacements are fresh creeps: within the spawn square, unit direction
    for i in (0, 1):
        assert 1.5 * R <= creeps[i, CX] <= P.height - 1.5 * R
        assert math.hypot(creeps[i, CDX], creeps[i, CDY]) == pytest.approx(1.0)


def test_capture_is_tested_before_the_creeps_move():
    # A creep 25 px away moving towards the still player: not caught at the step where it
    # arrives within 2r (its position is tested before it moves), caught at the next.
    player, creeps = board(player=(100.0, 100.0, -P.v0, 0.0),
                           creeps=[(125.0, 100.0, -1.0, 0.0, 100.0, 0.0, 1.0),
                                   (30.0, 200.0, 0.0, 1.0, 0.0, 0.0, 1.0)])
    rng = np.random.default_rng(0)
    r1, g1, _, _ = game_step(KP, player, creeps, ACTION_RIGHT, rng)
    assert g1 == 0 and creeps[0, CX] == 123.0  # moved within range, but after the test
    player[2] = -P.v0
    r2, g2, _, _ = game_step(KP, player, creeps, ACTION_RIGHT, rng)
    assert g2 == 1 and r2 == 1.0


def test_capture_uses_the_players_new_position():
    # The player moves first: it reaches a creep that was just out of range.
    player, creeps = board(player=(100.0, 100.0, 0.0, 0.0),
                           creeps=[(124.4, 100.0, 0.0, 1.0, 0.0, 0.0, 1.0),
                                   (30.0, 200.0, 0.0, 1.0, 0.0, 0.0, 1.0)])
    # before the move: |100 - 124| = 24, no capture; after it: |round(101.25) - 124| = 23
    _, g, _, _ = game_step(KP, player, creeps, ACTION_RIGHT, np.random.default_rng(0))
    assert player[0] == 101.25 and g == 1


# -- win, reset, dead board -------------------------------------------------------------
def _last_good_board():
    return board(player=(100.0, 100.0, -P.v0, 0.0),
                 creeps=[(105.0, 100.0, 0.0, 1.0, 0.0, 0.0, 1.0),
                         (30.0, 200.0, 0.0, 1.0, 0.0, 0.0, -1.0)])


def test_taking_the_last_good_creep_wins_when_its_replacement_is_bad():
    player, creeps = _last_good_board()
    rng = rng_whose_first_draw(lambda u: u >= 0.5)  # the replacement's kind: BAD
    reward, g, b, status = game_step(KP, player, creeps, ACTION_RIGHT, rng)
    assert (reward, g, b, status) == (1.0 + 5.0, 1, 0, WON)
    assert creeps[0, CKIND] == -1.0


def test_taking_the_last_good_creep_does_not_win_when_its_replacement_is_good():
    player, creeps = _last_good_board()
    rng = rng_whose_first_draw(lambda u: u < 0.5)  # the replacement's kind: GOOD
    reward, g, b, status = game_step(KP, player, creeps, ACTION_RIGHT, rng)
    assert (reward, g, b, status) == (1.0, 1, 0, PLAY_ON)


def test_board_dealt_without_good_creep_pays_zero_and_does_nothing():
    player, creeps = board(player=(50.0, 50.0, 10.0, 0.0),
                           creeps=[(52.0, 50.0, 0.0, 1.0, 10.0, 0.0, -1.0),
                                   (30.0, 200.0, 0.0, 1.0, 10.0, 0.0, -1.0)])
    p0, c0 = player.copy(), creeps.copy()
    reward, g, b, status = game_step(KP, player, creeps, ACTION_RIGHT, np.random.default_rng(0))
    assert (reward, g, b, status) == (0.0, 0, 0, DEAD_BOARD)
    assert np.array_equal(player, p0) and np.array_equal(creeps, c0)


def test_advance_deals_a_fresh_board_after_a_win():
    player, creeps = _last_good_board()
    rng = rng_whose_first_draw(lambda u: u >= 0.5)
    reward, g, b, status = core.advance(KP, player, creeps, ACTION_RIGHT, rng)
    assert status == WON and reward == 6.0
    assert tuple(player) == (125.0, 125.0, 0.0, 0.0)  # back to the centre, at rest


def test_deal_board():
    state = WaterWorldState.dealt(P, np.random.default_rng(5))
    assert tuple(state.player) == (P.width / 2, P.height / 2, 0.0, 0.0)
    assert state.creeps.shape == (8, 7)
    assert np.allclose(np.hypot(state.creeps[:, CDX], state.creeps[:, CDY]), 1.0)


def test_tiny_direction_components_are_zeroed_without_moving_positions_differently():
    # A creep bouncing up and down many times: its x component shrinks by the jitter kick
    # at each y bounce; it must never become a subnormal float, and x must stay put.
    _, creeps = board(creeps=[(100.0, 100.0, 1e-195, 1.0, 60.0, 0.99, 1.0)])
    for _ in range(20000):
        core.move_creeps(KP, creeps)
        assert creeps[0, CDX] == 0.0 or abs(creeps[0, CDX]) >= 1e-200
    assert creeps[0, CDX] == 0.0 and creeps[0, CX] == 100.0
    assert abs(creeps[0, CDY]) == 1.0


# -- randomness -----------------------------------------------------------------------------
def test_compiled_draws_advance_the_same_stream_as_python_draws():
    from numba import njit

    @njit
    def draw(rng, n):
        out = np.empty(n)
        for i in range(n):
            out[i] = rng.random()
        return out

    a, b = np.random.default_rng(42), np.random.default_rng(42)
    assert np.array_equal(draw(a, 5), b.random(5))
    assert a.random() == b.random()  # the state advanced identically
