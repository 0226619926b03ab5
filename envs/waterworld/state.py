"""The changing part of a WaterWorld game as one explicit, copyable structure.

A ``WaterWorldState`` holds the two arrays the compiled kernels work on plus the
running counters. It can be copied, compared, set back into an env and saved to
or loaded from a plain ``.npz`` (no pickle): a board can be saved, restored and
compared bit for bit.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .core import CREEP_FIELDS, deal_board
from .params import GameParams


@dataclass
class WaterWorldState:
    """Everything that changes while playing (see :mod:`envs.waterworld.core` for layouts)."""

    player: np.ndarray
    """float64[4]: x, y (capture-box centre, pixels), vx, vy (pixels / s)."""
    creeps: np.ndarray
    """float64[C, 7]: x, y, dir_x, dir_y, speed, jitter, kind (+1 GOOD / -1 BAD) per creep."""
    steps: int = 0
    """Steps played since the env was reset (board resets do not zero it)."""
    good: int = 0
    """GOOD creeps captured since reset."""
    bad: int = 0
    """BAD creeps captured since reset."""
    resets: int = 0
    """Boards dealt anew since reset (wins and boards dealt without a GOOD creep)."""

    creep_fields: tuple = field(default=CREEP_FIELDS, repr=False, compare=False)

    @classmethod
    def empty(cls, params: GameParams) -> "WaterWorldState":
        return cls(np.zeros(4), np.zeros((params.num_creeps, 7)))

    @classmethod
    def dealt(cls, params: GameParams, rng: np.random.Generator) -> "WaterWorldState":
        """A fresh board drawn from ``rng``."""
        state = cls.empty(params)
        deal_board(params.kernel_params(), state.player, state.creeps, rng)
        return state

    def copy(self) -> "WaterWorldState":
        return WaterWorldState(self.player.copy(), self.creeps.copy(), self.steps,
                               self.good, self.bad, self.resets)

    def __eq__(self, other) -> bool:
        if not isinstance(other, WaterWorldState):
            return NotImplemented
        return (np.array_equal(self.player, other.player)
                and np.array_equal(self.creeps, other.creeps)
                and (self.steps, self.good, self.bad, self.resets)
                == (other.steps, other.good, other.bad, other.resets))

    def counters(self) -> np.ndarray:
        return np.array([self.steps, self.good, self.bad, self.resets], dtype=np.int64)

    def save(self, path) -> None:
        np.savez(path, player=self.player, creeps=self.creeps, counters=self.counters())

    @classmethod
    def load(cls, path) -> "WaterWorldState":
        with np.load(path, allow_pickle=False) as data:
            try:
                player = np.array(data["player"], dtype=np.float64)
                creeps = np.array(data["creeps"], dtype=np.float64)
                counters = data["counters"]
            except KeyError as exc:
                raise ValueError(f"{path}: not a WaterWorld state file (missing {exc})") from None
        if player.shape != (4,) or creeps.ndim != 2 or creeps.shape[1] != 7 or counters.shape != (4,):
            raise ValueError(f"{path}: not a WaterWorld state file (shapes {player.shape}, "
                             f"{creeps.shape}, {counters.shape})")
        return cls(player, creeps, *(int(c) for c in counters))
