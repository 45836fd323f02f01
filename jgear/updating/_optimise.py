"""Local optimisers of a least-squares problem r(θ, args) → residual vector, all jittable and vmappable.

* :func:`run_lm`: Levenberg–Marquardt (``optimistix.LevenbergMarquardt`` through ``optx.least_squares``) on r
  itself, unconstrained in θ (the fit's parameterisation keeps the direct terms positive; bounds are checked after).
* :func:`run_adam`, :func:`run_lbfgs`, :func:`run_adam_lbfgs`: optax on the mean loss L = ½ Σ r² / n, the box
  lo ≤ θ ≤ hi enforced by projection (clipping) after every update.

Each returns (θ, steps, converged): steps is the number of iterations (LM: accepted and rejected steps; L-BFGS:
iterations, each with its zoom line search), converged whether the stopping test was met within ``max_steps``.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import jax.numpy as jnp
import optax
import optax.tree_utils as otu
import optimistix as optx
from jaxtyping import Array, Bool, Float, Int

Residual = Callable[[Float[Array, " p"], object], Float[Array, " n"]]
Out = tuple[Float[Array, " p"], Int[Array, ""], Bool[Array, ""]]


def mean_loss(residual: Residual):
    """L(θ, args) = ½ mean(r²)."""
    return lambda theta, args: 0.5 * jnp.mean(residual(theta, args) ** 2)


def run_lm(residual: Residual, theta0, args, max_steps: int = 256, rtol: float = 1e-10, atol: float = 1e-12) -> Out:
    """Levenberg–Marquardt (optimistix) from θ₀; stops when both the step and the change of ½‖r‖² fall below
    atol + rtol·|·| (optimistix's Cauchy test)."""
    sol = optx.least_squares(residual, optx.LevenbergMarquardt(rtol=rtol, atol=atol), theta0, args=args,
                             max_steps=max_steps, throw=False)
    return sol.value, sol.stats["num_steps"], sol.result == optx.RESULTS.successful


def run_adam(residual: Residual, theta0, args, lo, hi, learning_rate: float = 0.02, max_steps: int = 20000,
             ftol: float = 1e-10, patience: int = 200, decay: float = 0.999) -> Out:
    """Adam on L with an exponentially decaying step size (×``decay`` per step, so it settles), projected on
    [lo, hi]; returns the best θ seen, and stops when the loss has not improved by ftol·L within ``patience`` steps
    (converged) or after ``max_steps``."""
    loss = mean_loss(residual)
    opt = optax.adam(optax.exponential_decay(learning_rate, 1, decay))
    vg = jax.value_and_grad(loss)

    def step(carry):
        theta, state, best_theta, best, stall, k = carry
        value, grad = vg(theta, args)
        improved = value < best * (1 - ftol)
        best_theta = jnp.where(value < best, theta, best_theta)
        best = jnp.minimum(best, value)
        updates, state = opt.update(grad, state, theta)
        theta = jnp.clip(optax.apply_updates(theta, updates), lo, hi)
        return theta, state, best_theta, best, jnp.where(improved, 0, stall + 1), k + 1

    def cont(carry):
        *_, stall, k = carry
        return (k < max_steps) & (stall < patience)

    theta0 = jnp.clip(theta0, lo, hi)
    init = (theta0, opt.init(theta0), theta0, jnp.asarray(jnp.inf), jnp.asarray(0), jnp.asarray(0))
    _, _, theta, _, stall, k = jax.lax.while_loop(cont, step, init)
    return theta, k, stall >= patience


def run_lbfgs(residual: Residual, theta0, args, lo, hi, max_steps: int = 500, gtol: float = 1e-7,
              memory_size: int = 10) -> Out:
    """``optax.lbfgs`` (zoom line search) on L, following optax's L-BFGS recipe with
    ``optax.value_and_grad_from_state``; projected on [lo, hi]; stops when ‖∇L‖∞ ≤ gtol·(L + 1e-12) or when a step
    no longer changes θ."""
    loss = mean_loss(residual)
    fun = lambda theta: loss(theta, args)
    opt = optax.lbfgs(memory_size=memory_size)
    value_and_grad = optax.value_and_grad_from_state(fun)

    def step(carry):
        theta, state, _ = carry
        value, grad = value_and_grad(theta, state=state)
        updates, state = opt.update(grad, state, theta, value=value, grad=grad, value_fn=fun)
        new = jnp.clip(optax.apply_updates(theta, updates), lo, hi)
        return new, state, jnp.max(jnp.abs(new - theta))

    def cont(carry):
        _, state, moved = carry
        k = otu.tree_get(state, "count")
        grad, value = otu.tree_get(state, "grad"), otu.tree_get(state, "value")
        done = (jnp.max(jnp.abs(grad)) <= gtol * (value + 1e-12)) | (moved < 1e-14)
        return (k == 0) | ((k < max_steps) & ~done)

    theta0 = jnp.clip(theta0, lo, hi)
    theta, state, moved = jax.lax.while_loop(cont, step, (theta0, opt.init(theta0), jnp.asarray(jnp.inf)))
    k = otu.tree_get(state, "count")
    grad, value = otu.tree_get(state, "grad"), otu.tree_get(state, "value")
    return theta, k, (jnp.max(jnp.abs(grad)) <= gtol * (value + 1e-12)) | (moved < 1e-14)


def run_adam_lbfgs(residual: Residual, theta0, args, lo, hi, adam_steps: int = 200, learning_rate: float = 0.02,
                   max_steps: int = 500, gtol: float = 1e-7) -> Out:
    """``adam_steps`` of Adam (to leave a poor start), then L-BFGS to convergence; steps counts both."""
    theta, k1, _ = run_adam(residual, theta0, args, lo, hi, learning_rate, adam_steps, ftol=0.0,
                            patience=adam_steps + 1)
    theta, k2, ok = run_lbfgs(residual, theta, args, lo, hi, max_steps, gtol)
    return theta, k1 + k2, ok


OPTIMISERS = {"lm": run_lm, "adam": run_adam, "lbfgs": run_lbfgs, "adam_lbfgs": run_adam_lbfgs}
