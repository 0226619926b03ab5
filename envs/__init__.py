"""The world: WaterWorld (Gymnasium) and the horde of learners around it (PettingZoo).

Importing this package registers the envs: ``horde/WaterWorld-v0`` with Gymnasium,
``horde/waterworld_horde-v0`` with PettingZoo (parallel and AEC registries).
"""
import gymnasium

from .waterworld import GameParams, WaterWorldEnv

if "horde/WaterWorld-v0" not in gymnasium.registry:
    gymnasium.register(id="horde/WaterWorld-v0", entry_point="envs.waterworld:WaterWorldEnv")

import pettingzoo  # noqa: E402

if "horde/waterworld_horde-v0" not in pettingzoo.parallel_registry:
    pettingzoo.register("parallel", "horde/waterworld_horde-v0",
                        entry_point="envs.horde_env:parallel_env")
if "horde/waterworld_horde-v0" not in pettingzoo.aec_registry:
    pettingzoo.register("aec", "horde/waterworld_horde-v0", entry_point="envs.horde_env:env")

__all__ = ["GameParams", "WaterWorldEnv"]
