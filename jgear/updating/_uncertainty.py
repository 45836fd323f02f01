"""Parameter uncertainty from the Gauss–Newton Hessian at a least-squares optimum.

With J = ∂r/∂θ at the optimum θ*, n nonzero-weight residuals and p parameters, the residual variance is
s² = Σ r² / (n − p) and the covariance of θ* is C_θ = s² (JᵀJ)⁻¹ (pseudo-inverse through the SVD of J). It holds
when the weighted residuals are independent with equal variance (the weights are inverse noise levels up to a
common factor, which s² estimates) and the model is close to linear over the interval. Physical values v = g(θ)
have C_v = G C_θ Gᵀ, G = ∂g/∂θ (delta method). The 95 % interval of a log-parameterised (positive) value is the
exact image of the θ interval, v · exp(± t σ_θ), asymmetric in v; a signed value gets v ± t σ_v. t is Student's
0.975 quantile for n − p degrees of freedom (Cornish–Fisher expansion about the normal 1.95996; < 1e-4 off for
n − p ≥ 10).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

_Z975 = 1.959963984540054


def t_quantile_975(dof) -> Array:
    """Student's t 0.975 quantile for ``dof`` degrees of freedom (Cornish–Fisher, 3 terms)."""
    z, v = _Z975, jnp.maximum(jnp.asarray(dof, dtype=float), 1.0)
    return z + (z**3 + z) / (4 * v) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * v**2) + \
        (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * v**3)


def gauss_newton_covariance(residual, theta: Float[Array, " p"], args, n_data) -> tuple[Array, Array, Array]:
    """(C_θ, s², n − p) at θ for the residual function r(θ, args) (module docstring)."""
    r = residual(theta, args)
    jac = jax.jacfwd(residual)(theta, args)
    dof = jnp.asarray(n_data, dtype=float) - theta.size
    s2 = jnp.sum(r**2) / jnp.maximum(dof, 1.0)
    _, sv, vt = jnp.linalg.svd(jac, full_matrices=False)
    inv = jnp.where(sv > sv[0] * 1e-12, 1.0 / sv**2, 0.0)
    return s2 * (vt.T * inv) @ vt, s2, dof


def intervals(values_fn, theta, cov, dof, positive) -> tuple[Array, Array, Array, Array]:
    """(values, C_v, lower, upper) of v = values_fn(θ) with 95 % intervals (module docstring); ``positive``
    marks the entries parameterised as v = v̂ exp(θ_i)."""
    v = values_fn(theta)
    g = jax.jacfwd(values_fn)(theta)
    cv = g @ cov @ g.T
    t = t_quantile_975(dof)
    st = jnp.sqrt(jnp.clip(jnp.diagonal(cov), 0.0))
    sv = jnp.sqrt(jnp.clip(jnp.diagonal(cv), 0.0))
    pos = jnp.asarray(positive)
    lower = jnp.where(pos, v * jnp.exp(-t * st), v - t * sv)
    upper = jnp.where(pos, v * jnp.exp(t * st), v + t * sv)
    return v, cv, lower, upper
