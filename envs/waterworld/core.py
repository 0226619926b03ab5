"""WaterWorld's rules as small compiled kernels over explicit state arrays.

One idea: the whole game is a pure function of (fixed parameters ``kp``, state
arrays, action, random generator). The state is two float64 arrays that any caller
can read, copy and set — ``player[4]`` and ``creeps[C, 7]`` — and the only source
of randomness is the ``numpy.random.Generator`` handed in. The Gymnasium env, the
PettingZoo env and the agents' fast loop all call these same kernels, so no rule
is written twice. Every rule follows docs/waterworld-rules.md, which records
how PLE executes the game; PLE's quirks are reproduced on purpose and marked.

State layout (pixels, pixels per second):

=========  =====================================================================
player[0]  x, the centre of the player's capture box, in [0, W - 2r]
player[1]  y, in [0, H - 2r]
player[2]  vx, velocity after this step's decay
player[3]  vy
creeps[i]  x, y (in [r, W - r] x [r, H - r]), dir_x, dir_y (unit vector),
           speed (pixels / s), jitter (in [0, 1)), kind (+1 GOOD, -1 BAD)
=========  =====================================================================
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .params import (KP_DT, KP_FRAME_SKIP, KP_HEIGHT, KP_PAYING, KP_R_BAD, KP_R_GOOD,
                     KP_R_WIN, KP_RADIUS, KP_V0, KP_WIDTH)

# Column of each creep attribute in ``creeps[C, 7]``.
CX, CY, CDX, CDY, CSPEED, CJITTER, CKIND = range(7)
CREEP_FIELDS = ("x", "y", "dir_x", "dir_y", "speed", "jitter", "kind")
GOOD, BAD = 1.0, -1.0

# Status returned by ``game_step`` (one frame) and ``decide`` (one decision).
PLAY_ON = 0
"""The step was played and the board goes on."""
WON = 1
"""No GOOD creep (after a reward swap: no BAD creep) is left after the captures: the board must be dealt anew."""
DEAD_BOARD = 2
"""The board was dealt without any GOOD creep (after a swap: BAD): the step did nothing and paid 0."""

ACTION_UP, ACTION_LEFT, ACTION_RIGHT, ACTION_DOWN, ACTION_NOOP = range(5)

PLAYER_DECAY = 0.975  # PLE: velocity kept per step away from walls
TINY_DIRECTION = 1e-200


@njit(cache=True, inline="always")
def round_half_away(v):
    """Round to the nearest integer, halves away from zero (the capture boxes' centres)."""
    if v >= 0.0:
        return np.floor(v + 0.5)
    return -np.floor(-v + 0.5)


@njit(cache=True)  # a real call: rare, and keeps the hot loops small
def spawn_creep(kp, player, creeps, i, rng):
    """Deal creep ``i`` afresh: kind, position, direction, speed, jitter."""
    r = kp[KP_RADIUS]
    h = kp[KP_HEIGHT]
    creeps[i, CKIND] = GOOD if rng.random() < 0.5 else BAD
    lo = 1.5 * r
    # PLE draws both coordinates in [1.5r, H - 1.5r]: the height for x too (quirk kept).
    while True:
        x = lo + (h - 2.0 * lo) * rng.random()
        y = lo + (h - 2.0 * lo) * rng.random()
        if math.sqrt((player[0] - x) * (player[0] - x) + (player[1] - y) * (player[1] - y)) >= 1.5:
            break
    creeps[i, CX] = x
    creeps[i, CY] = y
    dx = 1.0 if rng.random() < 0.5 else -1.0
    dy = 1.0 if rng.random() < 0.5 else -1.0
    norm = math.sqrt(dx * dx + dy * dy)
    creeps[i, CDX] = dx / norm
    creeps[i, CDY] = dy / norm
    creeps[i, CSPEED] = rng.random() * kp[KP_V0]
    creeps[i, CJITTER] = rng.random()


@njit(cache=True)  # a real call: rare
def deal_board(kp, player, creeps, rng):
    """A fresh board: the player at the centre at rest, every creep dealt anew."""
    player[0] = 0.5 * kp[KP_WIDTH]
    player[1] = 0.5 * kp[KP_HEIGHT]
    player[2] = 0.0
    player[3] = 0.0
    for i in range(creeps.shape[0]):
        spawn_creep(kp, player, creeps, i, rng)


@njit(cache=True, inline="always")
def move_player(kp, player, action):
    """Thrust, then move one step with PLE's walls and velocity decay."""
    v0 = kp[KP_V0]
    dt = kp[KP_DT]
    r = kp[KP_RADIUS]
    if action == ACTION_UP:
        player[3] -= v0
    elif action == ACTION_LEFT:
        player[2] -= v0
    elif action == ACTION_RIGHT:
        player[2] += v0
    elif action == ACTION_DOWN:
        player[3] += v0
    xmax = kp[KP_WIDTH] - 2.0 * r
    ymax = kp[KP_HEIGHT] - 2.0 * r
    nx = player[0] + player[2] * dt
    if nx >= xmax:  # PLE: x uses >= ...
        player[0] = xmax
        player[2] = 0.0
    elif nx < 0.0:
        player[0] = 0.0
        player[2] = 0.0
    else:
        player[0] = nx
        player[2] *= PLAYER_DECAY
    ny = player[1] + player[3] * dt
    if ny > ymax:  # ... while y uses a strict > (PLE quirk kept)
        player[1] = ymax
        player[3] = 0.0
    elif ny < 0.0:
        player[1] = 0.0
        player[3] = 0.0
    else:
        player[1] = ny
        player[3] *= PLAYER_DECAY


@njit(cache=True, inline="always")
def captures(two_r, px, py, creeps, i):
    """Whether the player's box (centre rounded to ``px, py``) overlaps creep ``i``'s."""
    return (abs(px - round_half_away(creeps[i, CX])) < two_r
            and abs(py - round_half_away(creeps[i, CY])) < two_r)


@njit(cache=True, inline="always")
def creep_axis(pos, u, step, lo, hi, kick):
    """One axis of a creep's move: ``(pos, u, bounced)`` after moving ``u * step``.

    PLE: past ``hi`` (strict ``>``) or at / below ``lo`` (``<=``) the creep is put on
    the wall and the component flips with the jitter kick ``-u * kick``.
    """
    d = u * step
    if pos + d > hi:
        return hi, -u * kick, True
    if pos + d <= lo:
        return lo, -u * kick, True
    return pos + d, u, False


@njit(cache=True, inline="always")
def move_creeps(kp, creeps):
    """Move every creep one step; bounce off the walls with the jitter kick, renormalise.

    PLE renormalises the direction every step; an unchanged unit vector renormalised
    is itself (up to the last bit), so only a direction that a bounce changed is
    renormalised here: the same rule, without a square root and two divisions per
    creep per step.
    """
    r = kp[KP_RADIUS]
    dt = kp[KP_DT]
    xmax = kp[KP_WIDTH] - r
    ymax = kp[KP_HEIGHT] - r
    for i in range(creeps.shape[0]):
        step = creeps[i, CSPEED] * dt
        kick = 1.0 + 0.5 * creeps[i, CJITTER]
        x, ux, bx = creep_axis(creeps[i, CX], creeps[i, CDX], step, r, xmax, kick)
        y, uy, by = creep_axis(creeps[i, CY], creeps[i, CDY], step, r, ymax, kick)
        creeps[i, CX] = x
        creeps[i, CY] = y
        if bx or by:
            norm = math.sqrt(ux * ux + uy * uy)
            ux /= norm
            uy /= norm
            # PLE's jitter kicks shrink the component across the bounces towards zero,
            # into subnormal floats that cost ~100x per operation. Below TINY_DIRECTION it
            # moves the creep by far less than one ulp of its position (>= r px): zero it,
            # positions stay bit-identical.
            if abs(ux) < TINY_DIRECTION:
                ux = 0.0
            if abs(uy) < TINY_DIRECTION:
                uy = 0.0
            creeps[i, CDX] = ux
            creeps[i, CDY] = uy


@njit(cache=True, inline="always")
def pays_good(kp, kind):
    """Whether a creep of ``kind`` pays ``reward_good`` now (the paying kind, ``kp[KP_PAYING]``).

    The one rule of moving rewards: the capture reward, the win and the dead board all
    follow it. Before any swap the paying kind is GOOD and this is ``kind > 0``.
    """
    return kind * kp[KP_PAYING] > 0.0


@njit(cache=True, inline="always")
def kind_reward(kp, kind):
    """The reward a captured creep of ``kind`` pays now."""
    return kp[KP_R_GOOD] if pays_good(kp, kind) else kp[KP_R_BAD]


@njit(cache=True, inline="always")
def set_swapped(kp, swapped):
    """Moving rewards: the kinds' roles from now on (swapped: BAD pays ``reward_good``)."""
    kp[KP_PAYING] = BAD if swapped else GOOD


@njit(cache=True, inline="always")
def count_paying(kp, creeps):
    """Creeps of the kind that pays ``reward_good`` now (GOOD unless the rewards swapped)."""
    paying = kp[KP_PAYING]  # read once: the loop then reads the creeps only
    n = 0
    for i in range(creeps.shape[0]):
        if creeps[i, CKIND] * paying > 0.0:  # pays_good, with kp[KP_PAYING] hoisted
            n += 1
    return n


@njit(cache=True, inline="always")
def game_step(kp, player, creeps, action, rng):
    """One step in PLE's order; returns ``(reward, n_good, n_bad, status)``.

    1. thrust and move the player; 2. test captures against the creeps' positions
    of the previous step; 3. replace each captured creep at once; 4. no GOOD creep
    left after the replacements: the win bonus and status WON; 5. move the creeps.
    After a reward swap (``set_swapped``) "GOOD" in 4 and in the dead-board test reads
    "of the kind that pays ``reward_good``" (``pays_good``); n_good, n_bad count the
    captures by kind, as observed.
    With status WON or DEAD_BOARD the caller deals the board anew (``deal_board``),
    after reading the player's post-move position if it needs the transition.
    """
    if count_paying(kp, creeps) == 0:
        # A board dealt without GOOD creeps: PLE is over at once and pays 0 for the step.
        return 0.0, 0, 0, DEAD_BOARD
    move_player(kp, player, action)
    reward = 0.0
    n_good = 0
    n_bad = 0
    two_r = 2.0 * kp[KP_RADIUS]
    px = round_half_away(player[0])
    py = round_half_away(player[1])
    for i in range(creeps.shape[0]):
        if captures(two_r, px, py, creeps, i):
            if creeps[i, CKIND] > 0.0:
                n_good += 1
            else:
                n_bad += 1
            reward += kind_reward(kp, creeps[i, CKIND])
            spawn_creep(kp, player, creeps, i, rng)
    status = PLAY_ON
    if count_paying(kp, creeps) == 0:
        # Taking the last GOOD creep wins only when its replacement is BAD (PLE's order).
        reward += kp[KP_R_WIN]
        status = WON
    move_creeps(kp, creeps)
    return reward, n_good, n_bad, status


@njit(cache=True, inline="always")
def track_catches(kp, player, creeps, seen):
    """After one frame: where each creep slot is as its stream of positions sees it.

    seen: float64[C, 3] — x, y and a caught flag per slot; at the frame's start, x, y of
    every slot not yet caught hold its position then (the positions the capture test
    reads). A slot the frame caught keeps that position, where it was caught, and is
    flagged (1.0); every other slot takes its creep's post-move position, the next
    frame's start. The capture test is ``captures``, the step's own. player: the
    post-move player.
    """
    two_r = 2.0 * kp[KP_RADIUS]
    px = round_half_away(player[0])
    py = round_half_away(player[1])
    for i in range(creeps.shape[0]):
        if seen[i, 2] != 0.0:
            continue
        if captures(two_r, px, py, seen, i):
            seen[i, 2] = 1.0
        else:
            seen[i, 0] = creeps[i, CX]
            seen[i, 1] = creeps[i, CY]


@njit(cache=True, inline="always")
def decide(kp, player, creeps, action, rng, seen, track):
    """One decision: ``action`` held for ``kp[KP_FRAME_SKIP]`` = k frames (PLE's ``frame_skip``).

    Returns ``(reward, n_good, n_bad, status, frames)``: the frames' rewards and
    captures summed, the status of the last frame played, and the frames played. A
    win or a dead board ends the decision at that frame (PLE pays nothing for the
    frames after its game is over, and the paper's script then resets the board), so
    the learners' transition runs from the cell before the decision to the cell after
    its last frame. A dead board can only be met on the first frame (a board left
    without GOOD creeps by a frame is a win), and plays no frame: no game time passes.
    With k = 1 this is ``game_step`` exactly (the same operations, the same draws).

    With ``track`` (object-vector maps need it), ``seen: float64[C, 3]`` receives each
    creep slot's x, y as a stream of its positions sees the decision end, before any
    new deal: a creep caught during the decision where it was caught (not where it
    respawned; a slot's first catch ends its stream), every other creep at its final
    position, and in column 2 whether the slot was caught; on a dead board the
    unchanged positions (``track_catches``). Without ``track`` seen is not touched
    (any float64 2-D array will do). Tracking draws nothing: results are the same.
    """
    if track:
        for i in range(creeps.shape[0]):
            seen[i, 0] = creeps[i, CX]
            seen[i, 1] = creeps[i, CY]
            seen[i, 2] = 0.0
    # The first frame written out, so that k = 1 (the default) is one game_step, no loop.
    reward, n_good, n_bad, status = game_step(kp, player, creeps, action, rng)
    if status == DEAD_BOARD:
        return 0.0, 0, 0, status, 0
    if track:
        track_catches(kp, player, creeps, seen)
    frames = 1
    k = int(kp[KP_FRAME_SKIP])
    while frames < k and status == PLAY_ON:
        r, g, b, status = game_step(kp, player, creeps, action, rng)
        if status == DEAD_BOARD:
            break
        frames += 1
        reward += r
        n_good += g
        n_bad += b
        if track:
            track_catches(kp, player, creeps, seen)
    return reward, n_good, n_bad, status, frames


@njit(cache=True, inline="always")
def advance(kp, player, creeps, action, rng):
    """``decide`` and, when the board is over, a fresh deal (the paper's restart)."""
    if kp[KP_FRAME_SKIP] == 1.0:
        # one frame per decision: decide is game_step exactly, and the game-only loops
        # (the fidelity test, horde bench) run 25% faster without its frame bookkeeping
        reward, n_good, n_bad, status = game_step(kp, player, creeps, action, rng)
    else:  # no tracking: ``creeps`` stands in for the untouched ``seen``
        reward, n_good, n_bad, status, _ = decide(kp, player, creeps, action, rng, creeps, False)
    if status != PLAY_ON:
        deal_board(kp, player, creeps, rng)
    return reward, n_good, n_bad, status


@njit(cache=True, inline="always")
def write_observation(player, creeps, out):
    """Fill ``out[4 + 3C]`` with x, y, vx, vy, then x, y, kind of each creep (pixels)."""
    for j in range(4):
        out[j] = player[j]
    for i in range(creeps.shape[0]):
        out[4 + 3 * i] = creeps[i, CX]
        out[5 + 3 * i] = creeps[i, CY]
        out[6 + 3 * i] = creeps[i, CKIND]


@njit(cache=True, inline="always")
def env_decide(kp, player, creeps, action, rng, continuing, out_obs, out_info, out_seen):
    """One decision of the API door (``decide``), in a single compiled call.

    ``out_info`` (float64[6]) receives the post-move player x, y, vx, vy (the
    transition's s', read after the decision's last frame, before any new deal), then
    n_good, n_bad; ``out_seen`` (float64[C, 3]) the creeps after the
    decision as streams see them (``decide`` with tracking: a caught creep where it
    was caught). With ``continuing`` the board is dealt anew after a win or a dead
    board; otherwise it is left as it ended. Returns ``(reward, status, frames)``.
    """
    reward, n_good, n_bad, status, frames = decide(kp, player, creeps, action, rng, out_seen,
                                                   True)
    for j in range(4):
        out_info[j] = player[j]
    out_info[4] = n_good
    out_info[5] = n_bad
    if continuing and status != PLAY_ON:
        deal_board(kp, player, creeps, rng)
    write_observation(player, creeps, out_obs)
    return reward, status, frames


@njit(cache=True, inline="always")
def env_step(kp, player, creeps, action, rng, continuing, out_obs, out_info, out_seen):
    """``env_decide`` without the frame count: returns ``(reward, status)``."""
    reward, status, _ = env_decide(kp, player, creeps, action, rng, continuing, out_obs, out_info,
                                   out_seen)
    return reward, status


@njit(cache=True)
def env_decide_boxed(kp, player, creeps, action, box, continuing, out_obs, out_info, out_seen):
    """``env_decide`` drawing from ``box.rng`` (a ``horde.rngbox.RngBox``: cheap to pass per step)."""
    return env_decide(kp, player, creeps, action, box.rng, continuing, out_obs, out_info, out_seen)


@njit(cache=True, inline="always")
def play_random(kp, player, creeps, steps, rng, num_actions):
    """Game-only loop of ``steps`` decisions under uniformly random actions; returns
    (good, bad, resets, reward).

    Used for the fidelity test against PLE's figures and for ``horde bench``.
    """
    good = 0
    bad = 0
    resets = 0
    total = 0.0
    for _ in range(steps):
        action = int(rng.random() * num_actions)
        reward, g, b, status = advance(kp, player, creeps, action, rng)
        good += g
        bad += b
        total += reward
        if status != PLAY_ON:
            resets += 1
    return good, bad, resets, total
