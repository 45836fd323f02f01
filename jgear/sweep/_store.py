"""The fault database: an xarray Dataset in a chunked Zarr store, written batch by batch and resumable.

Layout (dimension ``case``, chunked by the sweep's batch size): the parameters (``kind``, ``severity``,
``speed_rpm``, ``torque``; written when the store is made), and per case ``tsa_pinion`` / ``tsa_gear`` (one
revolution of each shaft), ``order_spectrum_pinion`` / ``_gear`` (amplitude per shaft order), one variable per
indicator with a ``shaft`` dimension, ``sidebands`` (case, shaft, harmonic, sideband), ``solver_result`` and
``completed``. A batch writes its region of the data variables first and its ``completed`` flags after; Zarr's
local store writes each chunk atomically (temporary file + rename), so a batch killed mid-write is simply redone on
the next run, and nothing is counted twice. The store is first built under a temporary name and renamed into place.

Every array has a data type the Zarr v3 specification defines (floats, integers, and the ``shaft`` names as
variable-length UTF-8 strings, not NumPy's fixed-length UTF-32, which Zarr v3 does not specify); the group's
metadata is also consolidated (``zarr.json`` of the group), which readers that do not know it simply ignore, so
``xarray.open_zarr`` opens the store without a warning.
"""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path

import numpy as np

from ..errors import CaseError
from ..io import atomic_write
from ._batch import HARMONICS, INDICATORS, SHAFTS, SIDEBANDS, BatchRunner

UNITS = {"severity": "SI (see attrs severity_keys)", "speed_rpm": "rpm", "torque": "N m", "order": "shaft order"}


def _names(names) -> np.ndarray:
    """Strings as an object array: xarray stores it as Zarr v3's variable-length UTF-8 ``string`` data type (a
    list or a ``<U`` array would become the unspecified fixed-length UTF-32 one)."""
    return np.array(list(names), dtype=object)


def _write_template(ds, path: Path) -> None:
    """The store's metadata (no data), consolidated. Zarr notes that consolidated metadata is not yet part of the
    v3 specification; it is an addition readers may ignore (the arrays' own metadata is complete), so that one
    notice is not passed on."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Consolidated metadata is currently not part",
                                category=UserWarning)
        ds.to_zarr(path, compute=False, mode="w", consolidated=True)


def _template(runner: BatchRunner):
    import dask.array as da
    import xarray as xr

    import jgear

    spec, c = runner.spec, runner.cases
    n, b = c["kind"].size, spec.batch_size
    chan_units = "m/s^2" if spec.channel.endswith("acceleration") else ("m/s" if spec.channel.endswith("velocity") else
                                                                         "N" if "force" in spec.channel else "m")

    def empty(shape, dtype=float, fill=np.nan):
        return da.full((n,) + shape, fill, dtype=dtype, chunks=(b,) + shape)

    data = {
        "kind": ("case", c["kind"], {"flag_values": list(range(len(spec.kinds))),
                                     "flag_meanings": " ".join(k.name for k in spec.kinds)}),
        "severity": ("case", c["severity"], {"units": "SI", "long_name": "the kind's swept key (attrs severity_keys)"}),
        "speed_rpm": ("case", c["speed_rpm"], {"units": "rpm"}),
        "torque": ("case", c["torque"], {"units": "N m", "long_name": "pinion torque"}),
        "solver_result": ("case", empty((), np.int32, -1), {"long_name": "diffrax result code (0: successful)"}),
        "completed": ("case", empty((), np.int8, 0), {"long_name": "1 once the case is written"}),
        "sidebands": (("case", "shaft", "harmonic", "sideband"), empty((2, HARMONICS, 2 * SIDEBANDS + 1)),
                      {"units": chan_units, "long_name": "TSA amplitude at order n·z + k of each shaft"}),
    }
    coords = {"shaft": _names(SHAFTS), "harmonic": np.arange(1, HARMONICS + 1),
              "sideband": np.arange(-SIDEBANDS, SIDEBANDS + 1)}
    for shaft, spr in zip(SHAFTS, runner.spr, strict=True):
        data[f"tsa_{shaft}"] = ((("case", f"{shaft}_angle")), empty((spr,)),
                                {"units": chan_units, "long_name": f"time-synchronous average, one {shaft} revolution"})
        m = runner.max_order[shaft] + 1
        data[f"order_spectrum_{shaft}"] = (("case", f"{shaft}_order"), empty((m,)),
                                           {"units": chan_units, "long_name": f"TSA amplitude per {shaft} order"})
        coords[f"{shaft}_angle"] = ((f"{shaft}_angle",), np.arange(spr) * 360.0 / spr, {"units": "deg"})
        coords[f"{shaft}_order"] = np.arange(m)
    for name in INDICATORS:
        units = chan_units if name in ("rms", "peak") else "1"
        data[name] = (("case", "shaft"), empty((2,)), {"units": units})
    ds = xr.Dataset({k: (v[0], v[1], v[2]) for k, v in data.items()}, coords=coords)
    ds.attrs.update({
        "title": "jgear fault database", "jgear_version": jgear.__version__, "sweep_digest": spec.digest,
        "sweep": spec.text, "case": spec.case_text, "channel": spec.channel, "channel_units": chan_units,
        "sample_rate_hz": spec.sample_rate, "duration_s": spec.duration, "noise_snr_db": spec.noise_snr_db,
        "teeth": list(runner.sm.teeth), "kinds": [k.name for k in spec.kinds],
        "severity_keys": [k.severity or "" for k in spec.kinds],
        "oversampling": runner.R, "solver_steps_per_sample": runner.R * runner.steps,
        "indicators": "Zakrajsek, Townsend & Decker 1993 (NASA TM-105950); Lebold et al. 2000",
    })
    return ds


def open_or_create(path: str | Path, runner: BatchRunner) -> np.ndarray:
    """Make the store (atomically) or check that an existing one holds this sweep; return the cases still to do."""
    import xarray as xr

    path = Path(path)
    if path.exists():
        try:
            ds = xr.open_zarr(path)
        except Exception as e:
            raise CaseError(f"{path}: exists and is not a readable Zarr store ({type(e).__name__}); "
                            f"remove it") from None
        if ds.attrs.get("sweep_digest") != runner.spec.digest:
            raise CaseError(f"{path}: holds another sweep (digest {ds.attrs.get('sweep_digest')!r}, this one "
                            f"{runner.spec.digest!r}); choose another --out or remove it")
        done = np.asarray(ds["completed"].values)
        return np.flatnonzero(done != 1)
    tmp = path.with_name(path.name + f".partial-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        _write_template(_template(runner), tmp)
        os.replace(tmp, path)
    except BaseException:  # nothing left behind: the store appears whole or not at all
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return np.arange(runner.cases["kind"].size)


def write_batch(path: str | Path, start: int, out: dict[str, np.ndarray]) -> None:
    """Write one batch's results at cases [start, start + size): the data, then the ``completed`` flags."""
    import xarray as xr

    size = out["solver_result"].shape[0]
    region = {"case": slice(start, start + size)}
    data = {"solver_result": ("case", out["solver_result"].astype(np.int32))}
    for shaft in SHAFTS:
        data[f"tsa_{shaft}"] = (("case", f"{shaft}_angle"), out[f"tsa_{shaft}"])
        data[f"order_spectrum_{shaft}"] = (("case", f"{shaft}_order"), out[f"order_spectrum_{shaft}"])
    data["sidebands"] = (("case", "shaft", "harmonic", "sideband"),
                         np.stack([out[f"sidebands_{s}"] for s in SHAFTS], axis=1))
    ind = np.stack([out[f"indicators_{s}"] for s in SHAFTS], axis=1)  # (case, shaft, indicator)
    for j, name in enumerate(INDICATORS):
        data[name] = (("case", "shaft"), ind[:, :, j])
    xr.Dataset(data).to_zarr(path, region=region, mode="r+", consolidated=False)
    xr.Dataset({"completed": ("case", np.ones(size, np.int8))}).to_zarr(path, region=region, mode="r+",
                                                                           consolidated=False)


def batches(pending: np.ndarray, batch_size: int, n_cases: int) -> list[tuple[int, np.ndarray]]:
    """The chunk-aligned batches that hold pending cases: (start, case indices of the whole chunk)."""
    starts = np.unique(np.asarray(pending) // batch_size) * batch_size
    return [(int(s), np.arange(s, min(s + batch_size, n_cases))) for s in starts]


def export_netcdf(store: str | Path, out: str | Path) -> None:
    """Write the store as one NetCDF-4 file (h5netcdf), atomically."""
    import xarray as xr

    out = Path(out)
    ds = xr.open_zarr(store)
    if int(ds["completed"].sum()) != ds.sizes["case"]:
        raise CaseError(f"{store}: the sweep is not complete; run it to the end before exporting")
    data = ds.load()
    atomic_write(out, lambda tmp: data.to_netcdf(tmp, engine="h5netcdf"))  # nothing left behind on failure
