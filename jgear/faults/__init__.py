"""Tooth faults and errors: cracks, pitting and spalling, profile errors and modifications (the gear errors, an
excitation of the dynamics, are :class:`jgear.dynamics.FourierGearError`).

Every fault is a value (an equinox Module) with continuous severities as leaves; zero severity is the healthy gear
bit for bit; faults compose (``MeshStiffness(pair, faults=(crack, pit))``).
"""

from .. import _config as _config  # float64 on before any JAX computation
from ._base import AbstractFault as AbstractFault
from ._base import AbstractProfileDeviation as AbstractProfileDeviation
from ._base import AbstractToothFault as AbstractToothFault
from ._crack import RootCrack as RootCrack
from ._geometry import MEMBERS as MEMBERS
from ._geometry import ToothGeometry as ToothGeometry
from ._geometry import member_index as member_index
from ._pitting import AbstractPit as AbstractPit
from ._pitting import EllipsoidPit as EllipsoidPit
from ._pitting import IrregularPit as IrregularPit
from ._pitting import RectangularPit as RectangularPit
from ._pitting import ellipsoid_pit_mm as ellipsoid_pit_mm
from ._profile import ProfileError as ProfileError
from ._profile import ThermalProfileError as ThermalProfileError
from ._profile import TipRelief as TipRelief
from ._profile import blok_flash_temperature as blok_flash_temperature
from ._profile import machine_error_amplitude as machine_error_amplitude
from ._profile import tool_error_amplitude as tool_error_amplitude
