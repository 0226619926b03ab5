"""Former home of the modality base (names, MapSpec, the registry): now
``horde.modalities`` (``horde/modalities/base.py``); this name keeps working."""
from horde.modalities.base import *  # noqa: F401,F403
