"""The tooth as a beam on a foundation: the section integrals of the potential-energy method (bending, shear, axial
compression over the involute and the root segment, by fixed Gauss-Legendre quadrature), the section changes of
faults, and the fillet-foundation compliance. Below both the faults (which thin the section) and the mesh stiffness
(which adds the teeth up)."""

from .. import _config as _config  # float64 on before any JAX computation
from ._foundation import AbstractFoundation as AbstractFoundation
from ._foundation import RigidFoundation as RigidFoundation
from ._foundation import SainsotFoundation as SainsotFoundation
from ._foundation import sainsot_coefficients as sainsot_coefficients
from ._quadrature import gauss_legendre as gauss_legendre
from ._tooth import tooth_compliance as tooth_compliance
