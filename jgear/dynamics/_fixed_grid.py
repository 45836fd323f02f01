"""A fixed-step solve on a grid aligned to the samples and to the stiffness jumps (tooth engagement).

An adaptive solver spends most of its steps and rejections at the jumps of k(θ), and under ``vmap`` every case waits
for the slowest. With the jump times known (stiffness at the nominal angle Ω t), the grid can hold them: each sample
interval is cut into ``steps_per_sample`` equal steps plus the jumps that fall inside it, and each step is one step
of a diffrax Runge–Kutta solver (its tableau, ``solver.step``) with the step's window as ``args``, so the vector
field sees the stiffness of that step's side of a jump even at its end stages (:func:`~jgear.dynamics._base.step_time`).
No step straddles a jump, so the solver keeps its order; every case of a batch takes the same steps, so ``vmap``
costs one vectorised loop. The price is no error control: the accuracy is that of the step (measured in
``benchmarks/dynamics.py`` against a tight adaptive reference).
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ._base import StepWindow


def aligned_grid(ts: np.ndarray, sample_rate: float, steps_per_sample: int, jump_ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """(grid (K, M+1), at_jump (K, M+1), n_pre): for each output interval [o_k, o_k+1] its M+1 step times (padded
    with the end) and which of them are jumps; the outputs o are 0, the transient cut into sample intervals, then
    the sample times ts; n_pre outputs precede ts."""
    ts = np.asarray(ts, dtype=float)
    m = int(np.ceil(ts[0] * sample_rate - 1e-9))
    pre = np.linspace(0.0, ts[0], m + 1)[:-1] if m > 0 else np.zeros(0)
    outs = np.concatenate([pre, ts])
    jumps = np.sort(np.asarray(jump_ts, dtype=float).ravel())
    rows = []
    for a, b in zip(outs[:-1], outs[1:]):
        inner = jumps[(jumps > a) & (jumps < b)]
        even = a + (b - a) * np.arange(1, steps_per_sample) / steps_per_sample
        pts = np.unique(np.concatenate([[a], even, inner, [b]]))
        gap = np.diff(pts) > 1e-6 * (b - a) / steps_per_sample  # an even point on top of a jump goes
        pts = np.concatenate([pts[:1], pts[1:][gap]])
        pts[-1] = b
        rows.append(pts)
    width = max(r.size for r in rows)
    grid = np.stack([np.concatenate([r, np.full(width - r.size, r[-1])]) for r in rows])
    at_jump = np.isin(grid, jumps) if jumps.size else np.zeros(grid.shape, bool)
    return grid, at_jump, pre.size


def solve_on_grid(model, y0: Float[Array, " n"], grid: np.ndarray, at_jump: np.ndarray,
                  solver: diffrax.AbstractSolver) -> tuple[Float[Array, "K+1 n"], Array]:
    """States at the output times (grid[:, 0] and the last end) and diffrax's result code (``nonfinite`` if the step
    is too large for the model). A step that starts at a jump re-evaluates its first stage (``made_jump``); the
    others reuse the last stage of the step before (FSAL solvers)."""
    term = diffrax.ODETerm(model)
    h = np.diff(grid, axis=1)
    eps = 1e-7 * h
    lo = jnp.asarray(grid[:, :-1] + np.where(at_jump[:, :-1], eps, 0.0))
    hi = jnp.asarray(grid[:, 1:] - np.where(at_jump[:, 1:], eps, 0.0))
    a, b, jump = jnp.asarray(grid[:, :-1]), jnp.asarray(grid[:, 1:]), jnp.asarray(at_jump[:, :-1])
    state0 = solver.init(term, a[0, 0], b[0, 0], y0, StepWindow(lo[0, 0], hi[0, 0]))

    def substep(carry, step):
        y, state = carry
        a, b, lo, hi, jump = step
        y1, _, _, state1, _ = solver.step(term, a, b, y, StepWindow(lo, hi), state, made_jump=jump)
        keep = b > a  # padding: zero-length steps change nothing
        return jax.tree_util.tree_map(lambda new, old: jnp.where(keep, new, old), (y1, state1), (y, state)), None

    def interval(carry, row):
        carry, _ = jax.lax.scan(substep, carry, row)
        return carry, carry[0]

    _, ys = jax.lax.scan(interval, (y0, state0), (a, b, lo, hi, jump))
    ys = jnp.concatenate([y0[None], ys])
    finite = jnp.all(jnp.isfinite(ys))
    result = jnp.where(finite, diffrax.RESULTS.successful._value, diffrax.RESULTS.nonfinite._value)
    return ys, result


def throw_if_failed(ys, result, throw: bool):
    if not throw:
        return ys
    return eqx.error_if(ys, result != diffrax.RESULTS.successful._value,
                        "simulate: the fixed-grid solve gave non-finite states (the step is too large for this model: "
                        "raise steps_per_sample or use an adaptive controller)")
