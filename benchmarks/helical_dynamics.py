"""Benchmark: 1 s of the 13-DOF helical example system (34/52, β 15°, 100 N m, 6000 rpm, 8 slices, healthy, with
Xu–Kahraman friction) sampled at 51.2 kHz, jgear against scipy ``solve_ivp`` on the same vector field.

Side by side, each with the max |difference| of the dynamic mesh force and of the housing y acceleration against a
reference (jgear, Tsit5 on the jump-aligned grid with 8 steps per sample):

* jgear Tsit5 on the jump-aligned grid, 2 steps per sample (``GridStepping``; explicit, no error control);
* jgear Kvaerno5 (implicit, stiff-capable) with a PID controller (rtol 1e-6, atol 1e-9), told the jump times;
* scipy ``solve_ivp`` Radau and LSODA (rtol 1e-6, atol 1e-9) with the model's jitted right-hand side and jitted
  Jacobian (``jax.jacfwd``) called from scipy, one call per evaluation.

jgear times exclude compilation (a first call) and block on the result. Every slice of every tooth pair enters and
leaves contact once per mesh cycle: 2 × 8 × 3400 = 54,400 stiffness jumps per second, which the grid holds and the
adaptive solvers must find by rejection (jgear's controller is told them).

scipy's implicit solvers take minutes per 0.1 s here (Radau about 55 min for 1 s on a 2-core CPU): with
``--scipy-duration D`` they integrate the first D s only, compared with the reference over those D s, and their time
is also shown scaled to the full duration (the cost per simulated second is steady after the first mesh cycles).

Run:  python benchmarks/helical_dynamics.py [--duration 1.0] [--scipy-duration D] [--skip-kvaerno] [--skip-scipy]
"""

from __future__ import annotations

import argparse
import time

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp

import jgear  # noqa: F401  (float64)
from jgear.dynamics import AdaptiveStepping, GridStepping, aligned_grid, helical_example_system, simulate
from jgear.dynamics._mesh_interface import prepare

FS = 51200.0
CH = ("dynamic_mesh_force", "housing_y_acceleration")


def timed(fn, *args):
    out = fn(*args)  # compile
    jax.block_until_ready(out)
    t = time.perf_counter()
    out = fn(*args)
    jax.block_until_ready(out)
    return time.perf_counter() - t, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--skip-kvaerno", action="store_true")
    ap.add_argument("--skip-scipy", action="store_true")
    ap.add_argument("--scipy-duration", type=float, default=None, help="integrate scipy over the first D s only")
    a = ap.parse_args()
    model = prepare(helical_example_system(n_slices=8))
    n = int(round(a.duration * FS))
    ts = np.arange(n) / FS
    jumps = model.jump_times(n / FS)
    rows = []

    def grid_run(steps):
        grid = aligned_grid(ts, FS, steps, jumps)
        stepping = GridStepping(grid=grid, solver=diffrax.Tsit5())
        return eqx.filter_jit(lambda m: simulate(m, a.duration, FS, 0.0, stepping, channels=CH))

    _, ref = timed(grid_run(8), model)
    ref = {k: np.asarray(v) for k, v in ref.channels.items()}

    def row(name, seconds, channels, steps, span=a.duration):
        m = np.asarray(channels[CH[0]]).shape[0]
        d = [float(np.max(np.abs(np.asarray(channels[c]) - ref[c][:m]))) for c in CH]
        per = seconds * a.duration / span
        rows.append((name if span == a.duration else f"{name}, first {span:g} s", seconds, per, steps, *d))
        print(f"{rows[-1][0]:56s} {seconds:9.3f} s ({per:9.3f} s per {a.duration:g} s)  steps {steps:>8}  "
              f"max|ΔF| {d[0]:.3e} N  max|Δa_y| {d[1]:.3e} m/s²", flush=True)

    sec, r = timed(grid_run(2), model)
    row("jgear Tsit5, jump-aligned grid, 2/sample", sec, r.channels, int(r.steps))
    if not a.skip_kvaerno:
        ctrl = diffrax.PIDController(rtol=1e-6, atol=1e-9, dtmin=1e-12)
        kvaerno = AdaptiveStepping(solver=diffrax.Kvaerno5(), controller=ctrl, jump_ts=jumps, max_steps=64 * n + 4096)
        run = eqx.filter_jit(lambda m: simulate(m, a.duration, FS, stepping=kvaerno, channels=CH))
        sec, r = timed(run, model)
        row("jgear Kvaerno5 + PID (rtol 1e-6), jump_ts", sec, r.channels, int(r.steps))
    if not a.skip_scipy:
        f = jax.jit(lambda t, y: model(t, y))
        jac = jax.jit(jax.jacfwd(lambda t, y: model(t, y), argnums=1))
        rhs = lambda t, y: np.asarray(f(t, y))
        jf = lambda t, y: np.asarray(jac(t, y))
        y0 = np.asarray(model.initial_state())
        rhs(0.0, y0), jf(0.0, y0)  # compile
        chans = jax.jit(lambda t, y: model.channels(t, y))
        span = a.duration if a.scipy_duration is None else min(a.scipy_duration, a.duration)
        m = int(round(span * FS))
        for method in ("Radau", "LSODA"):
            t = time.perf_counter()
            sol = solve_ivp(rhs, (0.0, m / FS), y0, method=method, t_eval=ts[:m], rtol=1e-6, atol=1e-9, jac=jf)
            sec = time.perf_counter() - t
            if not sol.success:
                print(method, "failed:", sol.message)
                continue
            out = chans(jnp.asarray(ts[:m]), jnp.asarray(sol.y.T))
            row(f"scipy solve_ivp {method} (rtol 1e-6), jitted RHS+jac", sec, {c: out[c] for c in CH}, int(sol.nfev),
                span)
    print(f"\n| solver | time (s) | time per {a.duration:g} s | steps (scipy: RHS calls) | max abs ΔF (N) | "
          "max abs Δa_y (m/s²) |\n|---|---|---|---|---|---|")
    for name, sec, per, steps, d0, d1 in rows:
        print(f"| {name} | {sec:.3f} | {per:.3f} | {steps} | {d0:.3e} | {d1:.3e} |")


if __name__ == "__main__":
    main()
