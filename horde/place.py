"""Former home of place cells ``N<n>``: now ``horde.modalities.place``; this name keeps working."""
from horde.modalities.base import (MF_AUX, MF_EX, MF_EY, MF_VMAX, MI_FLUSH, MI_K, MI_KIND,  # noqa: F401
                                   MI_N, MI_QOFF, MI_S, MI_V)
from horde.modalities.place import PLACE, PlaceModality, place_readout, place_streams  # noqa: F401
