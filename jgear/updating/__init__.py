"""Model updating (issue #6): support stiffness and damping from measured FRFs, fed back into the gear model.

* :func:`support_frf` — the 2-DOF bearing/housing support of seed 000 (closed form checked, see its module);
  :func:`model_frf` — the linearised 6-DOF gear model at any input/output DOFs.
* :func:`fit_support` — the eight per-bearing support parameters from 2×2 accelerances (LM or optax, multi-start,
  Gauss–Newton 95 % intervals); :func:`fit_model_support` — the whole model's support from housing FRFs.
* :func:`read_frf` / :func:`read_uff` / :func:`read_csv` and the writers — measured FRFs in and out.
* ``jgear update CASE --frf FRF --out NEW`` — the support of one member identified and written into the case, with
  a Markdown/PNG report (docs/updating.md).
"""

from ._error import frf_error as frf_error, frf_residual as frf_residual, residual_weight as residual_weight
from ._fit import FitResult as FitResult, fit_support as fit_support, fit_support_jit as fit_support_jit, start_grid as start_grid
from ._measured import (
    CHANNELS as CHANNELS,
    MeasuredFRF as MeasuredFRF,
    coherence_weight as coherence_weight,
    read_csv as read_csv,
    read_frf as read_frf,
    write_csv as write_csv,
)
from ._model_fit import ModelFitResult as ModelFitResult, fit_model_support as fit_model_support
from ._model_frf import DOFS as DOFS, linear_matrices as linear_matrices, model_frf as model_frf
from ._optimise import (
    OPTIMISERS as OPTIMISERS,
    run_adam as run_adam,
    run_adam_lbfgs as run_adam_lbfgs,
    run_lbfgs as run_lbfgs,
    run_lm as run_lm,
)
from ._parameterisation import SupportBounds as SupportBounds, SupportParameterisation as SupportParameterisation
from ._support_frf import (
    NAMES as NAMES,
    UNITS as UNITS,
    SupportParams as SupportParams,
    dynamic_stiffness as dynamic_stiffness,
    support_frf as support_frf,
)
from ._uff import read_uff as read_uff, write_uff as write_uff
from ._uncertainty import gauss_newton_covariance as gauss_newton_covariance, t_quantile_975 as t_quantile_975
