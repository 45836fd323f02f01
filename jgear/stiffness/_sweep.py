"""Severity sweeps: full-revolution mesh stiffness for an array of fault severities in one jitted ``vmap``."""

from __future__ import annotations

from collections.abc import Callable

import equinox as eqx
import jax
from jaxtyping import Array, ArrayLike, Float

from ._mesh import MeshStiffness


@eqx.filter_jit
def _sweep(mesh, values, where, per_pitch, turn):
    def one(value):
        return eqx.tree_at(where, mesh, value).revolution(per_pitch, turn)[1]

    return jax.vmap(one)(values)


def severity_sweep(
    mesh: MeshStiffness,
    where: Callable[[MeshStiffness], Array],
    values: Float[ArrayLike, "B ..."],
    per_pitch: int = 64,
    turn: int = 0,
) -> tuple[Float[Array, " N"], Float[Array, "B N"]]:
    """Mesh stiffness over one pinion revolution for each value of one leaf, in one vmapped, jitted call.

    Args:
        mesh: the (faulty) mesh.
        where: picks the leaf to sweep, as for ``eqx.tree_at``, e.g. ``lambda m: m.faults[0].depth``.
        values: the leaf values, batched on the first axis.

    Returns:
        (pinion angles (N,), stiffness (B, N)) in rad and N/m; the same numbers as ``revolution`` case by case.

    Example:
        >>> mesh = MeshStiffness(pair, faults=(RootCrack("pinion", 0, 1e-3),))
        >>> theta, k = severity_sweep(mesh, lambda m: m.faults[0].depth, jnp.linspace(0, 2e-3, 1000))
    """
    values = jax.numpy.asarray(values, dtype=float)
    return mesh.revolution_angles(per_pitch, turn), _sweep(mesh, values, where, per_pitch, turn)
