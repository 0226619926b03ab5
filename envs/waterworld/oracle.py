"""The oracle: a controller that knows the board and WaterWorld's rules, and learns nothing.

It is the ceiling a learning agent is read against (docs/baselines.md, "The ceiling").
One idea: plan by imagining the next frames with the game's own kernels. For each of
the ``targets`` paying creeps nearest the body (0: all) it plays a rollout of
``horizon`` frames in its head: the body moves by ``core.move_player`` (thrust, walls,
decay: the real rule), captures are ``core.captures`` on the imagined positions (the
real test, before the creeps move), and the creeps glide on at the velocity it
estimated and bounce off the walls by ``core.creep_axis`` (their jitter kick unknown,
taken as 1). The rollout steers by a damped pursuit: the unit vector to its target
minus ``damping`` times the body's velocity, plus a push away from every creep that
costs within ``repulsion_range``, quantised to the one of the four thrusts it points
along most; when its target is caught it turns to the nearest paying creep left. A
rollout scores the rewards it collects, discounted by ``discount`` per frame (a capture
that leaves no paying creep adds half the win bonus: the replacement pays with
probability 1/2), minus ``distance_cost`` per pixel still to go to its target at the
end. With ``first_thrusts`` the best target's rollout is replayed from each of the
four first thrusts. The agent takes the first thrust of the best rollout (ties to the
first found: no draw, so the controller needs no generator).

Why here and not in ``horde/``: its imagination runs the game's rules (the body's
motion, the capture boxes, the walls), and writing them again in a game-independent
module would be the one rule written twice; so it lives beside them, as the game's
own expert. It reads only what every door gives: the observation (body x, y, vx, vy;
creeps x, y, kind), the board's parameters ``kp``, and the weights (w_GOOD, w_BAD) of
the kinds (the rewards the game pays now: told, like a neoRL agent's ``oracle``
priorities). Creep velocities are not in the observation: with ``motion`` the
controller keeps the previous observation's creep block (``memory``) and takes a
creep's velocity as its displacement over one decision, or 0 when the slot jumped
(a capture's replacement, a new board) or changed kind. So a decision is a pure
function of (observation, previous observation, kp, weights, parameters), computed by
one compiled kernel, :func:`oracle_act`, which the fast loop
(``experiments.jobs.oracle_run``), the API door (:class:`OracleAgent`) and the
PettingZoo policy (``experiments.jobs.pettingzoo_policy.OraclePolicy``) all call.

Parameters: a float64 vector (:func:`param_vector`, the order of :data:`PARAM_NAMES`);
their meaning, defaults and the grid they were chosen on are
``experiments.baseline_config.OracleParams``'s.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from horde._jit import source_salt

from .core import CDX, CDY, CKIND, CSPEED, CX, CY, captures, creep_axis, move_player, round_half_away
from .params import KP_DT, KP_FRAME_SKIP, KP_HEIGHT, KP_R_WIN, KP_RADIUS, KP_V0, KP_WIDTH

PARAM_NAMES = ("horizon", "discount", "damping", "repulsion", "repulsion_range",
               "distance_cost", "motion", "first_thrusts", "targets")
"""The controller's parameters, in the order of the vector the kernel reads."""
(P_HORIZON, P_DISCOUNT, P_DAMPING, P_REPULSION, P_RANGE, P_DISTANCE_COST, P_MOTION,
 P_FIRST_THRUSTS, P_TARGETS) = range(len(PARAM_NAMES))
NAME = "oracle"
M_X, M_Y, M_KIND, M_SEEN = range(4)
"""Columns of ``memory: float64[C, 4]``: the previous observation's creep x, y, kind, and
whether there was one (1.0) or not (0.0: the first decision of a game)."""


def param_vector(params) -> np.ndarray:
    """float64[len(PARAM_NAMES)] from an object with those attributes (``OracleParams``)."""
    try:
        values = [float(getattr(params, n)) for n in PARAM_NAMES]
    except AttributeError as exc:
        raise ValueError(f"oracle parameters need the fields {', '.join(PARAM_NAMES)}: {exc}") from None
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"oracle parameters must be finite numbers, got {values}")
    return np.array(values, dtype=np.float64)


@njit(cache=True, inline="always")
def quantise(ux, uy):
    """The thrust (0 up, 1 left, 2 right, 3 down) the vector (ux, uy) points along most.

    argmax over the four directions (0, -1), (-1, 0), (1, 0), (0, 1) of their dot
    product with u: the axis of the larger |component|, x on a tie, with its sign.
    """
    if abs(ux) >= abs(uy):
        return 2 if ux > 0.0 else 1
    return 3 if uy > 0.0 else 0


@njit(cache=True, inline="always")
def weight_of(kind, w_good, w_bad):
    """The weight of a creep of ``kind`` (+1 GOOD, else BAD)."""
    return w_good if kind > 0.0 else w_bad


def _build_kernels(salt):
    """The kernels, their numba cache keyed to the game's files they inline (horde._jit)."""

    @njit(cache=True, inline="always")
    def pursue(body, tx, ty, sim, alive, w_good, w_bad, damping, repulsion, reach):
        """The damped pursuit's thrust: unit vector to (tx, ty) − damping · v, plus the push.

        The push: for each creep of negative weight still alive within ``reach`` pixels,
        ``repulsion · (reach − d) / reach`` along the unit vector from it to the body.
        """
        salt  # cache key (horde._jit)
        ux = (tx - body[0]) - damping * body[2]
        uy = (ty - body[1]) - damping * body[3]
        n = math.sqrt(ux * ux + uy * uy)
        if n > 0.0:
            ux /= n
            uy /= n
        if repulsion > 0.0:
            near = 1.0001 * reach * reach  # a cheap test first: no square root for far creeps
            for i in range(sim.shape[0]):
                if alive[i] and weight_of(sim[i, CKIND], w_good, w_bad) < 0.0:
                    dx = body[0] - sim[i, CX]
                    dy = body[1] - sim[i, CY]
                    d2 = dx * dx + dy * dy
                    if d2 >= near:
                        continue
                    d = math.sqrt(d2)
                    if 0.0 < d < reach:
                        f = repulsion * (reach - d) / (reach * d)
                        ux += f * dx
                        uy += f * dy
        return quantise(ux, uy)

    @njit(cache=True)
    def rollout(kp, obs, vel, w_good, w_bad, prm, target, first, body, sim, alive):
        """Score of one imagined future: ``(score, its first thrust)``.

        target: the creep the pursuit steers to first; first: the first thrust (-1:
        the pursuit's own). body: float64[4], sim: float64[C, 7], alive: bool[C] scratch.
        """
        salt  # cache key (horde._jit)
        c = sim.shape[0]
        horizon = int(prm[P_HORIZON])
        gamma = prm[P_DISCOUNT]
        damping = prm[P_DAMPING]
        repulsion = prm[P_REPULSION]
        reach = prm[P_RANGE]
        k = int(kp[KP_FRAME_SKIP])
        dt = kp[KP_DT]
        r = kp[KP_RADIUS]
        two_r = 2.0 * r
        # Rounding moves each centre by at most 1/2: boxes this far apart cannot overlap.
        apart = two_r + 1.0
        xmax = kp[KP_WIDTH] - r
        ymax = kp[KP_HEIGHT] - r
        half_win = 0.5 * kp[KP_R_WIN]
        for j in range(4):
            body[j] = obs[j]
        paying = 0
        for i in range(c):
            sim[i, CX] = obs[4 + 3 * i]
            sim[i, CY] = obs[5 + 3 * i]
            sim[i, CKIND] = obs[6 + 3 * i]
            sim[i, CDX] = vel[i, 0]
            sim[i, CDY] = vel[i, 1]
            alive[i] = True
            if weight_of(sim[i, CKIND], w_good, w_bad) > 0.0:
                paying += 1
        score = 0.0
        disc = 1.0
        a0 = -1
        a = 0
        tgt = target
        for t in range(horizon):
            if t % k == 0:  # a decision holds its thrust for frame_skip frames
                if t == 0 and first >= 0:
                    a = first
                else:
                    a = pursue(body, sim[tgt, CX], sim[tgt, CY], sim, alive, w_good, w_bad,
                               damping, repulsion, reach)
                if t == 0:
                    a0 = a
            move_player(kp, body, a)  # the game's own rule
            px = round_half_away(body[0])
            py = round_half_away(body[1])
            for i in range(c):  # captures before the creeps move, as the game tests them
                if (not alive[i] or abs(body[0] - sim[i, CX]) >= apart
                        or abs(body[1] - sim[i, CY]) >= apart):
                    continue
                if captures(two_r, px, py, sim, i):
                    alive[i] = False
                    wi = weight_of(sim[i, CKIND], w_good, w_bad)
                    score += disc * wi
                    if wi > 0.0:
                        paying -= 1
                        if paying == 0:
                            score += disc * half_win
            for i in range(c):  # the creeps glide on, bouncing off the walls
                if alive[i] and (sim[i, CDX] != 0.0 or sim[i, CDY] != 0.0):  # (a still one stays)
                    x, ux, _ = creep_axis(sim[i, CX], sim[i, CDX], dt, r, xmax, 1.0)
                    y, uy, _ = creep_axis(sim[i, CY], sim[i, CDY], dt, r, ymax, 1.0)
                    sim[i, CX] = x
                    sim[i, CY] = y
                    sim[i, CDX] = ux
                    sim[i, CDY] = uy
            disc *= gamma
            if not alive[tgt]:  # on to the nearest paying creep left
                best = np.inf
                tgt = -1
                for i in range(c):
                    if alive[i] and weight_of(sim[i, CKIND], w_good, w_bad) > 0.0:
                        dx = sim[i, CX] - body[0]
                        dy = sim[i, CY] - body[1]
                        d = dx * dx + dy * dy
                        if d < best:
                            best = d
                            tgt = i
                if tgt < 0:
                    break
        if tgt >= 0:
            dx = sim[tgt, CX] - body[0]
            dy = sim[tgt, CY] - body[1]
            score -= disc * prm[P_DISTANCE_COST] * math.sqrt(dx * dx + dy * dy)
        return score, a0

    @njit(cache=True)
    def oracle_act(kp, obs, memory, w_good, w_bad, prm, vel, body, sim, alive, order):
        """The oracle's thrust for the observation ``obs``; updates ``memory``.

        kp: float64[KP_SIZE] the game's parameters; obs: float64[4 + 3C];
        memory: float64[C, 4] the previous observation's creeps (M_X, M_Y, M_KIND,
        M_SEEN), overwritten with this one's; w_good, w_bad: the kinds' weights;
        prm: float64[len(PARAM_NAMES)]; vel: float64[C, 2], body: float64[4],
        sim: float64[C, 7], alive: bool[C], order: int64[C] scratch. The targets are
        the ``targets`` paying creeps nearest the body (0: all), nearest first, ties
        to the lower index. Returns a thrust in 0..3 (0 when no creep pays: a board
        dealt dead, where no thrust moves anything).
        """
        salt  # cache key (horde._jit)
        c = memory.shape[0]
        k = kp[KP_FRAME_SKIP]
        seconds = k * kp[KP_DT]
        # A creep moves at most v0 per second (speed < v0; a bounce puts it on the wall).
        jump = k * kp[KP_V0] * kp[KP_DT] * (1.0 + 1e-9)
        motion = prm[P_MOTION] != 0.0
        for i in range(c):
            x = obs[4 + 3 * i]
            y = obs[5 + 3 * i]
            kind = obs[6 + 3 * i]
            vel[i, 0] = 0.0
            vel[i, 1] = 0.0
            if motion and memory[i, M_SEEN] != 0.0 and memory[i, M_KIND] == kind:
                dx = x - memory[i, M_X]
                dy = y - memory[i, M_Y]
                if abs(dx) <= jump and abs(dy) <= jump:
                    vel[i, 0] = dx / seconds
                    vel[i, 1] = dy / seconds
            memory[i, M_X] = x
            memory[i, M_Y] = y
            memory[i, M_KIND] = kind
            memory[i, M_SEEN] = 1.0
        # the paying creeps, nearest first (insertion sort: stable, C is small)
        n = 0
        for i in range(c):
            if weight_of(obs[6 + 3 * i], w_good, w_bad) <= 0.0:
                continue
            dx = obs[4 + 3 * i] - obs[0]
            dy = obs[5 + 3 * i] - obs[1]
            sim[i, CSPEED] = dx * dx + dy * dy  # scratch: the rollouts never read a speed
            m = n
            while m > 0 and sim[order[m - 1], CSPEED] > sim[i, CSPEED]:
                order[m] = order[m - 1]
                m -= 1
            order[m] = i
            n += 1
        kmax = int(prm[P_TARGETS])
        if 0 < kmax < n:
            n = kmax
        best = -np.inf
        best_a = 0
        best_j = -1
        for m in range(n):
            j = order[m]
            score, a = rollout(kp, obs, vel, w_good, w_bad, prm, j, -1, body, sim, alive)
            if score > best:
                best = score
                best_a = a
                best_j = j
        if prm[P_FIRST_THRUSTS] != 0.0 and best_j >= 0:
            # the best target's rollout again from each of the four first thrusts
            for f in range(4):
                score, a = rollout(kp, obs, vel, w_good, w_bad, prm, best_j, f, body, sim, alive)
                if score > best:
                    best = score
                    best_a = a
        return best_a

    @njit(cache=True)
    def oracle_act_observed(kp, obs, memory, w, prm, vel, body, sim, alive, order):
        """:func:`oracle_act` with the weights as ``w: float64[2]`` (the API doors' call)."""
        salt  # cache key (horde._jit)
        return oracle_act(kp, obs, memory, w[0], w[1], prm, vel, body, sim, alive, order)

    return pursue, rollout, oracle_act, oracle_act_observed


pursue, rollout, oracle_act, oracle_act_observed = _build_kernels(
    source_salt("envs.waterworld.core", "envs.waterworld.params"))


class OracleAgent:
    """The oracle behind the API door: ``act(observation)``; ``learn`` learns nothing.

    board: the game (a ``GameParams``, or an env: its ``params``); params: the
    controller's parameters, any object with the fields of :data:`PARAM_NAMES`
    (``experiments.baseline_config.OracleParams``; ``experiments.jobs.oracle_run.make_oracle``
    fills in the defaults). The kinds' weights ``w`` start as the game's rewards
    (swapped if ``swap_rewards_at`` is 0) and follow ``info["kind_rewards"]`` in
    :meth:`begin` and :meth:`learn`, as a neoRL agent's ``oracle`` priorities do. The
    agent draws nothing (it needs no generator). ``act`` remembers the observation
    for the next decision's creep velocities; :meth:`begin` (after ``env.reset``)
    forgets it, so each game starts as the fast loop's does.
    """

    name = NAME
    resolutions: tuple[int, ...] = ()

    def __init__(self, board, params):
        game = getattr(getattr(board, "unwrapped", board), "params", board)
        if not hasattr(game, "kernel_params") or not hasattr(game, "num_creeps"):
            raise ValueError(f"board must be a GameParams or a WaterWorld env, got {board!r}")
        if game.noop:
            raise ValueError("the oracle uses the four thrusts only: make the game with noop=False")
        self.game = game
        self.kp = game.kernel_params()
        self.prm = param_vector(params)
        self.params = params
        swapped0 = game.swapped(0)
        rg, rb = float(game.reward_good), float(game.reward_bad)
        self.w = np.array([rb, rg] if swapped0 else [rg, rb], dtype=np.float64)
        c = game.num_creeps
        self._memory = np.zeros((c, 4), dtype=np.float64)
        self._vel = np.zeros((c, 2), dtype=np.float64)
        self._body = np.zeros(4, dtype=np.float64)
        self._sim = np.zeros((c, 7), dtype=np.float64)
        self._alive = np.zeros(c, dtype=np.bool_)
        self._order = np.zeros(c, dtype=np.int64)
        self.steps = 0

    def begin(self, info=None) -> None:
        """After ``env.reset()``: forget the previous observation; read ``kind_rewards`` if given."""
        self._memory[:] = 0.0
        if info is not None and "kind_rewards" in info:
            self._tell_rewards(info)

    def _tell_rewards(self, info) -> None:
        kr = info["kind_rewards"]
        self.w[0], self.w[1] = float(kr[0]), float(kr[1])

    def act(self, observation) -> int:
        """The thrust (0 up, 1 left, 2 right, 3 down) for this observation (float[4 + 3C])."""
        obs = np.asarray(observation, dtype=np.float64)
        c = self._memory.shape[0]
        if obs.shape != (4 + 3 * c,):
            raise ValueError(f"observation must be float[{4 + 3 * c}] (x, y, vx, vy, then x, y, "
                             f"kind of {c} creeps), got shape {obs.shape}")
        if not obs.flags.c_contiguous:
            obs = np.ascontiguousarray(obs)
        return int(oracle_act_observed(self.kp, obs, self._memory, self.w, self.prm, self._vel,
                                       self._body, self._sim, self._alive, self._order))

    def learn(self, observation, action, next_observation, info=None, *, reward=None) -> bool:
        """Learns nothing: reads ``info["kind_rewards"]`` (what pays next) and counts the
        body's transitions (``steps``); returns False."""
        if info is not None:
            if "kind_rewards" in info:
                self._tell_rewards(info)
            if info.get("transition", True):
                self.steps += 1
        else:
            self.steps += 1
        return False

    def __repr__(self):
        return f"OracleAgent(steps={self.steps})"
