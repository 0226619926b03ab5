"""WaterWorld as PLE runs it: parameters, compiled rules, explicit state, Gymnasium env."""
from .core import (BAD, CREEP_FIELDS, DEAD_BOARD, GOOD, PLAY_ON, WON, advance, deal_board,
                   game_step, play_random)
from .env import Ending, WaterWorldEnv
from .params import ACTION_NAMES, GameParams
from .render import draw_board
from .state import WaterWorldState

__all__ = [
    "ACTION_NAMES", "BAD", "CREEP_FIELDS", "DEAD_BOARD", "GOOD", "PLAY_ON", "WON", "Ending",
    "GameParams", "WaterWorldEnv", "WaterWorldState", "advance", "deal_board", "draw_board",
    "game_step", "play_random",
]
