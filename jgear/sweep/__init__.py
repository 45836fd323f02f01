"""Fault-severity sweeps and the fault database: a sweep file (fault kind × severity × speed × torque, grid
or Latin hypercube) runs as jitted ``vmap`` batches sharded over the local devices, or on a Dask cluster, and writes
an xarray Dataset to a resumable, chunked Zarr store."""

from ._batch import INDICATORS as INDICATORS
from ._batch import SHAFTS as SHAFTS
from ._batch import BatchRunner as BatchRunner
from ._batch import SweepModel as SweepModel
from ._run import run_batch_task as run_batch_task
from ._run import run_sweep as run_sweep
from ._spec import Kind as Kind
from ._spec import SweepSpec as SweepSpec
from ._spec import load_sweep as load_sweep
from ._spec import parse_sweep as parse_sweep
from ._store import export_netcdf as export_netcdf
