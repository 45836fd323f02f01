"""Sweep throughput: cases per hour for the 6-DOF pair, local vs a Dask cluster, with the time split
(prepare: grids and transfers; solve: the compiled batch, compile included in its first call; write: Zarr), and the
SIGKILL-halfway-then-rerun check on the same sweep (the rerun store equals the uninterrupted one case for case).

    python benchmarks/sweep.py                       # 512 cases of 1 s at 51.2 kHz (the reference case; ~30 min here)
    python benchmarks/sweep.py --cases 64 --duration 0.3 --sample-rate 12800

The cases: a Latin hypercube of a healthy and a cracked pinion (crack depth 0.1–3 mm) over 1500–3000 rpm and
10–30 N m, 30 dB sensor noise. Dask: a LocalCluster of ``--workers`` single-threaded worker processes.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SWEEP = """
[sweep]
design = "latin_hypercube"
samples = {half}
seed = 1
speed_rpm = [1500.0, 3000.0]
torque = [10.0, 30.0]
duration = {duration}
transient = 0.02
sample_rate = {fs}
noise_snr_db = 30.0
batch_size = {batch}

[[kind]]
name = "healthy"

[[kind]]
name = "crack"
fault = {{kind = "crack", member = "pinion", tooth = 0, angle_deg = 45.0}}
severity = "depth"
levels = [0.1e-3, 3.0e-3]
"""


def equal_stores(a, b) -> bool:
    import xarray as xr

    da, db = xr.open_zarr(a).load(), xr.open_zarr(b).load()
    if set(da.data_vars) != set(db.data_vars) or int(db["completed"].sum()) != db.sizes["case"]:
        return False
    return all(np.array_equal(da[v].values, db[v].values, equal_nan=True) for v in da.data_vars)


def killed_and_rerun(sweep_file: Path, out: Path) -> tuple[int, int, float]:
    """Run the CLI, SIGKILL it once half the cases are written, rerun; (cases done at the kill, total, rerun s)."""
    import zarr

    cmd = [sys.executable, "-m", "jgear.cli", "sweep", str(sweep_file), "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    done, total = 0, 1
    while proc.poll() is None:
        time.sleep(0.2)
        try:
            flags = np.asarray(zarr.open_array(out / "completed", mode="r")[:])
        except Exception:  # the store is not made yet
            continue
        done, total = int(flags.sum()), flags.size
        if done >= total // 2:
            proc.send_signal(signal.SIGKILL)
            break
    proc.wait()
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return done, total, time.perf_counter() - t0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=512)
    p.add_argument("--duration", type=float, default=1.0, help="record per case, s")
    p.add_argument("--sample-rate", type=float, default=51200.0)
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)

    from distributed import Client, LocalCluster

    from jgear.sweep import load_sweep, run_sweep

    work = Path(tempfile.mkdtemp(prefix="jgear-sweep-bench-"))
    f = work / "bench.toml"
    f.write_text(SWEEP.format(half=a.cases // 2, duration=a.duration, fs=a.sample_rate, batch=a.batch))
    spec = load_sweep(f)
    rows = []

    t0 = time.perf_counter()
    s = run_sweep(spec, work / "local.zarr", progress=False)
    wall = time.perf_counter() - t0
    rows.append(("local (1 process, XLA on all cores)", s, wall))
    print(f"local: {wall:.1f} s, split {s['time']}", flush=True)  # the table follows once every path has run

    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        t0 = time.perf_counter()
        s = run_sweep(spec, work / "dask.zarr", client=client, progress=False)
        wall = time.perf_counter() - t0
    rows.append((f"Dask LocalCluster ({a.workers} workers × 1 thread)", s, wall))

    n = spec.cases()["kind"].size
    print(f"{n} cases of {a.duration:g} s at {a.sample_rate:g} Hz, batch {a.batch}, {os.cpu_count()} cores")
    print(f"{'path':<42} {'wall s':>8} {'cases/h':>9} {'case-s/h':>9} {'prepare':>8} {'solve':>8} {'write':>8}")
    for name, s, wall in rows:
        t = s["time"]
        print(f"{name:<42} {wall:8.1f} {n / wall * 3600:9.0f} {n * a.duration / wall * 3600:9.0f} "
              f"{t['prepare']:8.1f} {t['solve']:8.1f} {t['write']:8.1f}")
    print("(Dask: prepare/solve/write are summed over the workers; the solve includes each worker's compile)")
    print(f"Dask store equals the local store: {equal_stores(work / 'local.zarr', work / 'dask.zarr')}")

    done, total, rerun = killed_and_rerun(f, work / "killed.zarr")
    same = equal_stores(work / "local.zarr", work / "killed.zarr")
    print(f"SIGKILL at {done}/{total} cases written, rerun {rerun:.1f} s: store equals the uninterrupted one: {same}")


if __name__ == "__main__":
    main()
