"""WaterWorld brought to the horde through the adapter interface (horde.adapter).

WaterWorld is the horde's home game, so its doors have always handed the horde what it
needs; this adapter says it in the neutral terms every env uses (horde.observation):

=============  ===============================================================================
extent         ``GameParams.extent`` = ``(W - 2r, H - 2r)``: the square the player's
               capture-box centre lives in
body           the observation's ``x, y, vx, vy`` (pixels, pixels/s); no heading
actions        the four thrusts 0 up, 1 left, 2 right, 3 down (NOOP is never used)
EoIs           the C creeps, kind 0 GOOD (observed kind > 0) or 1 BAD; weights the rewards
               of the kinds (+1, -1); after a step, where the object-vector streams see each
               creep (``eois_before_reset``: a caught creep where it was caught)
displacement   ``(W - r, H - r)``: the object-vector grid's half-widths
transition     ``info["transition"]`` (False on a board dealt without GOOD creeps); s' is
               ``info["player_before_reset"]``, the post-move body before any new board
=============  ===============================================================================

Its compiled twin is the fast loop's own: the player array is the body and
``experiments.jobs.run._fill_eois`` turns the creeps into weighted EoIs.
"""
from __future__ import annotations

import numpy as np

from horde.observation import BODY_HEADING, EOI_ENDED, EOI_KIND

from .params import GameParams

GOOD_KIND, BAD_KIND = 0, 1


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
    """The horde's view of a WaterWorld game (a GameParams, a WaterWorldEnv or its wrappers)."""

    kinds = ("good", "bad")
    headings = False
    clips = False
    actions = (0, 1, 2, 3)
    action_names = ("up", "left", "right", "down")

    def __init__(self, board):
        p = self.params = _params(board)
        if p.noop:
            raise ValueError("WaterWorldAdapter: the horde uses the four thrusts only; "
                             "build the game with noop=False")
        self.extent = tuple(float(v) for v in p.extent)
        self.kind_weights = (float(p.reward_good), float(p.reward_bad))
        self.num_eois = int(p.num_creeps)
        self.velocity_max = 40.0 * p.v0  # |v| stays below 40 v0 (thrust v0, decay 0.975)
        r = float(p.radius)
        self.displacement = (self.extent[0] + r, self.extent[1] + r)
        self.radius = r

    def observe(self, obs, o) -> None:
        obs = np.asarray(obs, dtype=np.float64)
        c = self.num_eois
        if obs.shape != (4 + 3 * c,):
            raise ValueError(f"a WaterWorld observation is float[4 + 3C] = float[{4 + 3 * c}], "
                             f"got shape {obs.shape}")
        o.body[:4] = obs[:4]
        o.body[BODY_HEADING] = 0.0
        creeps = obs[4:].reshape(c, 3)
        o.eois[:, :2] = creeps[:, :2]
        o.eois[:, EOI_KIND] = np.where(creeps[:, 2] > 0.0, GOOD_KIND, BAD_KIND)

    def begin(self, obs, info, o) -> None:
        self.observe(obs, o)

    def after(self, obs, reward, terminated, truncated, info, o) -> bool:
        o.transition = bool(info.get("transition", True))
        o.body_t[:4] = np.asarray(info["player_before_reset"], dtype=np.float64)[:4]
        o.body_t[BODY_HEADING] = 0.0
        o.eois_t[:, :2] = np.asarray(info["eois_before_reset"], dtype=np.float64)
        o.eois_t[:, EOI_ENDED] = 0.0
        return o.transition

    def success(self, reward, terminated, truncated, info) -> bool:
        """WaterWorld has no goal: an episode (``ending="episodic"``) ends when no GOOD creep is
        left, which is the game won."""
        return bool(terminated)

    def __repr__(self):
        return f"WaterWorldAdapter(extent={self.extent}, creeps={self.num_eois})"
