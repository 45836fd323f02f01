"""The fault database as a learning dataset: name the fault kind and regress its severity on severities
the networks never saw.

1. ``jgear sweep`` builds a database: healthy, a pinion root crack, a pinion pit and a tip profile error on one pinion
   tooth, each a Latin hypercube over severity × speed (2400–3000 rpm) × torque (10–30 N m), 30 dB sensor noise,
   0.3 s records.
2. Features per case: the logarithms of the 13 condition indicators of both shafts' TSA, the sideband table
   normalised by its mesh harmonic, and the operating point (speed, torque; a user knows them).
3. Split by severity, not at random: for each faulty kind the cases whose normalised severity falls in the bands
   [0.25, 0.375) and [0.625, 0.75) are held out, so the test severities lie between the trained ones (healthy cases
   are split at random in the same proportion).
4. A random-forest classifier of the kind and one random-forest regressor per faulty kind (the normalised
   severity), scikit-learn.

Run: ``python examples/fault_learning.py [--samples 48] [--db fault_db.zarr]``; it prints the held-out accuracy,
the confusion matrix and the R² per kind.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

SWEEP = """
[sweep]
design = "latin_hypercube"
samples = {samples}
seed = {seed}
speed_rpm = [2400.0, 3000.0]
torque = [10.0, 30.0]
duration = 0.3
transient = 0.02
sample_rate = 12800.0
noise_snr_db = 30.0
batch_size = 16

[[kind]]
name = "healthy"

[[kind]]
name = "crack"
fault = {{kind = "crack", member = "pinion", tooth = 0, angle_deg = 45.0}}
severity = "depth"
levels = [0.5e-3, 3.0e-3]

[[kind]]
name = "pitting"
fault = {{kind = "pitting", member = "pinion", tooth = 0, shape = "rectangular", position = 0.0028, length = 0.002, \
width = 0.004, depth = 0.0003}}
severity = "width"
levels = [0.004, 0.016]

[[kind]]
name = "profile_error"
fault = {{kind = "profile_error", member = "pinion", tooth = 0, shape = "tip", amplitude = 5e-6}}
severity = "amplitude"
levels = [3e-6, 15e-6]
"""


def build_database(path: str | Path, samples: int = 48, seed: int = 0, progress: bool = True,
                   oversampling: int | None = None):
    """Run (or resume) the sweep into ``path`` and open it as an xarray Dataset. ``oversampling``: the sweep's
    (default "auto": 8 at 12.8 kHz for this pair)."""
    import xarray as xr

    from jgear.sweep import parse_sweep, run_sweep

    text = SWEEP.format(samples=samples, seed=seed)
    if oversampling is not None:
        text = text.replace("batch_size = 16", f"batch_size = 16\noversampling = {oversampling}")
    spec = parse_sweep(text)
    run_sweep(spec, path, progress=progress)
    return xr.open_zarr(path).load(), spec


def features(ds) -> tuple[np.ndarray, list[str]]:
    """(cases, features) array: log indicators per shaft, log sidebands / mesh harmonic, speed, torque."""
    from jgear.sweep import INDICATORS

    cols, names = [], []
    for name in INDICATORS:
        for s, shaft in enumerate(ds["shaft"].values):
            cols.append(np.log(np.abs(ds[name].values[:, s]) + 1e-30))
            names.append(f"log_{name}_{shaft}")
    sb = ds["sidebands"].values  # (case, shaft, harmonic, sideband)
    centre = sb.shape[-1] // 2
    rel = np.log(sb + 1e-30) - np.log(sb[..., centre:centre + 1] + 1e-30)
    for s in range(sb.shape[1]):
        for h in range(sb.shape[2]):
            for k in range(sb.shape[3]):
                if k != centre:
                    cols.append(rel[:, s, h, k])
                    names.append(f"sideband_{ds['shaft'].values[s]}_{h + 1}_{k - centre:+d}")
    # the spectral envelope of the fault's pulse: the mean order amplitude between consecutive mesh harmonics
    # (a crack's long stiffness loss, a pit's short one and a tip error at engagement have different envelopes)
    teeth = ds.attrs["teeth"]
    for shaft, z in zip(ds["shaft"].values, teeth):
        spec_ = ds[f"order_spectrum_{shaft}"].values
        mesh = spec_[:, z]
        for k in range((spec_.shape[1] - 1) // z):
            band = spec_[:, k * z + 1:(k + 1) * z]
            cols.append(np.log(band.mean(1) + 1e-30) - np.log(mesh + 1e-30))
            names.append(f"band_{shaft}_{k}")
    cols += [np.log(ds["speed_rpm"].values), np.log(ds["torque"].values)]
    names += ["log_speed_rpm", "log_torque"]
    return np.stack(cols, axis=1), names


def normalised_severity(ds, spec) -> np.ndarray:
    """Each case's severity as a fraction of its kind's range (0 for healthy)."""
    kind = ds["kind"].values
    u = np.zeros(kind.size)
    for i, k in enumerate(spec.kinds):
        if k.fault is not None:
            lo, hi = k.levels[0], k.levels[-1]
            u[kind == i] = (ds["severity"].values[kind == i] - lo) / (hi - lo)
    return u


def held_out(kind: np.ndarray, u: np.ndarray, healthy: int = 0, seed: int = 0) -> np.ndarray:
    """True for the test cases: faulty cases with severity in the bands [0.25, 0.375) and [0.625, 0.75) of their
    range; a random quarter of the healthy cases."""
    band = np.floor(np.clip(u, 0, 1 - 1e-12) * 8).astype(int)
    test = np.isin(band, (2, 5))
    h = np.flatnonzero(kind == healthy)
    rng = np.random.default_rng(seed)
    test[h] = False
    test[rng.choice(h, size=max(1, h.size // 4), replace=False)] = True
    return test


def train_classifier(x, y, seed: int = 0):
    """A random forest (scikit-learn, 300 trees): robust on a few hundred cases of tabular features, where an MLP
    overfits (an equinox MLP reached 88–92 % on the same split)."""
    from sklearn.ensemble import RandomForestClassifier

    return RandomForestClassifier(300, random_state=seed).fit(x, y).predict


def train_regressor(x, y, seed: int = 0):
    """A random-forest regressor (300 trees) of the normalised severity."""
    from sklearn.ensemble import RandomForestRegressor

    return RandomForestRegressor(300, random_state=seed).fit(x, y).predict


def r2(y, p) -> float:
    return float(1.0 - np.sum((y - p) ** 2) / np.sum((y - np.mean(y)) ** 2))


def learn(ds, spec, seed: int = 0) -> dict:
    """Train on the database and score on the held-out severities: accuracy, confusion matrix, R² per kind."""
    x, _ = features(ds)
    kind = ds["kind"].values.astype(int)
    ok = ds["solver_result"].values == 0
    x, kind, u = x[ok], kind[ok], normalised_severity(ds, spec)[ok]
    test = held_out(kind, u, seed=seed)
    mu, sd = x[~test].mean(0), x[~test].std(0) + 1e-12
    z = (x - mu) / sd
    names = [k.name for k in spec.kinds]
    predict = train_classifier(z[~test], kind[~test], seed)
    pred = predict(z[test])
    confusion = np.zeros((len(names), len(names)), int)
    np.add.at(confusion, (kind[test], pred), 1)
    out = {"accuracy": float(np.mean(pred == kind[test])), "confusion": confusion, "kinds": names,
           "n_train": int((~test).sum()), "n_test": int(test.sum()), "r2": {}}
    for i, k in enumerate(spec.kinds):
        if k.fault is None:
            continue
        tr, te = (~test) & (kind == i), test & (kind == i)
        reg = train_regressor(z[tr], u[tr], seed)
        out["r2"][k.name] = r2(u[te], reg(z[te]))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=48, help="Latin hypercube cases per kind (default 48)")
    p.add_argument("--oversampling", type=int, default=None, help="the sweep's oversampling (default: auto)")
    p.add_argument("--db", default="fault_db.zarr", help="the database (built if absent, resumed if partial)")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    ds, spec = build_database(a.db, a.samples, a.seed, oversampling=a.oversampling)
    res = learn(ds, spec, a.seed)
    print(f"held-out severities: {res['n_test']} test cases, {res['n_train']} training cases")
    print(f"fault-kind accuracy: {100 * res['accuracy']:.1f} %")
    print("confusion (rows: true, columns: predicted): " + ", ".join(res["kinds"]))
    print(res["confusion"])
    for k, v in res["r2"].items():
        print(f"severity R² {k}: {v:.3f}")
    return res


if __name__ == "__main__":
    main()
