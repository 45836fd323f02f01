"""Fitting the 2-DOF support model to measured FRFs: multi-start, a local optimiser, uncertainties.

:func:`fit_support` (i) maps the initial guess to θ (:class:`SupportParameterisation`), (ii) evaluates the FRF
error E (:mod:`._error`) on a coarse grid of starts about it — the guess itself, and the direct stiffness k_xx and k_yy
each over ±``decades`` in ``points`` log steps, the direct damping c_xx and c_yy each over ±``decades`` in 3 steps,
without coupling — (iii) runs the local optimiser (``method``: "lm", "adam", "lbfgs" or "adam_lbfgs",
:mod:`._optimise`) for ``screen_steps`` from the ``starts`` best grid points at once (vmapped) and on to
convergence from the best of them, (iv) reports the
Gauss–Newton covariance and 95 % intervals in physical units (:mod:`._uncertainty`). Everything is traceable, so
``jax.jit(jax.vmap(lambda m: fit_support(m, guess)))`` fits a batch of measurements in one compiled call.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Bool, Float, Int

from ..errors import JGearError
from ._error import complex_residual, n_residuals, residual_weight
from ._measured import MeasuredFRF, check_measured
from ._optimise import OPTIMISERS
from ._parameterisation import SupportBounds, SupportParameterisation
from ._support_frf import DIRECT, NAMES, UNITS, SupportParams, support_frf
from ._uncertainty import gauss_newton_covariance, intervals


class FitResult(eqx.Module):
    """An identified support: ``params`` (per bearing), θ and its covariance, the physical values' covariance
    (order :data:`NAMES`), 95 % intervals ``lower``/``upper`` (N/m, N s/m), the FRF error E before (at the guess)
    and after, the residual standard deviation s, the degrees of freedom n − p, the local optimiser's steps, whether
    it converged and whether θ ended on a bound."""

    params: SupportParams
    initial: SupportParams
    theta: Float[Array, "8"]
    covariance: Float[Array, "8 8"]
    value_covariance: Float[Array, "8 8"]
    lower: Float[Array, "8"]
    upper: Float[Array, "8"]
    initial_error: Float[Array, ""]
    error: Float[Array, ""]
    sigma: Float[Array, ""]
    dof: Float[Array, ""]
    steps: Int[Array, ""]
    converged: Bool[Array, ""]
    at_bound: Bool[Array, ""]

    @property
    def values(self) -> Float[Array, "8"]:
        return self.params.values()

    @property
    def std(self) -> Float[Array, "8"]:
        """Standard deviations of the physical values (delta method)."""
        return jnp.sqrt(jnp.diagonal(self.value_covariance, axis1=-2, axis2=-1))

    def covers(self, truth: SupportParams) -> Bool[Array, "8"]:
        """Whether each 95 % interval holds the true value."""
        v = truth.values()
        return (self.lower <= v) & (v <= self.upper)

    def table(self) -> list[dict]:
        """Rows (name, unit, initial, value, lower, upper, std) as floats, for reports."""
        cols = [np.asarray(x) for x in (self.initial.values(), self.values, self.lower, self.upper, self.std)]
        return [dict(name=n, unit=u, initial=float(a), value=float(b), lower=float(c), upper=float(d), std=float(e))
                for n, u, a, b, c, d, e in zip(NAMES, UNITS, *cols)]


def _problem_residual(param: SupportParameterisation, measured: MeasuredFRF, weight):
    def residual(theta, args):
        return complex_residual(support_frf(param.params(theta), measured.frequency), measured, weight)
    return residual


def start_grid(theta_guess: Float[Array, "8"], points: int = 5, decades: float = 1.0,
               coupling: tuple[float, ...] = (-0.3, 0.0, 0.3)) -> Float[Array, "S 8"]:
    """The multi-start grid about θ of the guess (module docstring): the guess itself, then the product of ln k_xx,
    ln k_yy over ±``decades`` in ``points`` steps, ln c_xx, ln c_yy over ±``decades`` in 3 steps and the stiffness
    coupling ratios ρ_kxy, ρ_kyx over ``coupling`` (damping coupling 0)."""
    if points <= 1:
        return theta_guess[None]
    k = jnp.linspace(-decades, decades, points) * jnp.log(10.0)
    c = jnp.linspace(-decades, decades, 3) * jnp.log(10.0)
    r = jnp.asarray(coupling, dtype=float)
    kx, ky, cx, cy, r1, r2 = (a.ravel() for a in jnp.meshgrid(k, k, c, c, r, r, indexing="ij"))
    z = jnp.zeros_like(kx)
    grid = jnp.stack([theta_guess[0] + kx, r1, r2, theta_guess[3] + ky, theta_guess[4] + cx, z, z,
                      theta_guess[7] + cy], -1)
    return jnp.concatenate([theta_guess[None], grid])


def fit_support(measured: MeasuredFRF, guess: SupportParams, method: str = "lm", bounds: SupportBounds | None = None,
                resonance_weight: float = 0.0, floor: float = 1e-3, points: int = 5, decades: float = 1.0,
                starts: int = 8, screen_steps: int = 24, **options) -> FitResult:
    """Identify the eight per-bearing support parameters (mass and bearing count as in ``guess``) from measured
    acceleration FRFs (module docstring; the error in :mod:`jgear.updating._error`).

    Args:
        measured: the FRFs (2×2, any subset of channels measured).
        guess: initial guess; its direct stiffness and damping must be > 0 (may be 10× off: the grid covers it).
        method: "lm" (optimistix Levenberg–Marquardt, default), "adam", "lbfgs" or "adam_lbfgs" (optax).
        bounds: :class:`SupportBounds` (optax methods project onto them; LM reports ``at_bound``).
        resonance_weight, floor: of the FRF error.
        points, decades, starts: the multi-start grid (``points=1``: the guess alone) and how many of its best
            points start the local optimiser.
        screen_steps: the optimiser's budget from each start; the best result is then run to convergence
            (``steps`` counts both legs of that start).
        options: passed to the optimiser (``max_steps``, tolerances).

    Example::

        guess = SupportParams.from_values(k_xx=1e8, k_yy=1e8, c_xx=300.0, c_yy=300.0, mass=5.0)
        fit = fit_support(read_frf("housing.uff"), guess)
        fit.params.stiffness, fit.lower, fit.upper
    """
    if method not in OPTIMISERS:
        raise JGearError(f"fit.method: one of {tuple(OPTIMISERS)}, got {method!r}")
    check_measured(measured, min_points=8)
    if tuple(jnp.shape(measured.frf)[1:]) != (2, 2):
        raise JGearError(f"{measured.source}: the support fit needs a 2×2 FRF matrix, "
                         f"got {jnp.shape(measured.frf)[1:]}")
    bounds = SupportBounds() if bounds is None else bounds
    param = SupportParameterisation.about(guess)
    lo, hi = param.box(bounds)
    weight = residual_weight(measured, resonance_weight, floor)
    residual = _problem_residual(param, measured, weight)
    n = n_residuals(measured)
    error = lambda th: 0.5 * jnp.sum(residual(th, None) ** 2) / n
    theta_guess = param.theta(guess)
    grid = jnp.clip(start_grid(theta_guess, points, decades), lo, hi)
    best = jnp.argsort(jax.vmap(error)(grid))[: min(starts, grid.shape[0])]
    run = OPTIMISERS[method]

    def solve(th0, opts):
        return run(residual, th0, None, **opts) if method == "lm" else run(residual, th0, None, lo, hi, **opts)

    if best.size == 1:
        theta, steps, ok = solve(grid[best[0]], options)
    else:
        screen = {**options, "max_steps": screen_steps}
        if method == "adam_lbfgs":
            screen["adam_steps"] = min(options.get("adam_steps", 200), screen_steps)
        thetas, steps1, _ = jax.vmap(lambda th0: solve(th0, screen))(grid[best])
        errors = jnp.where(jnp.all(jnp.isfinite(thetas), -1), jax.vmap(error)(thetas), jnp.inf)
        i = jnp.argmin(errors)
        theta, steps2, ok = solve(thetas[i], options)
        steps = steps1[i] + steps2
    cov, s2, dof = gauss_newton_covariance(residual, theta, None, n)
    values, vcov, lower, upper = intervals(param.values, theta, cov, dof, DIRECT)
    tol = 1e-9 * (hi - lo)
    return FitResult(param.params(theta), guess, theta, cov, vcov, lower, upper, error(theta_guess), error(theta),
                     jnp.sqrt(s2), dof, steps, ok, jnp.any((theta <= lo + tol) | (theta >= hi - tol)))


#: :func:`fit_support` compiled once per FRF shape and option set (``eqx.filter_jit``; arrays traced, the rest static).
fit_support_jit = eqx.filter_jit(fit_support)
