"""Running a sweep: locally (batches sharded over the local devices) or on a Dask distributed cluster (each task a
whole jitted batch, written by the worker into its own chunk of the store)."""

from __future__ import annotations

import functools
import time
from pathlib import Path

import numpy as np

from ._spec import SweepSpec, parse_sweep, spec_to_dict
from ._store import batches, open_or_create, write_batch


@functools.lru_cache(maxsize=4)
def _runner(text: str, source: str, base: str | None):
    from ._batch import BatchRunner

    return BatchRunner(parse_sweep(text, source, None if base is None else Path(base)))


def run_batch_task(spec_dict: dict, store: str, start: int, indices: list[int]) -> dict:
    """One unit of work (a Dask task, or the local loop): run the cases, write their chunk, return timings."""
    return _run_local(_runner(spec_dict["text"], spec_dict["source"], spec_dict["base"]), store, start,
                      np.asarray(indices))


def run_sweep(spec: SweepSpec, out: str | Path, scheduler: str | None = None, progress: bool = True,
              client=None) -> dict:
    """Run (or resume) ``spec`` into the Zarr store ``out``. ``scheduler``: a Dask scheduler address (or pass a
    ``distributed.Client``). Returns a summary: cases, batches run, failed cases, and the time split
    (prepare / solve / write / total, seconds)."""
    from tqdm.auto import tqdm

    from ._batch import BatchRunner

    runner = BatchRunner(spec) if scheduler is None and client is None else None
    if runner is None:  # the driver still checks everything and makes the store, but compiles nothing
        runner = _runner(spec.text, spec.source, spec_to_dict(spec)["base"])
    pending = open_or_create(out, runner)
    n = runner.cases["kind"].size
    todo = batches(pending, spec.batch_size, n)
    t0 = time.perf_counter()
    split = {"prepare": 0.0, "solve": 0.0, "write": 0.0}
    failed: list[int] = []
    bar = tqdm(total=n, initial=n - sum(len(i) for _, i in todo), unit="case", disable=not progress,
               desc=Path(out).name)
    d = spec_to_dict(spec)
    if scheduler is None and client is None:
        _runner.cache_clear()
        for start, idx in todo:
            t = _run_local(runner, str(out), start, idx)
            _account(t, split, failed)
            bar.update(len(idx))
    else:
        from distributed import Client, as_completed

        own = client is None
        client = Client(scheduler) if own else client
        try:
            futures = [client.submit(run_batch_task, d, str(Path(out).resolve()), start, [int(i) for i in idx],
                                     key=f"jgear-batch-{spec.digest}-{start}", pure=False) for start, idx in todo]
            sizes = {f.key: len(idx) for f, (_, idx) in zip(futures, todo)}
            for f in as_completed(futures):
                _account(f.result(), split, failed)
                bar.update(sizes[f.key])
        finally:
            if own:
                client.close()
    bar.close()
    split["total"] = time.perf_counter() - t0
    return {"cases": n, "batches_run": len(todo), "failed": sorted(failed), "time": split}


def _run_local(runner, store, start, idx):
    """Run the cases ``idx`` and write them (data, then their completed flags)."""
    out, timing = runner.run(idx)
    t0 = time.perf_counter()
    write_batch(store, start, out)
    timing["write"] = time.perf_counter() - t0
    timing["failed"] = [int(i) for i, r in zip(idx, out["solver_result"]) if r != 0]
    return timing


def _account(t, split, failed):
    for k in ("prepare", "solve", "write"):
        split[k] += t[k]
    failed += t["failed"]
