"""The world: WaterWorld (Gymnasium) and the horde of learners around it (PettingZoo).

Importing this package registers the envs: ``horde/WaterWorld-v0`` with Gymnasium.
"""
import gymnasium

from .waterworld import GameParams, WaterWorldEnv

if "horde/WaterWorld-v0" not in gymnasium.registry:
    gymnasium.register(id="horde/WaterWorld-v0", entry_point="envs.waterworld:WaterWorldEnv")

__all__ = ["GameParams", "WaterWorldEnv"]
