"""Example: the mesh stiffness of the built-in pair, and a vmapped sweep of its mean over face width and bore radius.

Run: python examples/stiffness_sweep.py   (writes stiffness_sweep.png)
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp

import jgear
from jgear.stiffness import MeshStiffness, iso6336_stiffness

pair = jgear.GearPair((23, 84), 2e-3, math.radians(20), 0.02, bore_radius=(0.008, 0.030))


@jax.jit
def mean_for(width, bore_scale):
    p = eqx.tree_at(lambda q: (q.face_width, q.bore_radius), pair, (width, pair.bore_radius * bore_scale))
    return MeshStiffness(p).mean()


widths = jnp.linspace(0.01, 0.04, 31)
scales = jnp.linspace(0.6, 1.4, 5)
grid = jax.vmap(lambda s: jax.vmap(lambda w: mean_for(w, s))(widths))(scales)
sens = jax.grad(mean_for, argnums=(0, 1))(0.02, 1.0)
print(f"mean stiffness at b = 20 mm: {float(mean_for(0.02, 1.0)):.4e} N/m; "
      f"ISO c_ga*b = {float(iso6336_stiffness(pair).mesh_stiffness):.4e}")
print(f"d k_mean / d b = {float(sens[0]):.4e} N/m per m; d k_mean / d (bore scale) = {float(sens[1]):.4e} N/m")

if __name__ == "__main__":
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for s, row in zip(scales, grid):
        plt.plot(widths * 1e3, row / 1e8, label=f"bore x {float(s):.1f}")
    plt.xlabel("face width (mm)")
    plt.ylabel("mean mesh stiffness (1e8 N/m)")
    plt.legend()
    plt.savefig("stiffness_sweep.png", dpi=110)
