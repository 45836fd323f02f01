"""Benchmark: one full-revolution mesh-stiffness curve (z₁ × 64 positions) and a 1,000-case face-width sweep.

Compares, side by side in one run:
  * jgear (JAX, fixed Gauss–Legendre, jit-compiled; compilation excluded, results blocked on);
  * the same formulas with adaptive scipy.integrate.quad (rtol 1e-12) — accuracy reference and speed baseline;
  * ROSS (ross-rotordynamics GearElementTVMS / Mesh) — an independent implementation (its own fillet, u_f, θ_f).

Run:  python benchmarks/stiffness.py [--quick]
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
sys.path.insert(0, os.path.dirname(__file__))

import jgear
from jgear import GearPair
from jgear.stiffness import MeshStiffness, hertz_compliance
from jgear.tooth._foundation import SainsotFoundation


def best_of(fn, repeat=20):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    return min(times), float(np.median(times))


def scipy_curve(pair: GearPair, theta: np.ndarray) -> np.ndarray:
    """The jgear formulas evaluated with adaptive quad (tooth parts) + closed-form foundation and Hertz."""
    from reference_quad import tooth_parts

    a2 = np.asarray(pair.half_tooth_angle_base)
    rb, rf = np.asarray(pair.base_radius), np.asarray(pair.root_radius)
    E, nu, L = float(pair.young), float(pair.poisson), float(pair.face_width)
    start, end = (float(v) for v in pair.contact_window)
    pitch = 2 * math.pi / pair.teeth[0]
    found = SainsotFoundation()
    ch = float(hertz_compliance(E, nu, L))
    out = np.zeros_like(theta)
    for i, t in enumerate(theta):
        n = math.floor((t - start) / pitch)
        for j in range(3):
            loc = t - (n - j) * pitch
            if not start <= loc < end:
                continue
            a1 = np.asarray(pair.contact_angle(loc))
            c = ch
            for m in (0, 1):
                c += sum(tooth_parts(a1[m], a2[m], rb[m], rf[m], E, nu, L))
                c += float(found.compliance(a1[m], a2[m], rb[m], rf[m], pair.root_fillet_angle[m], pair.bore_radius[m],
                                            E, L))
            out[i] += 1.0 / c
    return out


def main(quick: bool = False):
    z1, z2 = 23, 84
    pair = GearPair((z1, z2), 2e-3, math.radians(20), 0.02, bore_radius=(0.008, 0.030))
    mesh = MeshStiffness(pair)
    rows = []

    curve = eqx.filter_jit(lambda m: m.revolution(64))
    theta, k, _ = curve(mesh)
    t_best, t_med = best_of(lambda: curve(mesh)[1])
    rows.append(("jgear, one revolution (1472 positions)", t_best, t_med, "reference", ""))

    widths = jnp.linspace(0.005, 0.05, 1000)

    def one(w):
        return MeshStiffness(eqx.tree_at(lambda p: p.face_width, pair, w)).revolution(64)[1]

    for label, sweep in [
        ("vmap", jax.jit(jax.vmap(one))),
        ("vmap, batches of 8", jax.jit(lambda b: jax.lax.map(one, b, batch_size=8))),
    ]:
        sweep(widths).block_until_ready()
        s_best, s_med = best_of(lambda sweep=sweep: sweep(widths), repeat=3)
        rows.append((f"jgear, 1000 face widths x 1472 pos. ({label})", s_best, s_med, "", f"{s_best:.3f} ms/case"))

    th_np = np.asarray(theta)
    sub = th_np if not quick else th_np[::8]
    t = time.perf_counter()
    k_quad = scipy_curve(pair, sub)
    t_quad = time.perf_counter() - t
    k_j = np.asarray(mesh(sub))
    scale = th_np.size / sub.size
    rows.append((f"scipy quad, same formulas ({sub.size} positions)", t_quad * scale, t_quad * scale,
                 f"max |dk|/k {np.max(np.abs(k_j / k_quad - 1)):.1e}", f"{t_quad * scale / t_best:.0f}x slower"))

    try:
        from _ross_ref import ross_available, ross_tvms
        have_ross = ross_available()
    except Exception:  # pragma: no cover
        have_ross = False
    ross_means = {}
    if have_ross:
        n_pos = 64 if quick else 64 * z1
        t = time.perf_counter()
        _, k_ross = ross_tvms(z1, z2, 2e-3, 0.02, bore_radius=(0.008, 0.030), n_positions=n_pos)
        t_ross = (time.perf_counter() - t) * (64 * z1 / n_pos)
        ross_means[(z1, z2)] = float(np.mean(k_ross))
        rows.append(("ROSS GearElementTVMS/Mesh (1472 positions)", t_ross, t_ross,
                     f"mean {np.mean(k_ross) / float(mesh.mean()) - 1:+.1%}, "
                     f"min {k_ross.min() / float(k.min()) - 1:+.1%}, "
                     f"max {k_ross.max() / float(k.max()) - 1:+.1%}", f"{t_ross / t_best:.0f}x slower"))
    print(f"\njgear {jgear.__version__}, jax {jax.__version__}, {jax.devices()[0].platform}; "
          f"pair 23/84 m 2 mm b 20 mm, bore 8/30 mm")
    print(f"{'case':52s} {'best s':>10s} {'median s':>10s}  {'accuracy vs jgear':40s} note")
    for name, b, m, acc, note in rows:
        print(f"{name:52s} {b:10.5f} {m:10.5f}  {acc:40s} {note}")
    print(f"\njgear mean {float(mesh.mean()):.4e} N/m, min {float(k.min()):.4e}, max {float(k.max()):.4e}")
    if have_ross:
        pair2 = GearPair((30, 60), 3e-3, math.radians(20), 0.02, bore_radius=(0.015, 0.030))
        _, k_r2 = ross_tvms(30, 60, 3e-3, 0.02, bore_radius=(0.015, 0.030), n_positions=128)
        m2 = float(MeshStiffness(pair2).mean())
        print(f"30/60 m3 b20 (bore 15/30 mm): jgear mean {m2:.4e}, ROSS mean {np.mean(k_r2):.4e} "
              f"({np.mean(k_r2) / m2 - 1:+.1%})")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="subsample the slow baselines (timings extrapolated)")
    main(ap.parse_args().quick)
