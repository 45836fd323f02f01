"""Model updating: support stiffness and damping from measured FRFs, fed back into the gear model.

* :func:`support_frf` — the 2-DOF bearing/housing support of the cylindrical-gear fault study (closed form checked, see
  its module); :func:`model_frf` — the linearised 6-DOF gear model at any input/output DOFs.
* :func:`fit_support` — the eight per-bearing support parameters from 2×2 accelerances (LM or optax, multi-start,
  Gauss–Newton 95 % intervals); :func:`fit_model_support` — the whole model's support from housing FRFs.
* :func:`read_frf` / :func:`read_uff` / :func:`read_csv` and the writers — measured FRFs in and out.
* ``jgear update CASE --frf FRF --out NEW`` — the support of one member identified and written into the case, with
  a Markdown/PNG report (docs/updating.md).
"""

from ._error import frf_error as frf_error
from ._error import frf_residual as frf_residual
from ._error import residual_weight as residual_weight
from ._files import SupportUpdate as SupportUpdate
from ._files import update_files as update_files
from ._fit import FitResult as FitResult
from ._fit import fit_support as fit_support
from ._fit import fit_support_jit as fit_support_jit
from ._fit import start_grid as start_grid
from ._measured import CHANNELS as CHANNELS
from ._measured import MeasuredFRF as MeasuredFRF
from ._measured import coherence_weight as coherence_weight
from ._measured import read_csv as read_csv
from ._measured import write_csv as write_csv
from ._model_fit import ModelFitResult as ModelFitResult
from ._model_fit import fit_model_support as fit_model_support
from ._model_frf import DOFS as DOFS
from ._model_frf import linear_matrices as linear_matrices
from ._model_frf import model_frf as model_frf
from ._optimise import OPTIMISERS as OPTIMISERS
from ._optimise import run_adam as run_adam
from ._optimise import run_adam_lbfgs as run_adam_lbfgs
from ._optimise import run_lbfgs as run_lbfgs
from ._optimise import run_lm as run_lm
from ._parameterisation import SupportBounds as SupportBounds
from ._parameterisation import SupportParameterisation as SupportParameterisation
from ._read import read_frf as read_frf
from ._support_frf import NAMES as NAMES
from ._support_frf import UNITS as UNITS
from ._support_frf import SupportParams as SupportParams
from ._support_frf import dynamic_stiffness as dynamic_stiffness
from ._support_frf import support_frf as support_frf
from ._uff import read_uff as read_uff
from ._uff import write_uff as write_uff
from ._uncertainty import gauss_newton_covariance as gauss_newton_covariance
from ._uncertainty import t_quantile_975 as t_quantile_975
