"""Mesh-stiffness reductions of the cylindrical-gear fault study's pair (23/84, m 2 mm, b 20 mm) with a 45° root crack
on a pinion tooth.

Prints the Markdown table of docs/faults.md: minimum stiffness over a revolution, the mean over the revolution,
the mean over the cracked tooth's engagement, and the largest local reduction (where the cracked pair carries the
load alone). Run:  python examples/crack_table.py
"""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np

import jgear  # noqa: F401
from jgear import GearPair
from jgear.faults import RootCrack
from jgear.stiffness import MeshStiffness, severity_sweep

DEPTHS_MM = (1.0, 1.5, 2.0, 3.0)


def crack_table(depths_mm=DEPTHS_MM) -> str:
    pair = GearPair((23, 84), 2e-3, math.radians(20.0), 0.02, bore_radius=(0.008, 0.030))
    mesh = MeshStiffness(pair, faults=(RootCrack("pinion", 0, 1e-3),))
    q = jnp.asarray(depths_mm) * 1e-3
    theta, k = severity_sweep(mesh, lambda m: m.faults[0].depth, jnp.concatenate([jnp.zeros(1), q]))
    k = np.asarray(k)
    means = [float(eqx.filter_jit(lambda m: m.mean())(eqx.tree_at(lambda m: m.faults[0].depth, mesh, d)))
             for d in jnp.concatenate([jnp.zeros(1), q])]
    start, end = (float(v) for v in pair.contact_window)
    th = np.asarray(theta)
    loc = (th - start) % (2 * math.pi) + start
    engaged = (loc >= start) & (loc < end)  # pinion tooth 0 in contact
    h = k[0]
    lines = [
        "| crack depth q₀ | q₀ sin α_c / h_c | min k (N/m) | Δ min | Δ mean, revolution "
        "| Δ mean, cracked tooth's engagement | largest local Δ |",
        "|---|---|---|---|---|---|---|",
    ]
    hc = float(mesh.faults[0].reference_thickness(mesh.member_geometry(0)))
    lines.append(f"| 0 (healthy) | 0 | {h.min():.4e} | — | — | — | — |")
    for i, d in enumerate(depths_mm, start=1):
        ki = k[i]
        lines.append(
            f"| {d:g} mm | {d * 1e-3 * math.sin(math.pi / 4) / hc:.2f} | {ki.min():.4e} "
            f"| {ki.min() / h.min() - 1:+.1%} "
            f"| {means[i] / means[0] - 1:+.2%} | {ki[engaged].mean() / h[engaged].mean() - 1:+.1%} "
            f"| {np.min(ki / h) - 1:+.1%} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    print(crack_table())
