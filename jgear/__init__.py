"""jgear: differentiable gear mesh stiffness and dynamics in JAX (float64 enabled on import).

Importing :mod:`jgear` is light (the command line's ``--help`` needs no JAX): ``GearPair`` and the subpackages load
on first use, and float64 is switched on before JAX first computes anything."""

import importlib as _importlib
import os as _os
import sys as _sys

from .errors import CaseError as CaseError
from .errors import GeometryError as GeometryError
from .errors import SainsotRangeWarning as SainsotRangeWarning

__version__ = "0.6.0"

# jgear works in float64 by design (see jgear._config). JAX reads JAX_ENABLE_X64 when it is first imported; if it was
# imported before jgear, _config switches the flag directly.
_os.environ.setdefault("JAX_ENABLE_X64", "True")
if "jax" in _sys.modules:
    from . import _config

_LAZY = {"GearPair": ("geometry", "GearPair")}


def __getattr__(name: str):
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = getattr(_importlib.import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'jgear' has no attribute {name!r}")
