"""The mesh stiffness as the dynamics see it: the few methods a model's mesh interface calls."""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float


class AbstractMeshStiffness(eqx.Module):
    """Extension point: a time-varying mesh stiffness k(θ) of the pinion angle θ (rad), N/m.

    ``contacts`` gives the stiffness and the flank gap of every contact (candidate pair × transverse slice), from
    which the mesh force is assembled with unilateral contact per pair; ``__call__`` the total. ``local_angles``
    (the sliding direction of each contact: the friction's sign) and ``jump_angles`` (tooth engagements, for
    jump-aligned solving) have defaults for a stiffness without contact geometry: no sliding, no jumps."""

    @abc.abstractmethod
    def contacts(self, theta: Float[ArrayLike, "..."]) -> tuple[Float[Array, "... P S"], Float[Array, "... P S"]]:
        """(k in N/m, gap in m) of every contact at θ; pairs out of contact have k = 0."""

    @abc.abstractmethod
    def __call__(self, theta: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """The total mesh stiffness at θ, N/m."""

    def local_angles(self, theta: Float[ArrayLike, "..."]) -> Float[Array, "... P S"]:
        """Angle of every contact from its pitch point (rad; < 0 before it). Default: 0 (no sliding direction)."""
        k, _ = self.contacts(theta)
        return jnp.zeros_like(k)

    def jump_angles(self, theta_max: float) -> np.ndarray:
        """Pinion angles in (0, θ_max) where the stiffness jumps (concrete, NumPy). Default: none."""
        return np.zeros(0)


class ConstantStiffness(AbstractMeshStiffness):
    """A mesh of constant stiffness k (N/m): the reference system of the tests and of linear analyses."""

    stiffness: Float[Array, ""]

    def __init__(self, stiffness):
        self.stiffness = jnp.asarray(stiffness, dtype=float)

    def contacts(self, theta):
        shape = jnp.shape(theta) + (1, 1)
        return jnp.broadcast_to(self.stiffness, shape), jnp.zeros(shape)

    def __call__(self, theta):
        return jnp.broadcast_to(self.stiffness, jnp.shape(theta))
