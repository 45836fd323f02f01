"""The involute function and its inverse."""

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float


def involute(alpha: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
    """inv(α) = tan α − α (α in rad)."""
    return jnp.tan(alpha) - alpha


def inverse_involute(value: Float[ArrayLike, "..."], iterations: int = 12) -> Float[Array, "..."]:
    """α with tan α − α = ``value`` (0 < α < 1.2 rad), by Newton iteration from Cheng's start.

    The iteration count is static and unrolled, so the result is differentiable; 12 iterations
    reach float64 round-off for pressure angles between 5° and 60°.
    """
    value = jnp.asarray(value)
    alpha = jnp.cbrt(3.0 * value) * (1.0 - 0.2 * jnp.cbrt(3.0 * value) ** 2 / 1.0)
    alpha = jnp.clip(alpha, 1e-3, 1.2)
    for _ in range(iterations):
        t = jnp.tan(alpha)
        alpha = alpha - (t - alpha - value) / (t * t)
    return alpha
