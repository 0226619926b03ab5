"""Former home of object-vector cells ``O<m>``: now ``horde.modalities.object_vector``; this
name keeps working."""
import horde.modalities  # noqa: F401  (registers the built-in modalities)
from horde.modalities.object_vector import (OBJECT_VECTOR, ObjectVectorModality,  # noqa: F401
                                            displacement_axis, displacement_cell, kept_column,
                                            ov_readout, ov_streams)
