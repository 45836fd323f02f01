"""Mesh stiffness: potential-energy method (healthy and faulty), loaded contact, ISO 6336-1 method B reference."""

from ._foundation import (
    AbstractFoundation as AbstractFoundation,
    RigidFoundation as RigidFoundation,
    SainsotFoundation as SainsotFoundation,
    sainsot_coefficients as sainsot_coefficients,
)
from ._mesh import (
    MeshStiffness as MeshStiffness,
    PairComponents as PairComponents,
    ToothCompliance as ToothCompliance,
    hertz_compliance as hertz_compliance,
    mesh_stiffness as mesh_stiffness,
)
from ._contact import LoadedContact as LoadedContact, share_load as share_load
from ._sweep import severity_sweep as severity_sweep
from ._tooth import tooth_compliance as tooth_compliance
from ._iso6336 import IsoStiffness as IsoStiffness, iso6336_stiffness as iso6336_stiffness
from ._table import MeshStiffnessTable as MeshStiffnessTable, tabulate as tabulate
from ._helical import load_dependent_hertz_stiffness as load_dependent_hertz_stiffness
from ._compound import (
    compound_stiffness as compound_stiffness,
    laser_angle as laser_angle,
    lever_torque as lever_torque,
    measured_compound_stiffness as measured_compound_stiffness,
    shaft_torsional_stiffness as shaft_torsional_stiffness,
    torsional_mesh_stiffness as torsional_mesh_stiffness,
    twist_angles as twist_angles,
)
