"""Model-updating benchmark: the 8-parameter support fit by each optimiser, against scipy.

The problem: the 2-DOF support of the cylindrical-gear fault study (per bearing k_xx = 3e7, k_yy = 2e8 N/m,
cross-coupling +20 % / −30 %, ζ = 2 % / 5 %, cross damping 10 % / 20 %, m = 5 kg), its 2×2 accelerance at 300 log-spaced
frequencies with 2 % complex noise, and the residual of :mod:`jgear.updating._error` in the θ parameterisation of
:class:`~jgear.updating.SupportParameterisation` (log direct terms, scaled signed cross terms). Every optimiser
starts from the same θ₀ and minimises the same residual:

* optax Adam (projected, decaying step), optax Adam (200 steps) → L-BFGS, optax L-BFGS (zoom line search);
* optimistix Levenberg–Marquardt (``optx.least_squares``);
* ``scipy.optimize.least_squares`` (method "trf" and "lm") with the residual and its Jacobian as jitted JAX
  functions (NumPy in and out) — the same residual, a compiled function call per evaluation;
* and the full :func:`~jgear.updating.fit_support` (multi-start grid + LM) from a guess 10× off.

Times are medians of repeated calls, compilation excluded (one warm-up call), ``block_until_ready``. Iterations:
optax steps (L-BFGS: iterations, each with its line search), optimistix steps (accepted + rejected), scipy
residual evaluations (nfev) / Jacobian evaluations. Errors: the largest relative error of the direct stiffness, the
cross stiffness and the damping against the truth, the FRF error E = ½ Σ r² / n reached, and the largest relative
distance to the best (lowest-E) optimum found.

Run:  python benchmarks/updating.py [--start near|far] [--repeat N]
      (near: θ₀ a factor 1.5–2 off every direct term, no coupling; far: a factor 10 off)
"""

from __future__ import annotations

import argparse
import math
import time

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import least_squares

import jgear  # noqa: F401  (float64)
from jgear.updating import (
    MeasuredFRF,
    SupportParameterisation,
    SupportParams,
    fit_support_jit,
    residual_weight,
    run_adam,
    run_adam_lbfgs,
    run_lbfgs,
    run_lm,
    support_frf,
)
from jgear.updating._error import complex_residual

MASS = 5.0


def problem(seed=0, n=300):
    kxx, kyy = 3e7, 2e8
    cxx, cyy = 0.02 * math.sqrt(2 * kxx * MASS), 0.05 * math.sqrt(2 * kyy * MASS)
    sk, sc = math.sqrt(kxx * kyy), math.sqrt(cxx * cyy)
    truth = SupportParams.from_values(kxx, kyy, cxx, cyy, MASS, 0.2 * sk, -0.3 * sk, 0.1 * sc, 0.2 * sc)
    fn = np.sqrt(2 * np.array([kxx, kyy]) / MASS) / (2 * np.pi)
    f = np.geomspace(0.3 * fn.min(), 2.5 * fn.max(), n)
    a = np.asarray(support_frf(truth, f))
    rng = np.random.default_rng(seed)
    a = a * (1 + 0.02 * (rng.normal(size=a.shape) + 1j * rng.normal(size=a.shape)) / math.sqrt(2))
    return truth, MeasuredFRF.from_arrays(f, a)


def timed(fn, *args, repeat=5):
    out = jax.block_until_ready(fn(*args))  # compile
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = jax.block_until_ready(fn(*args))
        ts.append(time.perf_counter() - t)
    return out, float(np.median(ts))


def errors(values, truth, reference):
    v, t = np.asarray(values), np.asarray(truth.values())
    rel = np.abs(v / t - 1)
    ref = np.max(np.abs(v - np.asarray(reference)) / np.abs(np.asarray(reference)))
    return rel[[0, 3]].max(), rel[[1, 2]].max(), rel[4:].max(), ref


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--start", choices=("near", "far"), default="near")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    truth, meas = problem()
    factor = (np.array([1.8, 0, 0, 0.6, 2.0, 0, 0, 0.5]) if args.start == "near"
              else np.array([10, 0, 0, 0.1, 10, 0, 0, 0.1]))
    guess = SupportParams.from_vector(np.asarray(truth.values()) * factor, MASS)
    param = SupportParameterisation.about(guess)
    theta0 = param.theta(guess)
    lo, hi = jnp.full(8, -30.0), jnp.full(8, 30.0)
    weight = residual_weight(meas)

    def residual(theta, m):
        return complex_residual(support_frf(param.params(theta), m.frequency), m, weight)

    runs = {
        "optax Adam": jax.jit(lambda th, m: run_adam(residual, th, m, lo, hi, max_steps=20000)),
        "optax Adam → L-BFGS": jax.jit(lambda th, m: run_adam_lbfgs(residual, th, m, lo, hi, max_steps=2000)),
        "optax L-BFGS": jax.jit(lambda th, m: run_lbfgs(residual, th, m, lo, hi, max_steps=2000)),
        "optimistix LM": jax.jit(lambda th, m: run_lm(residual, th, m)),
    }
    results = {}
    for name, fn in runs.items():
        (theta, steps, ok), t = timed(fn, theta0, meas, repeat=args.repeat)
        results[name] = (param.values(theta), int(steps), bool(ok), t)

    res_np = jax.jit(lambda th: residual(th, meas))
    jac_np = jax.jit(jax.jacfwd(lambda th: residual(th, meas)))
    res_np(theta0).block_until_ready(), jac_np(theta0).block_until_ready()
    for method in ("trf", "lm"):
        kw = dict(fun=lambda th: np.asarray(res_np(jnp.asarray(th))), x0=np.asarray(theta0),
                  jac=lambda th: np.asarray(jac_np(jnp.asarray(th))), method=method, xtol=1e-12, ftol=1e-12,
                  gtol=1e-12)
        ts = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            sol = least_squares(**kw)
            ts.append(time.perf_counter() - t)
        steps = f"{sol.nfev} / {sol.njev}" if sol.njev is not None else f"{sol.nfev}"
        results[f"scipy least_squares ({method})"] = (param.values(jnp.asarray(sol.x)), steps, bool(sol.success),
                                                    float(np.median(ts)))

    far = SupportParams.from_vector(np.asarray(truth.values()) * np.array([10, 10, 10, 0.1, 10, 10, 10, 0.1]), MASS)
    fit, t = timed(lambda m, g: fit_support_jit(m, g, method="lm"), meas, far, repeat=args.repeat)
    results["fit_support (grid + 8 LM starts), guess 10× off"] = (fit.values, int(fit.steps), bool(fit.converged), t)

    n_res = float(2 * jnp.sum(meas.weight > 0))
    error = jax.jit(lambda th: 0.5 * jnp.sum(residual(th, meas) ** 2) / n_res)
    losses = {name: float(error(param.theta(SupportParams.from_vector(v, MASS)))) for name, (v, *_) in results.items()}
    reference = results[min(losses, key=losses.get)][0]
    print(f"8-parameter support fit, 300 frequencies × 4 channels, 2 % noise, start '{args.start}' "
          f"(θ₀ = factor {factor.tolist()} of the truth); device {jax.devices()[0].platform}\n")
    print("| optimiser | time (ms) | iterations | converged | FRF error E | max rel. err. k direct | k cross | damping "
          "| vs best optimum |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, (values, steps, ok, t) in results.items():
        ed, ec, eda, ref = errors(values, truth, reference)
        print(f"| {name} | {1e3 * t:.1f} | {steps} | {'yes' if ok else 'no'} | {losses[name]:.4e} | {ed:.2e} "
              f"| {ec:.2e} | {eda:.2e} | {ref:.1e} |")


if __name__ == "__main__":
    main()
