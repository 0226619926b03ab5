"""WaterWorld brought to the horde through the adapter interface (horde.adapter): the one
translation of its observation into the neutral one (horde.observation).

=============  ===============================================================================
extent         ``GameParams.extent`` = ``(W - 2r, H - 2r)``: the square the player's
               capture-box centre lives in
body           the observation's ``x, y, vx, vy`` (pixels, pixels/s); no heading
actions        the four thrusts 0 up, 1 left, 2 right, 3 down (NOOP is never used)
EoIs           the C creeps, kind 0 GOOD (the game's kind > 0) or 1 BAD; weights the rewards
               of the kinds (+1, -1); after a step, where the object-vector streams see each
               creep (``info["eois_before_reset"]``: a caught creep where it was caught)
displacement   ``(W - r, H - r)``: the object-vector grid's half-widths
transition     ``info["transition"]`` (False on a board dealt without GOOD creeps); s' is
               ``info["player_before_reset"]``, the post-move body before any new board
=============  ===============================================================================

The rule that turns creeps into EoIs is written once, compiled: :func:`neutral_eois`. Every
WaterWorld door goes through it: the Gymnasium door (``NeoRLAgent.act`` / ``learn``, through
:class:`WaterWorldAdapter`, which also serves the navigator of horde.navigation), the
PettingZoo policy (experiments.jobs.pettingzoo_policy, on the arbiter's observation, through
:func:`observe_vector`) and the fast loop (experiments.jobs.run, on the game state's creeps).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from horde.observation import BODY_HEADING, EOI_ENDED

from .params import GameParams

GOOD_KIND, BAD_KIND = 0, 1
OBS_KIND = 2
"""Column of a creep's kind in the observation's creep block ``(x, y, kind)`` (in the game
state's creeps it is ``core.CKIND``)."""


@njit(cache=True, inline="always")
def neutral_eois(creeps, kind_col, eois):
    """eois[i] = (x, y, kind) of creep i in the neutral terms: kind GOOD_KIND (0) where the
    game's kind (column ``kind_col``, +1 GOOD / -1 BAD) is > 0, else BAD_KIND (1).

    creeps: float64[C, > kind_col], x and y in columns 0 and 1 (the observation's creep block,
    kind_col = OBS_KIND, or the game state's creeps, kind_col = core.CKIND); eois: float64[C, 3].
    """
    for i in range(eois.shape[0]):
        eois[i, 0] = creeps[i, 0]
        eois[i, 1] = creeps[i, 1]
        eois[i, 2] = GOOD_KIND if creeps[i, kind_col] > 0.0 else BAD_KIND


@njit(cache=True)
def observe_vector(obs, body, eois):
    """The neutral body and EoIs of a WaterWorld observation ``obs: float64[4 + 3C]``
    (x, y, vx, vy, then x, y, kind per creep): body: float64[5] (no heading: 0), eois:
    float64[C, 3] (:func:`neutral_eois`)."""
    for j in range(4):
        body[j] = obs[j]
    body[BODY_HEADING] = 0.0
    neutral_eois(obs[4:].reshape((eois.shape[0], 3)), OBS_KIND, eois)


def _params(board) -> GameParams:
    for attr in ("unwrapped", "params"):
        inner = getattr(board, attr, None)
        if inner is not None and inner is not board:
            return _params(inner)
    if isinstance(board, GameParams):
        return board
    raise ValueError(f"WaterWorldAdapter needs a GameParams or a WaterWorld env, got "
                     f"{type(board).__name__}")


class WaterWorldAdapter:
    """The horde's view of a WaterWorld game (a GameParams, a WaterWorldEnv or its wrappers).

    Built without a board (the default adapter of an agent built without its env,
    ``horde.adapter.default_adapter``) it reads observations of any number of creeps,
    on the default board's numbers; built with one, exactly that board's.
    """

    kinds = ("good", "bad")
    headings = False
    clips = False
    actions = (0, 1, 2, 3)
    action_names = ("up", "left", "right", "down")

    def __init__(self, board=None):
        p = self.params = GameParams() if board is None else _params(board)
        if p.noop:
            raise ValueError("WaterWorldAdapter: the horde uses the four thrusts only; "
                             "build the game with noop=False")
        self.any_creeps = board is None
        """Whether observations of any number of creeps are read (else exactly num_eois)."""
        self.extent = tuple(float(v) for v in p.extent)
        self.kind_weights = (float(p.reward_good), float(p.reward_bad))
        self.num_eois = int(p.num_creeps)
        self.velocity_max = 40.0 * p.v0  # |v| stays below 40 v0 (thrust v0, decay 0.975)
        r = float(p.radius)
        self.displacement = (self.extent[0] + r, self.extent[1] + r)
        self.radius = r

    def _vector(self, obs) -> np.ndarray:
        obs = np.ascontiguousarray(obs, dtype=np.float64)
        if self.any_creeps:
            if obs.ndim != 1 or obs.size < 4 or (obs.size - 4) % 3:
                raise ValueError(f"a WaterWorld observation is float[4 + 3C] (x, y, vx, vy, "
                                 f"then x, y, kind per creep), got shape {obs.shape}")
        elif obs.shape != (4 + 3 * self.num_eois,):
            raise ValueError(f"a WaterWorld observation is float[4 + 3C] = "
                             f"float[{4 + 3 * self.num_eois}], got shape {obs.shape}")
        return obs

    def observe(self, obs, o) -> None:
        obs = self._vector(obs)
        c = (obs.size - 4) // 3
        if o.num_eois != c:
            o.resize(c)
        observe_vector(obs, o.body, o.eois)

    def begin(self, obs, info, o) -> None:
        self.observe(obs, o)

    def after(self, obs, reward, terminated, truncated, info, o) -> bool:
        """s' and the EoIs after the step. With the env's step info: the post-move body
        ``info["player_before_reset"]`` (before any new board) and ``info["eois_before_reset"]``;
        without it (``info`` None, or no reset), the body of ``obs``. What neither says is
        NaN: the velocity of a ``player_before_reset`` of (x, y) alone, the EoIs without
        ``eois_before_reset`` (then a consumer that reads them, ``o.needs_eois_t``, gets a
        ValueError)."""
        info = {} if info is None else info
        o.transition = bool(info.get("transition", True))
        if not o.transition:
            return False
        before = info.get("player_before_reset")
        if before is None:
            if info.get("board_reset", False):
                raise ValueError("info['board_reset'] is set but info['player_before_reset'] is "
                                 "missing: the post-move position is needed as s'")
            before = self._vector(obs)[:4]
        before = np.asarray(before, dtype=np.float64).ravel()[:4]
        o.body_t[:] = np.nan
        o.body_t[:before.size] = before
        o.body_t[BODY_HEADING] = 0.0
        seen = info.get("eois_before_reset")
        if seen is None:
            if o.needs_eois_t:
                raise ValueError("the EoIs after the step come from the step info's "
                                 "'eois_before_reset' (float64[C, 2], a caught creep where it was "
                                 "caught): pass learn() the env's info")
            o.eois_t[:, :2] = np.nan
        else:
            seen = np.asarray(seen, dtype=np.float64)
            if seen.shape != (o.num_eois, 2):
                raise ValueError(f"info['eois_before_reset'] must be float64[{o.num_eois}, 2] "
                                 f"(x, y per creep), got shape {seen.shape}")
            o.eois_t[:, :2] = seen
        o.eois_t[:, EOI_ENDED] = 0.0
        return True

    def success(self, reward, terminated, truncated, info) -> bool:
        """WaterWorld has no goal: an episode (``ending="episodic"``) ends when no GOOD creep is
        left, which is the game won."""
        return bool(terminated)

    def __repr__(self):
        return f"WaterWorldAdapter(extent={self.extent}, creeps={self.num_eois})"
