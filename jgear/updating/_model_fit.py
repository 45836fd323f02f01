"""Updating the supports of the whole 6-DOF gear model from FRFs measured on it (housing / bearing points).

The fitted parameters are log scale factors θ = ln s of the diagonal support stiffness (and, with
``damping=True``, damping) of the chosen members and axes: K_m ← S^{1/2} K_m S^{1/2}, S = diag(s_x, s_y), which
scales k_xx by s_x, k_yy by s_y and the cross terms by √(s_x s_y) (their ratio to the direct terms is kept).
The residual is the relative complex FRF error of :mod:`._error` between the model's FRF (:func:`model_frf`; the
model is linearised once and only its support blocks of K and C are replaced, exact since the support forces are
linear and independent of the mesh) and the measurement at the given input/output DOFs, minimised by the optimisers
of :func:`fit_support` from a multi-start grid over the stiffness factors; uncertainties as in :mod:`._uncertainty`,
for the updated diagonal values.
"""

from __future__ import annotations

import itertools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Bool, Float, Int

from .._members import MEMBERS as _MEMBERS
from ..dynamics import BendingTorsionPair
from ..errors import JGearError
from ._error import complex_residual, n_residuals, residual_weight
from ._measured import MeasuredFRF, check_measured
from ._model_frf import embed_supports, frf_from_matrices, linear_matrices
from ._optimise import OPTIMISERS
from ._uncertainty import gauss_newton_covariance, intervals


class ModelFitResult(eqx.Module):
    """The updated ``model``; ``names`` of the fitted diagonal entries ("support.stiffness[pinion].xx", ...), their
    updated ``values`` (N/m, N s/m, totals as the model takes them), 95 % intervals, θ = ln s and its covariance,
    the FRF error before and after, s, n − p, steps, converged."""

    model: BendingTorsionPair
    names: tuple[str, ...] = eqx.field(static=True)
    values: Float[Array, " p"]
    lower: Float[Array, " p"]
    upper: Float[Array, " p"]
    theta: Float[Array, " p"]
    covariance: Float[Array, "p p"]
    initial_error: Float[Array, ""]
    error: Float[Array, ""]
    sigma: Float[Array, ""]
    dof: Float[Array, ""]
    steps: Int[Array, ""]
    converged: Bool[Array, ""]


def _entries(members, damping):
    out = []
    for field in ("support_stiffness", "support_damping") if damping else ("support_stiffness",):
        for m in members:
            for a in (0, 1):
                out.append((field, _MEMBERS.index(m), a))
    return out


def _scaled(model, entries, theta):
    s = {f: jnp.ones((2, 2)) for f in ("support_stiffness", "support_damping")}
    for (field, m, a), t in zip(entries, theta):
        s[field] = s[field].at[m, a].set(jnp.exp(t))
    new = {}
    for field, sc in s.items():
        root = jnp.sqrt(sc)
        new[field] = getattr(model, field) * root[:, :, None] * root[:, None, :]
    return eqx.tree_at(lambda mm: (mm.support_stiffness, mm.support_damping), model,
                       (new["support_stiffness"], new["support_damping"]))


def fit_model_support(model: BendingTorsionPair, measured: MeasuredFRF, inputs, outputs,
                      members=_MEMBERS, damping: bool = False, method: str = "lm",
                      resonance_weight: float = 0.0, floor: float = 1e-3, points: int = 3, decades: float = 0.5,
                      starts: int = 1, **options) -> ModelFitResult:
    """Fit the support stiffness (and damping) diagonals of ``members`` so that the model's FRFs at ``inputs`` →
    ``outputs`` (DOF names, :data:`DOFS`) match ``measured`` ((F, len(outputs), len(inputs)) accelerances).

    The start grid spans ±``decades`` in ``points`` steps on every stiffness factor; the ``starts`` best start the
    local optimiser (``method`` as in :func:`fit_support`). Traceable (jit/vmap) for a fixed DOF selection.
    """
    if method not in OPTIMISERS:
        raise JGearError(f"fit.method: one of {tuple(OPTIMISERS)}, got {method!r}")
    for m in members:
        if m not in _MEMBERS:
            raise JGearError(f"fit.members: 'pinion' and/or 'gear', got {m!r}")
    entries = _entries(tuple(members), damping)
    p = len(entries)
    check_measured(measured, min_points=p)
    shape = (len(outputs), len(inputs))
    if tuple(jnp.shape(measured.frf)[1:]) != shape:
        raise JGearError(f"{measured.source}: FRF matrix {tuple(jnp.shape(measured.frf)[1:])} does not match "
                         f"{len(outputs)} outputs × {len(inputs)} inputs")
    weight = residual_weight(measured, resonance_weight, floor)
    n = n_residuals(measured)

    m0, c0, k0 = linear_matrices(model)  # supports enter K and C linearly: swapped, not relinearised
    c0, k0 = c0 - embed_supports(model.support_damping), k0 - embed_supports(model.support_stiffness)

    def residual(theta, args):
        upd = _scaled(model, entries, theta)
        k = k0 + embed_supports(upd.support_stiffness)
        c = c0 + embed_supports(upd.support_damping)
        return complex_residual(frf_from_matrices(m0, c, k, measured.frequency, inputs, outputs), measured, weight)

    error = lambda th: 0.5 * jnp.sum(residual(th, None) ** 2) / n
    n_k = sum(1 for e in entries if e[0] == "support_stiffness")
    axis = np.linspace(-decades, decades, points) * np.log(10.0) if points > 1 else np.zeros(1)
    grid = np.array([list(g) + [0.0] * (p - n_k) for g in itertools.product(axis, repeat=n_k)])
    grid = jnp.asarray(grid)
    best = jnp.argsort(jax.vmap(error)(grid))[: min(starts, grid.shape[0])]
    lo, hi = jnp.full(p, -7 * np.log(10.0)), jnp.full(p, 7 * np.log(10.0))
    run = OPTIMISERS[method]
    solve = (lambda t0: run(residual, t0, None, **options)) if method == "lm" else \
        (lambda t0: run(residual, t0, None, lo, hi, **options))
    if best.size == 1:
        theta, step, ok = solve(grid[best[0]])
    else:
        thetas, steps, oks = jax.vmap(solve)(grid[best])
        errors = jnp.where(jnp.all(jnp.isfinite(thetas), -1), jax.vmap(error)(thetas), jnp.inf)
        i = jnp.argmin(errors)
        theta, step, ok = thetas[i], steps[i], oks[i]
    cov, s2, dof = gauss_newton_covariance(residual, theta, None, n)

    def values(th):
        upd = _scaled(model, entries, th)
        return jnp.stack([getattr(upd, f)[m, a, a] for f, m, a in entries])

    v, _, lower, upper = intervals(values, theta, cov, dof, np.ones(p, bool))
    names = tuple(f"{f.replace('_', '.')}[{_MEMBERS[m]}].{'xy'[a] * 2}" for f, m, a in entries)
    return ModelFitResult(_scaled(model, entries, theta), names, v, lower, upper, theta, cov, error(jnp.zeros(p)),
                          error(theta), jnp.sqrt(s2), dof, step, ok)
