"""Former home of the velocity suffix ``v<V>``: now ``horde.modalities.velocity``; this name
keeps working."""
from horde.modalities.velocity import (VELOCITY_MAX, check_velocity_max, join,  # noqa: F401
                                       velocity_axis, velocity_cell)
