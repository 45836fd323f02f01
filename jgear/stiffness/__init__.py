"""Mesh stiffness: potential-energy method (healthy and faulty), loaded contact, ISO 6336-1 method B reference."""

from .. import _config as _config  # float64 on before any JAX computation
from ..tooth._foundation import AbstractFoundation as AbstractFoundation
from ..tooth._foundation import RigidFoundation as RigidFoundation
from ..tooth._foundation import SainsotFoundation as SainsotFoundation
from ..tooth._foundation import sainsot_coefficients as sainsot_coefficients
from ..tooth._tooth import tooth_compliance as tooth_compliance
from ._abstract import AbstractMeshStiffness as AbstractMeshStiffness
from ._abstract import ConstantStiffness as ConstantStiffness
from ._compound import compound_stiffness as compound_stiffness
from ._compound import laser_angle as laser_angle
from ._compound import lever_torque as lever_torque
from ._compound import measured_compound_stiffness as measured_compound_stiffness
from ._compound import shaft_torsional_stiffness as shaft_torsional_stiffness
from ._compound import torsional_mesh_stiffness as torsional_mesh_stiffness
from ._compound import twist_angles as twist_angles
from ._contact import LoadedContact as LoadedContact
from ._contact import share_load as share_load
from ._helical import load_dependent_hertz_stiffness as load_dependent_hertz_stiffness
from ._iso6336 import IsoStiffness as IsoStiffness
from ._iso6336 import iso6336_stiffness as iso6336_stiffness
from ._mesh import MeshStiffness as MeshStiffness
from ._mesh import mesh_stiffness as mesh_stiffness
from ._pair import PairComponents as PairComponents
from ._pair import ToothCompliance as ToothCompliance
from ._pair import hertz_compliance as hertz_compliance
from ._single import single_tooth_compliance as single_tooth_compliance
from ._sweep import severity_sweep as severity_sweep
from ._table import MeshStiffnessTable as MeshStiffnessTable
from ._table import tabulate as tabulate
