"""The oracle's controller (envs.waterworld.oracle) on hand-made boards.

It must thrust toward the nearest paying creep, take another thrust when a creep
that costs is in its way, read creep velocities off two observations, and refuse
observations of another board.
"""
import dataclasses

import numpy as np
import pytest

from envs.waterworld import GameParams
from envs.waterworld.oracle import OracleAgent, param_vector, quantise
from experiments.baseline_config import OracleParams

UP, LEFT, RIGHT, DOWN = range(4)
STEP = {UP: (0, -1), LEFT: (-1, 0), RIGHT: (1, 0), DOWN: (0, 1)}
CENTRE = 113.0  # the middle of the player's square [0, 226] on the paper's board


def _act(body, creeps, params=OracleParams(), **game):
    """A fresh oracle's thrust for one hand-made board: body (x, y, vx, vy), creeps (x, y, kind)."""
    agent = OracleAgent(GameParams(num_creeps=len(creeps), **game), params)
    obs = np.array(list(body) + [v for c in creeps for v in c], dtype=np.float64)
    return agent.act(obs)


def test_quantise_names_the_four_thrusts():
    # up = -y, left = -x, right = +x, down = +y; the larger component wins, x on a tie
    assert [quantise(0.0, -1.0), quantise(-1.0, 0.0), quantise(1.0, 0.0), quantise(0.0, 1.0)] == [0, 1, 2, 3]
    assert quantise(0.9, -0.5) == RIGHT and quantise(0.2, -0.5) == UP and quantise(0.5, 0.5) == RIGHT


@pytest.mark.parametrize("toward", [UP, LEFT, RIGHT, DOWN])
def test_thrusts_toward_a_lone_good_creep(toward):
    dx, dy = STEP[toward]
    good = (CENTRE + 80 * dx, CENTRE + 80 * dy, 1.0)
    far_bad = (20.0 if dx >= 0 else 230.0, 230.0 if dy <= 0 else 20.0, -1.0)  # behind, in a corner
    assert _act((CENTRE, CENTRE, 0.0, 0.0), [good, far_bad]) == toward


def test_goes_for_the_nearest_good_creep():
    body = (CENTRE, CENTRE, 0.0, 0.0)
    corner_bad = (20.0, 230.0, -1.0)
    near_up, far_right = (CENTRE, CENTRE - 55, 1.0), (CENTRE + 95, CENTRE, 1.0)
    assert _act(body, [near_up, far_right, corner_bad]) == UP
    assert _act(body, [far_right, near_up, corner_bad]) == UP  # whatever the creeps' order
    near_right, far_up = (CENTRE + 55, CENTRE, 1.0), (CENTRE, CENTRE - 95, 1.0)
    assert _act(body, [far_up, near_right, corner_bad]) == RIGHT


@pytest.mark.parametrize("toward", [UP, LEFT, RIGHT, DOWN])
def test_a_bad_creep_in_the_way_changes_the_thrust(toward):
    dx, dy = STEP[toward]
    body = (CENTRE, CENTRE, 0.0, 0.0)
    good = (CENTRE + 90 * dx, CENTRE + 90 * dy, 1.0)
    in_the_way = (CENTRE + 45 * dx, CENTRE + 45 * dy, -1.0)
    aside = (230.0 if dx <= 0 else 20.0, 20.0 if dy >= 0 else 230.0, -1.0)  # the same BAD, elsewhere
    other = (20.0 if dx >= 0 else 230.0, 230.0 if dy <= 0 else 20.0, 1.0)  # so one catch wins nothing
    assert _act(body, [good, aside, other]) == toward
    assert _act(body, [good, in_the_way, other]) != toward
    # with nothing else to win, the one GOOD creep is still worth no detour through the BAD one
    assert _act(body, [good, in_the_way], reward_win=0.0) != toward


def test_damping_brakes_a_body_flying_past_its_target():
    # the body races right at 900 px/s; its target sits still just above: the pursuit's aim is
    # the target minus 0.13 s of velocity, so it thrusts left (brakes) rather than up
    body = (CENTRE, CENTRE, 900.0, 0.0)
    good = (CENTRE, CENTRE - 60, 1.0)
    pursuit = OracleParams(horizon=1, first_thrusts=False)  # the rollouts' own steering alone
    assert _act(body, [good, (20.0, 230.0, -1.0)], pursuit) == LEFT
    assert _act(body, [good, (20.0, 230.0, -1.0)], dataclasses.replace(pursuit, damping=0.0)) == UP


def test_creep_velocities_from_two_observations():
    gp = GameParams(num_creeps=3)
    agent = OracleAgent(gp, OracleParams())
    obs = np.array([CENTRE, CENTRE, 0, 0, 50, 60, 1, 150, 160, -1, 200, 40, 1], dtype=np.float64)
    agent.act(obs)
    assert not agent._vel.any()  # nothing seen before: every creep at rest
    nxt = obs.copy()
    nxt[4:6] += (0.5, -1.0)  # creep 0 moved 0.5 px right, 1 px up in one frame
    nxt[7] += 30.0  # creep 1 jumped: a capture's replacement
    nxt[12] = -1.0  # creep 2 changed kind (replaced in place)
    agent.act(nxt)
    assert np.allclose(agent._vel[0], (0.5 * gp.fps, -1.0 * gp.fps))
    assert not agent._vel[1:].any()
    agent.begin()  # a new game: the previous observation is forgotten
    agent.act(nxt)
    assert not agent._vel.any()
    still = OracleAgent(gp, OracleParams(motion=False))
    still.act(obs)
    still.act(np.where(np.arange(obs.size) == 4, obs + 0.5, obs))
    assert not still._vel.any()


def test_the_weights_follow_what_pays():
    # rewards swapped: the BAD kind pays, so the oracle goes for the BAD creep
    body = (CENTRE, CENTRE, 0.0, 0.0)
    creeps = [(CENTRE + 80, CENTRE, -1.0), (CENTRE - 80, CENTRE, 1.0)]
    assert _act(body, creeps) == LEFT
    assert _act(body, creeps, swap_rewards_at=0) == RIGHT
    agent = OracleAgent(GameParams(num_creeps=2), OracleParams())
    agent.learn(None, 0, None, {"kind_rewards": (-1.0, 1.0), "transition": True})
    assert tuple(agent.w) == (-1.0, 1.0) and agent.steps == 1


def test_bad_input_is_refused():
    agent = OracleAgent(GameParams(num_creeps=2), OracleParams())
    with pytest.raises(ValueError, match=r"observation must be float\[10\]"):
        agent.act(np.zeros(13))
    with pytest.raises(ValueError, match="board must be a GameParams"):
        OracleAgent((226.0, 226.0), OracleParams())
    with pytest.raises(ValueError, match="four thrusts"):
        OracleAgent(GameParams(noop=True), OracleParams())
    with pytest.raises(ValueError, match="need the fields"):
        param_vector(object())
