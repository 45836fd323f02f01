"""Fixed Gauss–Legendre rules (node count static) mapped onto finite intervals."""

import functools

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float


@functools.cache
def _legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.polynomial.legendre.leggauss(n)


def gauss_legendre(
    lower: Float[ArrayLike, "..."], upper: Float[ArrayLike, "..."], n: int
) -> tuple[Float[Array, "... n"], Float[Array, "... n"]]:
    """Nodes and weights of the ``n``-point Gauss–Legendre rule on [lower, upper] (broadcast over leading axes)."""
    x, w = _legendre(int(n))
    lower = jnp.asarray(lower)[..., None]
    upper = jnp.asarray(upper)[..., None]
    half = 0.5 * (upper - lower)
    return lower + half * (x + 1.0), half * w
