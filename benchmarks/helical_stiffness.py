"""Benchmark: full-revolution helical mesh stiffness with 50 slices (β = 15°, the 34/52 pair of
the pitted-helical-gear paper).

Compares, side by side in one run:
  * jgear (JAX, fixed Gauss–Legendre, jit-compiled; compilation excluded, results blocked on), at the reference's
    positions and at 64 positions per mesh pitch;
  * a scipy reference of the same integrals: every slice of every pair in contact at every position is a
    transverse spur slice of width b/50 whose bending/shear/axial compliances are integrated with adaptive
    scipy.integrate.quad (rtol 1e-12, tests/reference_quad.py), plus the closed-form Sainsot foundation and Hertz
    terms; the slice delays z_j tan β_b / r_b1 are applied independently of jgear's code.

Run:  python benchmarks/helical_stiffness.py [--quick]   (--quick: 1 position per pitch for the reference)
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import equinox as eqx
import jax
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

import jgear  # noqa: F401
from jgear import GearPair
from jgear.stiffness import MeshStiffness, hertz_compliance
from jgear.tooth._foundation import SainsotFoundation

SLICES = 50


def best_of(fn, repeat=10):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t)
    return min(times), float(np.median(times))


def scipy_curve(pair: GearPair, theta: np.ndarray, slices: int) -> np.ndarray:
    from reference_quad import tooth_parts

    a2 = np.asarray(pair.half_tooth_angle_base)
    rb, rf = np.asarray(pair.base_radius), np.asarray(pair.root_radius)
    E, nu = float(pair.young), float(pair.poisson)
    L = float(pair.face_width) / slices
    start, end = (float(v) for v in pair.contact_window)
    pitch = 2 * math.pi / pair.teeth[0]
    delay = math.tan(float(pair.base_helix_angle)) / float(rb[0])
    z = (np.arange(slices) + 0.5) * L
    found = SainsotFoundation()
    ch = float(hertz_compliance(E, nu, L))
    theta_f, r_int = np.asarray(pair.root_fillet_angle), np.asarray(pair.bore_radius)
    out = np.zeros_like(theta)
    for i, t in enumerate(theta):
        n = math.floor((t - start) / pitch)
        for j in range(5):
            for zj in z:
                loc = t - (n - j) * pitch - zj * delay
                if not start <= loc < end:
                    continue
                a1 = np.asarray(pair.contact_angle(loc))
                c = ch
                for m in (0, 1):
                    c += sum(tooth_parts(float(a1[m]), float(a2[m]), float(rb[m]), float(rf[m]), E, nu, L))
                    c += float(found.compliance(a1[m], a2[m], rb[m], rf[m], theta_f[m], r_int[m], E, L))
                out[i] += 1.0 / c
    return out


def main(quick: bool = False):
    pair = GearPair((34, 52), 2e-3, math.radians(20), 12e-3, math.radians(15), young=2e11, bore_radius=15e-3)
    mesh = MeshStiffness(pair, n_slices=SLICES)
    ref_per_pitch = 1 if quick else 4
    rows = []

    for per_pitch in (ref_per_pitch, 64):
        curve = eqx.filter_jit(lambda m, pp=per_pitch: m.revolution(pp))
        t = time.perf_counter()
        theta, k, _ = jax.block_until_ready(curve(mesh))
        compile_s = time.perf_counter() - t
        t_best, t_med = best_of(lambda curve=curve: curve(mesh)[1])
        rows.append((f"jgear, {34 * per_pitch} positions × {SLICES} slices", t_best, t_med,
                     f"compile {compile_s:.1f} s"))
        if per_pitch == ref_per_pitch:
            theta_ref, k_jg = np.asarray(theta), np.asarray(k)

    t = time.perf_counter()
    k_ref = scipy_curve(pair, theta_ref, SLICES)
    t_ref = time.perf_counter() - t
    err = np.max(np.abs(k_jg / k_ref - 1))
    rows.append((f"scipy quad per slice, {theta_ref.size} positions", t_ref, t_ref, f"max rel. diff {err:.1e}"))

    print(f"helical mesh stiffness, 34/52, m_n 2 mm, b 12 mm, beta 15 deg, {SLICES} slices "
          f"(k mean {k_jg.mean():.4e} N/m, min {k_jg.min():.4e}, max {k_jg.max():.4e})")
    print(f"{'method':48s} {'best (s)':>10s} {'median (s)':>11s}  note")
    for name, best, med, note in rows:
        print(f"{name:48s} {best:10.4g} {med:11.4g}  {note}")
    print(f"speed-up at equal positions: {t_ref / rows[0][1]:.0f}x")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    main(ap.parse_args().quick)
