"""Fault-severity sweeps and the fault database (issue #5): a sweep file (fault kind × severity × speed × torque, grid
or Latin hypercube) runs as jitted ``vmap`` batches sharded over the local devices, or on a Dask cluster, and writes
an xarray Dataset to a resumable, chunked Zarr store."""

from ._batch import INDICATORS as INDICATORS, SHAFTS as SHAFTS, BatchRunner as BatchRunner, SweepModel as SweepModel
from ._spec import Kind as Kind, SweepSpec as SweepSpec, load_sweep as load_sweep, parse_sweep as parse_sweep
from ._run import run_batch_task as run_batch_task, run_sweep as run_sweep
from ._store import export_netcdf as export_netcdf
