"""Lumped-parameter gear dynamics solved with diffrax (issue #4)."""

from ._base import AbstractGearModel as AbstractGearModel
from ._bending_torsion import BendingTorsionPair as BendingTorsionPair
from ._four_inertia import (
    BOILER_FEED_PUMP as BOILER_FEED_PUMP,
    ApproximateConstraintDrive as ApproximateConstraintDrive,
    boiler_feed_pump as boiler_feed_pump,
    four_inertia_drive as four_inertia_drive,
)
from ._linear import Modes as Modes, linearised as linearised, natural_frequencies as natural_frequencies
from ._mesh_interface import ConstantStiffness as ConstantStiffness, MeshInterface as MeshInterface, backlash as backlash
from ._modulated_mesh import ModulatedMesh as ModulatedMesh
from ._ehl_friction import MixedEHLFriction as MixedEHLFriction, hertz_line_pressure as hertz_line_pressure, xu_kahraman as xu_kahraman
from ._helical_housing import (
    HelicalHousingSystem as HelicalHousingSystem,
    seed001_pair as seed001_pair,
    seed001_system as seed001_system,
)
from ._fixed_grid import StepGrid as StepGrid, aligned_grid as aligned_grid, stack_grids as stack_grids
from ._simulate import Response as Response, failed_cases as failed_cases, simulate as simulate
from ._torsional import TorsionalPair as TorsionalPair
from ._train import (
    MeshStage as MeshStage,
    TorsionalTrain as TorsionalTrain,
    two_inertia_pair as two_inertia_pair,
    two_stage_train as two_stage_train,
)
from ._periodic import (
    PeriodicOrbit as PeriodicOrbit,
    SpeedSweep as SpeedSweep,
    orbit_response as orbit_response,
    periodic_orbit as periodic_orbit,
    phase_portrait as phase_portrait,
    poincare_section as poincare_section,
    speed_sweep as speed_sweep,
    state_scale as state_scale,
)
