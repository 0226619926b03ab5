"""Fixed parameters of one WaterWorld game: a frozen dataclass, validated on construction.

The defaults are the paper's setting (docs/waterworld-rules.md, "the paper's setting"):
a 250 x 250 board at a fixed 50 frames per second, one frame per decision, 8 creeps,
rewards +1 / -1 / +5 and the four thrust actions. Everything that changes while
playing lives in the state arrays of :mod:`envs.waterworld.core`; nothing here ever
changes. ``fps`` (a real number: 41.667 is dt = 24 ms) and ``frame_skip`` (PLE's: one
decision held for k frames) are the game's clock, candidate causes of the gap to
the paper (docs/reproduction.md, "Candidate causes, one at a time").
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Index of each entry of the float64 vector that the compiled kernels receive.
(KP_WIDTH, KP_HEIGHT, KP_RADIUS, KP_V0, KP_DT, KP_R_GOOD, KP_R_BAD, KP_R_WIN,
 KP_FRAME_SKIP, KP_PAYING) = range(10)
"""KP_PAYING: the kind (+1 GOOD, -1 BAD) that pays ``reward_good`` now; the other pays
``reward_bad``. GOOD until ``swap_rewards_at``, BAD from then on (moving rewards,
envs.waterworld.core.set_swapped)."""
KP_SIZE = 10
FPS_MAX = 10_000.0
FRAME_SKIP_MAX = 1000

ACTION_NAMES = ("up", "left", "right", "down", "noop")
"""Action i thrusts as named; 4 (NOOP) exists only with ``noop=True``."""


def _check_int(name: str, value, lo: int, hi: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{name} must be in [{lo}, {hi}], got {value}")


def _check_real(name: str, value) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value}")


@dataclass(frozen=True)
class GameParams:
    """WaterWorld's fixed parameters (PLE's game, the paper's setting by default)."""

    width: int = 250
    """Board width W in pixels (the author's script: 250)."""
    height: int = 250
    """Board height H in pixels (the author's script: 250)."""
    num_creeps: int = 8
    """Creeps on the board at any time (the paper: 8)."""
    fps: float = 50
    """Frames per simulated second, a real number; dt = 1 / fps s (the author's script: 50;
    41.667 is dt = 24 ms, the paper's mean frame time bounded by its wall time)."""
    reward_good: float = 1.0
    """Reward for capturing a GOOD creep (the paper: +1)."""
    reward_bad: float = -1.0
    """Reward for capturing a BAD creep (the paper: -1)."""
    reward_win: float = 5.0
    """Bonus when no GOOD creep is left after a step's captures (the paper: +5)."""
    noop: bool = False
    """Offer PLE's NOOP as action 4 (the paper's agent uses the four thrusts only)."""
    frame_skip: int = 1
    """Frames per decision, PLE's ``frame_skip``: the thrust is held for k frames and their
    rewards summed; a win or a dead board ends the decision early (default 1: PLE's and the
    author's script)."""
    swap_rewards_at: int | None = None
    """Moving rewards: from this step (counted from 0 since the reset) on, the kinds swap roles —
    a GOOD creep pays ``reward_bad``, a BAD one ``reward_good``, and the win and dead-board
    rules follow the kind that now pays ``reward_good``; the observed kinds stay. None: never."""

    def __post_init__(self) -> None:
        _check_int("width", self.width, 32, 4096)
        _check_int("height", self.height, 32, 4096)
        _check_int("num_creeps", self.num_creeps, 1, 100)
        _check_real("fps", self.fps)
        if not 0.0 < self.fps <= FPS_MAX:
            raise ValueError(f"fps must be a number in (0, {FPS_MAX:g}] (frames per second, "
                             f"dt = 1/fps s), got {self.fps!r}")
        _check_int("frame_skip", self.frame_skip, 1, FRAME_SKIP_MAX)
        for name in ("reward_good", "reward_bad", "reward_win"):
            _check_real(name, getattr(self, name))
        if not isinstance(self.noop, (bool, np.bool_)):
            raise ValueError(f"noop must be True or False, got {self.noop!r}")
        s = self.swap_rewards_at
        if s is not None and (isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0):
            raise ValueError(f"swap_rewards_at must be None (never) or a step index >= 0, got {s!r}")
        if s is not None:
            object.__setattr__(self, "swap_rewards_at", int(s))

    def swapped(self, steps: int) -> bool:
        """Whether the kinds have swapped roles for the step played after ``steps`` steps."""
        return self.swap_rewards_at is not None and steps >= self.swap_rewards_at

    @property
    def radius(self) -> int:
        """r = round(0.047 W), Python's round (ties to even), as PLE computes it."""
        return int(round(0.047 * self.width))

    @property
    def v0(self) -> float:
        """Thrust per action and creeps' top speed: 0.25 W pixels per second."""
        return 0.25 * self.width

    @property
    def dt(self) -> float:
        """Seconds per frame (PLE's fixed-step mode)."""
        return 1.0 / self.fps

    @property
    def decision_seconds(self) -> float:
        """Game time of one decision that plays all its frames: frame_skip * dt seconds."""
        return self.frame_skip * self.dt

    @property
    def extent(self) -> tuple[float, float]:
        """The square the player can occupy, [0, W - 2r] x [0, H - 2r]: the NRES frame."""
        r = self.radius
        return (float(self.width - 2 * r), float(self.height - 2 * r))

    @property
    def num_actions(self) -> int:
        return 5 if self.noop else 4

    @property
    def obs_size(self) -> int:
        """Length of the observation vector: x, y, vx, vy, then x, y, kind per creep."""
        return 4 + 3 * self.num_creeps

    def kernel_params(self) -> np.ndarray:
        """float64[KP_SIZE] vector for the compiled kernels (indices ``KP_*``), before any swap."""
        kp = np.empty(KP_SIZE, dtype=np.float64)
        kp[KP_WIDTH] = self.width
        kp[KP_HEIGHT] = self.height
        kp[KP_RADIUS] = self.radius
        kp[KP_V0] = self.v0
        kp[KP_DT] = self.dt
        kp[KP_R_GOOD] = self.reward_good
        kp[KP_R_BAD] = self.reward_bad
        kp[KP_R_WIN] = self.reward_win
        kp[KP_FRAME_SKIP] = self.frame_skip
        kp[KP_PAYING] = 1.0  # GOOD pays reward_good (core.set_swapped changes it)
        return kp


def board_radius(extent) -> float:
    """The creeps' radius r of the board whose player square is ``extent``: the game's rule.

    r = round(0.047 W) depends on W only (PLE), so W is the smallest width with
    W - 2r >= ex (``GameParams.extent``), as ``experiments.views.inspection.board_size``
    finds it. For an agent built from a plain extent (``horde.maps.Board`` takes r as a
    number and knows no game's rule).
    """
    try:
        ex = float(extent[0])
    except (TypeError, ValueError, IndexError):
        raise ValueError(f"extent must be a pair of positive floats (ex, ey), got {extent!r}") from None
    if not np.isfinite(ex) or ex <= 0:
        raise ValueError(f"extent must be a pair of positive floats (ex, ey), got {extent!r}")
    w = max(32, int(ex))
    while w <= 4096 and GameParams(width=w).extent[0] < ex:
        w += 1
    if w > 4096:
        raise ValueError(f"extent {extent!r}: no board of width 32..4096 has a player square "
                         "that wide; pass the creeps' radius explicitly")
    return float(GameParams(width=w).radius)
