"""pig-transit physics: bypass-PIG force maps, friction and steady-state analysis.

Pure Python on numpy and fluids (no scipy); no FMI imports. SI units throughout. Defaults with their
sources: :mod:`pig_model.parameters`; references: docs/references.md.
"""

from .forcemap import ForceMap, MapFormatError, MapRangeError
from .geometry import REFERENCE_GEOMETRY, PigGeometry
from .mapio import load_map, read_map, write_map
from .media import CRUDE_OIL, WATER, Medium, get_medium

__all__ = ["ForceMap", "MapFormatError", "MapRangeError", "PigGeometry", "REFERENCE_GEOMETRY",
           "load_map", "read_map", "write_map", "Medium", "WATER", "CRUDE_OIL", "get_medium"]
__version__ = "0.1.0"
