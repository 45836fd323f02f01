"""Fault-severity sweep benchmark: 1,000 crack depths × one pinion revolution (z₁·64 positions).

Rows, side by side in one run: jgear's vmapped sweep (one jitted call), the same as a Python loop of jitted single
cases, and the scipy adaptive-quadrature reference (tests/reference_fault_quad.py) for the cracked tooth, timed
on a subset of positions and extrapolated to a case.

Run:  python benchmarks/faults.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

import jgear
from jgear import GearPair
from jgear.faults import RootCrack
from jgear.stiffness import MeshStiffness, severity_sweep


def best_of(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    return min(times), float(np.median(times))


def main(quick: bool = False):
    from reference_fault_quad import tooth_compliance_ref

    pair = GearPair((23, 84), 2e-3, math.radians(20), 0.02, bore_radius=(0.008, 0.030))
    mesh = MeshStiffness(pair, faults=(RootCrack("pinion", 3, 1e-3),))  # the default ("root") crack model
    section = MeshStiffness(pair, faults=(RootCrack("pinion", 3, 1e-3, model="section"),))  # Tian's, for the quad
    depths = jnp.linspace(0.0, 3e-3, 1000)
    where = lambda m: m.faults[0].depth
    rows = []

    severity_sweep(mesh, where, depths)[1].block_until_ready()
    b, m = best_of(lambda: severity_sweep(mesh, where, depths)[1])
    rows.append(("jgear severity_sweep (vmap, one jitted call)", b, m, f"{b / 1000:.2e} s/case"))
    severity_sweep(section, where, depths)[1].block_until_ready()
    b, m = best_of(lambda: severity_sweep(section, where, depths)[1])
    rows.append(("  the same, model=\"section\" (Tian's)", b, m, f"{b / 1000:.2e} s/case"))

    single = eqx.filter_jit(lambda mm, q: eqx.tree_at(where, mm, q).revolution(64)[1])
    single(mesh, depths[0]).block_until_ready()
    n_loop = 100 if quick else 1000
    t = time.perf_counter()
    for q in depths[:n_loop]:
        single(mesh, q).block_until_ready()
    t_loop = (time.perf_counter() - t) * 1000 / n_loop
    rows.append(("jgear loop of 1000 jitted single cases (root model)", t_loop, t_loop, f"{t_loop / 1000:.2e} s/case"))

    # scipy reference: the cracked pinion tooth at the local angles of one engagement (one case), Tian's section
    # model (the quadrature integrates it; the root model's closed form is checked in tests/test_crack_fe.py)
    mesh = section
    geom = mesh.member_geometry(0)
    start, end = (float(v) for v in pair.contact_window)
    local = (np.arange(math.ceil(start / (2 * math.pi / 1472)), math.floor(end / (2 * math.pi / 1472)) + 1)
             * (2 * math.pi / 1472))
    sub = local if not quick else local[::8]
    a1 = np.asarray(pair.contact_angle(sub))[:, 0]
    args = [float(v) for v in (pair.base_radius[0], pair.root_radius[0], pair.half_tooth_angle_base[0])]
    hc = float(mesh.faults[0].reference_thickness(geom))
    crack = dict(depth=1.5e-3, angle=math.radians(45), reference_thickness=hc)
    t = time.perf_counter()
    ref = np.array([sum(tooth_compliance_ref(*args, a, float(pair.young), float(pair.poisson), 0.02, crack=crack))
                    for a in a1])
    t_ref = (time.perf_counter() - t) * local.size / sub.size * 1000
    comp = mesh.components(sub)
    one = eqx.tree_at(where, mesh, jnp.asarray(1.5e-3))
    delta = one.fault_change(one.faults[0], jnp.asarray(sub)[:, None])
    got = np.asarray(comp.teeth.bending[:, 0] + comp.teeth.shear[:, 0] + comp.teeth.axial[:, 0]) + np.asarray(
        delta[0][:, 0] + delta[1][:, 0] + delta[2][:, 0])
    err = float(np.max(np.abs(got / ref - 1)))
    rows.append((f"scipy quad, cracked tooth only ({local.size} pos./case) x 1000", t_ref, t_ref,
                 f"jgear vs quad max rel {err:.1e}"))

    print(f"\njgear {jgear.__version__}, jax {jax.__version__}, {jax.devices()[0].platform}; "
          f"pair 23/84 m 2 mm b 20 mm; "
          f"1000 crack depths 0-3 mm at 45 deg, pinion tooth 3, 1472 positions per case")
    print(f"{'case':60s} {'best s':>10s} {'median s':>10s}  note")
    for name, b, m, note in rows:
        print(f"{name:60s} {b:10.4f} {m:10.4f}  {note}")
    k = np.asarray(severity_sweep(MeshStiffness(pair, faults=(RootCrack("pinion", 3, 1e-3),)), where, depths)[1])
    print(f"speed-up of the sweep over the loop: {rows[2][1] / rows[0][1]:.0f}x; "
          f"over scipy (section model): {rows[3][1] / rows[1][1]:.0f}x")
    print(f"min stiffness at 0 / 1.5 / 3 mm: {k[0].min():.4e} / {k[500].min():.4e} / {k[-1].min():.4e} N/m")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="subsample the slow baselines (timings extrapolated)")
    main(ap.parse_args().quick)
