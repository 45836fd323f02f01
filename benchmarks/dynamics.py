"""Dynamics benchmark: the 6-DOF pair (23/84, m 2, b 20, 1500 rpm, 20 N m, support 1e8 N/m) sampled at 51.2 kHz.

Side by side in one run, each with its relative RMS error of the pinion y acceleration against a tight jgear
reference (adaptive Dopri8, rtol 1e-12, told the jump times):

* scipy ``solve_ivp`` (DOP853, rtol 1e-8, one case at a time, NumPy right-hand side with the same tabulated stiffness);
* jgear adaptive Dopri8 (rtol 1e-8): not told the jumps, told them (``AdaptiveStepping(jump_ts=...)``), and with a
  smooth stiffness (the table's Fourier series up to H mesh harmonics) instead of the jumping one;
* jgear on the jump-aligned fixed grid (Dopri8, ``GridStepping(steps_per_sample=2)``): one case, and a batch of
  crack depths (``jax.lax.map`` over vmapped chunks of 64) against the vmapped adaptive solve;
* the cost of one gradient of the RMS acceleration with respect to the support stiffness (reverse and forward mode);
* the arithmetic floor: XLA's flop count of one vector-field evaluation × evaluations, beside the measured time.

Run:  python benchmarks/dynamics.py [--quick] [--host-devices N]
      (quick: 0.02 s records, batch of 16; full: 1 s, batch of 256; --host-devices 2 also shards the grid batch over
      two XLA host devices, i.e. both cores of a 2-core machine, while scipy runs on one)
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

if "--host-devices" in sys.argv:  # must be set before jax is imported
    os.environ["XLA_FLAGS"] = (
        f"--xla_force_host_platform_device_count={int(sys.argv[sys.argv.index('--host-devices') + 1])}"
    )

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp

import jgear
from jgear import GearPair
from jgear.dynamics import AdaptiveStepping, BendingTorsionPair, GridStepping, MeshInterface, simulate
from jgear.dynamics._mesh_interface import prepare
from jgear.faults import RootCrack
from jgear.stiffness import AbstractMeshStiffness, MeshStiffness, tabulate

FS = 51200.0
ACC = ("pinion_y_acceleration",)


def model_for(pair, depth):
    mesh = MeshStiffness(pair, faults=(RootCrack("pinion", 0, depth),))
    return BendingTorsionPair(MeshInterface(tabulate(mesh), 84 / 23), (0.22, 1.9), (4.86e-5, 3.51e-3), pair.base_radius,
                              1e8, 1e3, 20.0 / float(pair.base_radius[0]), 1500 * 2 * math.pi / 60, 0.05, 0.0, 23)


class FourierStiffness(AbstractMeshStiffness):
    """A smooth stand-in for the jumping table: its Fourier series over a pinion revolution up to H mesh harmonics."""

    coeffs: jax.Array  # complex, harmonics 0 .. H z1

    def __init__(self, table, harmonics: int, z1: int = 23, n: int = 2**15):
        theta = 2 * np.pi * np.arange(n) / n
        c = np.fft.rfft(np.asarray(table(jnp.asarray(theta)))) / n
        self.coeffs = jnp.asarray(c[: harmonics * z1 + 1])

    def __call__(self, theta):
        m = jnp.arange(self.coeffs.size)
        ph = jnp.exp(1j * m * jnp.asarray(theta)[..., None])
        w = jnp.where(m == 0, 1.0, 2.0)
        return jnp.real((w * self.coeffs * ph).sum(-1))

    def contacts(self, theta):
        return self(theta)[..., None, None], jnp.zeros(jnp.shape(theta) + (1, 1))


def numpy_rhs(model):
    """The same equations in NumPy: the table's cubic Hermite rows, candidate pairs, supports, mesh force."""
    t = model.mesh.stiffness
    nodes, win = np.asarray(t.nodes), np.asarray(t.window)
    rows = [np.asarray(t.pinion)[:, 0], np.asarray(t.gear)[:, 0]]
    slopes = [np.asarray(t.pinion_slope)[:, 0], np.asarray(t.gear_slope)[:, 0]]
    hertz, pitch, P = float(t.hertz), float(t.pitch), t.max_pairs
    z = t.teeth
    h = nodes[1] - nodes[0]
    m, inertia, rb = (np.asarray(v) for v in (model.mass, model.inertia, model.base_radius))
    K, C = np.asarray(model.support_stiffness), np.asarray(model.support_damping)
    load, speed = float(model.load), float(model.speed)
    cm = float(model.mesh_damping)

    def herm(member, row, x):
        i = min(max(int((x - nodes[0]) // h), 0), nodes.size - 2)
        s = (x - nodes[i]) / h
        f0, f1 = rows[member][row, i], rows[member][row, i + 1]
        d0, d1 = slopes[member][row, i] * h, slopes[member][row, i + 1] * h
        return ((2 * s**3 - 3 * s**2 + 1) * f0 + (s**3 - 2 * s**2 + s) * d0 + (-2 * s**3 + 3 * s**2) * f1
                + (s**3 - s**2) * d1)

    def stiffness(theta):
        newest = math.floor((theta - win[0]) / pitch)
        k = 0.0
        for p in range(P):
            n = newest - p
            loc = theta - n * pitch
            if win[0] <= loc < win[1]:
                k += 1.0 / (hertz + herm(0, n % z[0], loc) + herm(1, n % z[1], loc))
        return k

    def rhs(tt, y):
        q, qd = y[:6], y[6:]
        delta = q[1] + rb[0] * q[2] - q[4] + rb[1] * q[5]
        rate = qd[1] + rb[0] * qd[2] - qd[4] + rb[1] * qd[5]
        f = stiffness(speed * tt) * delta + cm * rate
        xy = np.array([q[0:2], q[3:5]])
        vxy = np.array([qd[0:2], qd[3:5]])
        sup = np.einsum("mij,mj->mi", K, xy) + np.einsum("mij,mj->mi", C, vxy)
        acc = (np.array([[0.0, -f], [0.0, f]]) - sup) / m[:, None]
        return np.concatenate([qd, [acc[0, 0], acc[0, 1], rb[0] * (load - f) / inertia[0], acc[1, 0], acc[1, 1],
                                    rb[1] * (load - f) / inertia[1]]])

    return rhs


def rms_error(a, ref):
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(ref)) ** 2) / np.mean(np.asarray(ref) ** 2)))


def timed(f, *args):
    jax.block_until_ready(f(*args))
    t0 = time.perf_counter()
    out = jax.block_until_ready(f(*args))
    return time.perf_counter() - t0, out


def rhs_flops(model) -> float:
    model = prepare(model)
    y = model.initial_state()
    cost = jax.jit(lambda y: model(0.001, y)).lower(y).compile().cost_analysis()
    cost = cost[0] if isinstance(cost, (list, tuple)) else cost
    return float(cost.get("flops", float("nan")))


def main(quick: bool):
    pair = GearPair((23, 84), 2e-3, math.radians(20), 0.02, bore_radius=(0.008, 0.030))
    duration = 0.02 if quick else 1.0
    n_batch = 16 if quick else 256
    t1 = duration + 1 / FS
    rows = []
    model = model_for(pair, 1.5e-3)
    jumps = model.jump_times(t1)
    big = 4_000_000 * (1 + int(duration))
    tight = diffrax.PIDController(rtol=1e-12, atol=1e-13, dtmin=1e-13)  # dtmin: a sliver step at a jump is accepted
    tight = AdaptiveStepping(controller=tight, jump_ts=jumps, max_steps=big)
    on_grid = GridStepping(steps_per_sample=2, jump_ts=jumps)
    ref = eqx.filter_jit(lambda m: simulate(m, duration, FS, 0.0, tight))(model)
    a_ref = np.asarray(ref.channels["pinion_y_acceleration"])

    rhs = numpy_rhs(model)
    ts = np.arange(int(round(duration * FS))) / FS
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, ts[-1] + 1 / FS), np.asarray(model.initial_state()), method="DOP853", rtol=1e-8,
                    atol=1e-12, t_eval=ts, dense_output=False)
    t_scipy = time.perf_counter() - t0
    a_sp = np.array([rhs(t, y)[7] for t, y in zip(sol.t, sol.y.T)])
    rows.append(("scipy solve_ivp DOP853 rtol 1e-8 (NumPy RHS), one case", t_scipy, rms_error(a_sp, a_ref), sol.nfev))

    def add(name, f, *args):
        t, r = timed(f, *args)
        rows.append((name, t, rms_error(r.channels["pinion_y_acceleration"], a_ref), int(r.steps)))
        return t, r

    t_pid, _ = add("jgear adaptive Dopri8 rtol 1e-8, one case",
                   eqx.filter_jit(lambda m: simulate(m, duration, FS, channels=ACC)), model)
    add("jgear adaptive Dopri8 rtol 1e-8 + jump_ts, one case",
        eqx.filter_jit(lambda m: simulate(m, duration, FS, 0.0, AdaptiveStepping(jump_ts=jumps), channels=ACC)), model)
    for h in (10, 40):
        smooth = eqx.tree_at(lambda m: m.mesh.stiffness, model, FourierStiffness(model.mesh.stiffness, h))
        add(f"jgear adaptive Dopri8 rtol 1e-8, smooth stiffness (H = {h}), one case",
            eqx.filter_jit(lambda m: simulate(m, duration, FS, channels=ACC)), smooth)
    grid = eqx.filter_jit(lambda m: simulate(m, duration, FS, 0.0, on_grid, channels=ACC))
    t_one, r_one = add("jgear jump-aligned grid Dopri8 2/sample, one case", grid, model)
    steps = int(r_one.steps)

    depths = jnp.linspace(0.5e-3, 2.5e-3, n_batch)
    mesh0 = MeshStiffness(pair, faults=(RootCrack("pinion", 0, 1e-3),))

    def with_depth(d):
        mm = eqx.tree_at(lambda x: x.faults[0].depth, mesh0, d)
        return eqx.tree_at(lambda x: x.mesh.stiffness, model, tabulate(mm))

    adaptive_batch = jax.jit(jax.vmap(lambda d: simulate(with_depth(d), duration, FS, throw=False, channels=ACC)))
    n_ab = min(n_batch, 16)  # the vmapped adaptive solve costs about the same per case at any batch size
    t_ab, r_ab = timed(adaptive_batch, depths[:n_ab])
    grid_case = lambda d: simulate(with_depth(d), duration, FS, 0.0, on_grid, throw=False, channels=ACC)
    grid_batch = jax.jit(lambda ds: jax.lax.map(grid_case, ds, batch_size=min(64, n_batch)))
    t_gb, r_gb = timed(grid_batch, depths)
    # accuracy of the batch: the case nearest 1.5 mm against its own tight reference
    i = int(np.argmin(np.abs(np.asarray(depths) - 1.5e-3)))
    ref_i = eqx.filter_jit(
        lambda m: simulate(m, duration, FS, 0.0, tight))(
        with_depth(depths[i]))
    i_ab = int(np.argmin(np.abs(np.asarray(depths[:n_ab]) - 1.5e-3)))
    ref_ab = eqx.filter_jit(
        lambda m: simulate(m, duration, FS, 0.0, tight))(
        with_depth(depths[i_ab]))
    err_ab = rms_error(r_ab.channels["pinion_y_acceleration"][i_ab], ref_ab.channels["pinion_y_acceleration"])
    err_gb = rms_error(r_gb.channels["pinion_y_acceleration"][i], ref_i.channels["pinion_y_acceleration"])
    rows.append((f"jgear adaptive Dopri8 rtol 1e-8, vmapped batch of {n_ab} (per case)", t_ab / n_ab, err_ab,
                 int(np.max(r_ab.steps))))
    rows.append((f"jgear grid Dopri8 2/sample, batch of {n_batch} (per case)", t_gb / n_batch, err_gb, steps))
    n_dev = len(jax.devices())
    t_sh = None
    if n_dev > 1:
        from jax.sharding import Mesh, NamedSharding, PartitionSpec

        spec = NamedSharding(Mesh(np.array(jax.devices()), ("batch",)), PartitionSpec("batch"))
        sharded = jax.jit(jax.vmap(grid_case), in_shardings=spec, out_shardings=spec)
        t_sh, r_sh = timed(sharded, jax.device_put(depths, spec))
        err_sh = rms_error(r_sh.channels["pinion_y_acceleration"][i], ref_i.channels["pinion_y_acceleration"])
        rows.append((f"jgear grid Dopri8 2/sample, batch of {n_batch} sharded over {n_dev} host devices (per case)",
                     t_sh / n_batch, err_sh, steps))

    def rms(k, solver=None):
        m = eqx.tree_at(lambda x: x.support_stiffness, model, model.support_stiffness * k)
        a = simulate(m, duration, FS, 0.0, GridStepping(steps_per_sample=2, solver=solver, jump_ts=jumps), channels=ACC)
        return jnp.sqrt(jnp.mean(a.channels["pinion_y_acceleration"] ** 2))

    t_rev, _ = timed(jax.jit(jax.grad(rms)), 1.0)
    bounded = diffrax.Dopri8(scan_kind="bounded")  # forward mode needs the stages in a bounded loop
    t_fwd, _ = timed(jax.jit(lambda k: jax.jvp(lambda x: rms(x, bounded), (k,), (1.0,))[1]), 1.0)
    rows.append(("jgear gradient d RMS / d support stiffness, reverse mode (grid)", t_rev, float("nan"), 0))
    rows.append(("jgear gradient d RMS / d support stiffness, forward mode (grid)", t_fwd, float("nan"), 0))

    flops = rhs_flops(model)
    evals = 12 * steps  # Dopri8: 12 new stages per step (FSAL), the first re-evaluated at the jumps only
    print(f"\njgear {jgear.__version__}, jax {jax.__version__}, {jax.devices()[0].platform}; 6-DOF 23/84, 1500 rpm, "
          f"20 N m, {duration:g} s at 51.2 kHz, crack 1.5 mm (batch {n_batch} depths 0.5-2.5 mm)")
    print(f"{'case':74s} {'time s':>9s} {'rel. RMS err':>13s} {'steps/nfev':>11s}")
    for name, t, e, nn in rows:
        print(f"{name:74s} {t:9.4f} {e:13.2e} {nn:11d}")
    print(f"throughput per case vs scipy: grid batch {t_scipy / (t_gb / n_batch):.0f}x, grid one case "
          f"{t_scipy / t_one:.0f}x, adaptive batch {t_scipy / (t_ab / n_ab):.0f}x, "
          f"adaptive one case {t_scipy / t_pid:.0f}x")
    if t_sh is not None:
        print(f"grid batch on {n_dev} host devices: {t_scipy / (t_sh / n_batch):.0f}x one scipy process, "
              f"{t_scipy / n_dev / (t_sh / n_batch):.0f}x scipy on {n_dev} processes (one per core)")
    print(f"one gradient = {t_rev / t_one:.1f} (reverse) / {t_fwd / t_one:.1f} (forward) forward solves on the grid")
    print(f"arithmetic floor: {flops:.0f} flops per vector-field evaluation x {evals} evaluations = "
          f"{flops * evals / 1e9:.3f} "
          f"GFLOP per case; the grid batch runs at {flops * evals / (t_gb / n_batch) / 1e9:.2f} GFLOP/s "
          f"(the floor at a nominal 10 GFLOP/s per core x 2: {flops * evals / 20e9 * 1e3:.2f} ms per case)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--host-devices", type=int, default=1, help="XLA host devices to shard the grid batch over")
    main(ap.parse_args().quick)
