"""The case layer: the case file (TOML) read and checked at the boundary, its ``[[fault]]`` tables, and the
assembly of meshes and models from a case. It sits above the physics (geometry, stiffness, faults, dynamics,
signals) and below the sweeps, the model updating, the diagnosis and the command line."""

from ._assemble import HELICAL_SLICES as HELICAL_SLICES
from ._assemble import build_mesh as build_mesh
from ._assemble import build_model as build_model
from ._assemble import first_faulty_turn as first_faulty_turn
from ._assemble import support_matrices as support_matrices
from ._faults import GEAR_ERROR_KINDS as GEAR_ERROR_KINDS
from ._faults import KINDS as FAULT_KINDS
from ._faults import CaseFaults as CaseFaults
from ._faults import fault_from_table as fault_from_table
from ._faults import faults_from_case as faults_from_case
from ._schema import OPERATING_ALIASES as OPERATING_ALIASES
from ._schema import Case as Case
from ._schema import RecordKeys as RecordKeys
from ._schema import TachometerKeys as TachometerKeys
from ._schema import check_record_table as check_record_table
from ._schema import example_case_path as example_case_path
from ._schema import load_case as load_case
from ._schema import nominal_input_speed_hz as nominal_input_speed_hz
from ._schema import nominal_shaft_speeds_hz as nominal_shaft_speeds_hz
from ._schema import pair_from_table as pair_from_table
from ._schema import shaft_names as shaft_names
from ._simulate_files import SimulatedRecord as SimulatedRecord
from ._simulate_files import simulate_files as simulate_files
from ._stiffness_files import StiffnessRevolution as StiffnessRevolution
from ._stiffness_files import stiffness_files as stiffness_files
from ._train import build_train as build_train
