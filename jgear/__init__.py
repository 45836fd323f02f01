"""jgear: differentiable gear mesh stiffness and dynamics in JAX (float64 enabled on import)."""

from . import _config  # noqa: F401  (enables float64)
from .errors import CaseError as CaseError, GeometryError as GeometryError, SainsotRangeWarning as SainsotRangeWarning
from .geometry import GearPair as GearPair

__version__ = "0.5.0"
