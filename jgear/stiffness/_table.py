"""A tabulated, periodic, differentiable mesh-stiffness interpolant k(θ) for the dynamics.

The table holds the compliance of every tooth of each member (and of the Hertz contact) on even nodes across the
contact window, per unit face width. Evaluation places tooth engagement exactly (the jumps of k are not smeared),
interpolates each tooth's compliance by a cubic Hermite with the slopes of a C² (not-a-knot) spline, computed once
by interpax when the table is built, inside the window where it is smooth, and sums
the pairs in series/parallel as :class:`MeshStiffness` does. Pair n meets pinion tooth n mod z₁ and gear tooth
n mod z₂, so k(θ) is 2π-periodic for a healthy gear (and over the hunting period when gear teeth differ).
"""

from __future__ import annotations

import equinox as eqx
import interpax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ._mesh import MeshStiffness, candidate_pairs


class MeshStiffnessTable(eqx.Module):
    """k(θ) from tabulated tooth compliances; build with :func:`tabulate`."""

    window: Float[Array, "2"]
    nodes: Float[Array, " n"]
    pinion: Float[Array, "z1 n"]  # tooth compliance × width, m²/N
    gear: Float[Array, "z2 n"]
    pinion_slope: Float[Array, "z1 n"]  # d(compliance × width)/dθ
    gear_slope: Float[Array, "z2 n"]
    hertz: Float[Array, ""]
    offsets: Float[Array, " slices"]
    slice_width: Float[Array, ""]
    pitch: Float[Array, ""]
    teeth: tuple[int, int] = eqx.field(static=True)
    max_pairs: int = eqx.field(static=True)

    def _row(self, table, slope, row, x):
        """Cubic Hermite interpolation of ``table[row]`` at x (inside the node range)."""
        h = self.nodes[1] - self.nodes[0]
        i = jnp.clip(jnp.floor((x - self.nodes[0]) / h).astype(int), 0, self.nodes.size - 2)
        t = (x - self.nodes[i]) / h
        f0, f1 = table[row, i], table[row, i + 1]
        d0, d1 = slope[row, i] * h, slope[row, i + 1] * h
        t2, t3 = t * t, t * t * t
        return (2 * t3 - 3 * t2 + 1) * f0 + (t3 - 2 * t2 + t) * d0 + (-2 * t3 + 3 * t2) * f1 + (t3 - t2) * d1

    def __call__(self, theta: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Mesh stiffness (N/m) at pinion angle θ (rad)."""
        theta_loc, n = candidate_pairs(theta, self.window[0], self.pitch, self.max_pairs)
        local = theta_loc[..., None] - self.offsets  # (..., P, S)
        n = jnp.broadcast_to(n[..., None], local.shape)
        inside = (local >= self.window[0]) & (local < self.window[1])
        x = jnp.clip(local, self.window[0], self.window[1])
        c = (
            self._row(self.pinion, self.pinion_slope, n % self.teeth[0], x)
            + self._row(self.gear, self.gear_slope, n % self.teeth[1], x)
            + self.hertz
        )
        return jnp.where(inside, self.slice_width / c, 0.0).sum((-1, -2))


def tabulate(mesh: MeshStiffness, n_nodes: int = 129) -> MeshStiffnessTable:
    """Tabulate ``mesh`` on ``n_nodes`` even local angles across the contact window (healthy: every tooth alike)."""
    p = mesh.pair
    window = p.contact_window
    nodes = jnp.linspace(window[0], window[1], n_nodes)
    comp = mesh.components(nodes, 1.0)  # unit width: compliance × width
    pinion = jnp.broadcast_to(comp.teeth.total[:, 0], (p.teeth[0], n_nodes))
    gear = jnp.broadcast_to(comp.teeth.total[:, 1], (p.teeth[1], n_nodes))
    slope = lambda rows: interpax.approx_df(nodes, rows, method="cubic2", axis=-1, bc_type="not-a-knot")  # noqa: E731
    return MeshStiffnessTable(
        window=window,
        nodes=nodes,
        pinion=pinion,
        gear=gear,
        pinion_slope=slope(pinion),
        gear_slope=slope(gear),
        hertz=comp.hertz[0],
        offsets=mesh.slice_offsets,
        slice_width=mesh.slice_width,
        pitch=p.pitch_angle[0],
        teeth=p.teeth,
        max_pairs=mesh.max_pairs,
    )
