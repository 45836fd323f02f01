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


class StepGrid(eqx.Module):
    """A jump-aligned step grid: ``times`` (K, M+1) step times of each output interval (padded with its end),
    ``at_jump`` (K, M+1) which of them are jumps, ``n_pre`` outputs before the first sample (static). Leaves are
    arrays, so the grids of a batch (cases at different speeds: different jump times) stack and ``vmap``."""

    times: Float[Array, "K M1"]
    at_jump: Array
    n_pre: int = eqx.field(static=True)

    @property
    def steps(self) -> Array:
        """Number of non-empty steps."""
        return jnp.sum(jnp.diff(self.times, axis=-1) > 0, axis=(-1, -2))


def aligned_grid(ts: np.ndarray, sample_rate: float, steps_per_sample: int, jump_ts: np.ndarray,
                 width: int | None = None) -> StepGrid:
    """The step grid for outputs 0, the transient cut into sample intervals, then the sample times ts: each output
    interval [o_k, o_k+1] is cut into ``steps_per_sample`` equal steps plus the jumps that fall inside it. An even
    point closer than 1e-6 of a step to a jump is moved onto the jump (a zero-length step, skipped). ``width``
    (≥ the natural one) pads every interval to that many points, so that grids of several cases stack.
    Vectorised NumPy (no loop over intervals)."""
    ts = np.asarray(ts, dtype=float)
    m = int(np.ceil(ts[0] * sample_rate - 1e-9))
    pre = np.linspace(0.0, ts[0], m + 1)[:-1] if m > 0 else np.zeros(0)
    outs = np.concatenate([pre, ts])
    a, b = outs[:-1], outs[1:]
    jumps = np.sort(np.asarray(jump_ts, dtype=float).ravel())
    jumps = jumps[(jumps > a[0]) & (jumps < b[-1])] if jumps.size else jumps
    lo = np.searchsorted(jumps, a, side="right")  # jumps strictly inside (a, b)
    hi = np.searchsorted(jumps, b, side="left")
    count = hi - lo
    n_in = int(count.max()) if count.size else 0
    h = (b - a)[:, None] / steps_per_sample
    even = a[:, None] + h * np.arange(steps_per_sample)[None, :]  # a and the interior even points
    if n_in:
        j = lo[:, None] + np.arange(n_in)[None, :]
        inner = np.where(np.arange(n_in)[None, :] < count[:, None], jumps[np.minimum(j, jumps.size - 1)], b[:, None])
        valid = (np.arange(n_in)[None, :] < count[:, None])[:, None, :]
        # an interior even point within 1e-6 of a step of a jump moves onto it
        near = (np.abs(even[:, 1:, None] - inner[:, None, :]) < 1e-6 * h[:, :, None]) & valid
        even[:, 1:] = np.where(near.any(-1), np.where(near, inner[:, None, :], -np.inf).max(-1), even[:, 1:])
        pts = np.sort(np.concatenate([even, inner, b[:, None]], axis=1), axis=1)
    else:
        pts = np.concatenate([even, b[:, None]], axis=1)
    if width is not None:
        if width < pts.shape[1]:
            raise ValueError(f"aligned_grid.width: at least {pts.shape[1]} points are needed, got {width}")
        pts = np.concatenate([pts, np.repeat(b[:, None], width - pts.shape[1], axis=1)], axis=1)
    at_jump = np.isin(pts, jumps) if jumps.size else np.zeros(pts.shape, bool)
    return StepGrid(jnp.asarray(pts), jnp.asarray(at_jump), int(pre.size))


def stack_grids(grids: list[StepGrid]) -> StepGrid:
    """Stack the grids of several cases (same outputs) into one batched grid, padding each interval to the widest."""
    width = max(g.times.shape[1] for g in grids)
    if len({g.n_pre for g in grids}) != 1 or len({g.times.shape[0] for g in grids}) != 1:
        raise ValueError("stack_grids: the grids must have the same output times")

    def pad(x, fill_last):
        extra = width - x.shape[1]
        fill = jnp.repeat(x[:, -1:], extra, axis=1) if fill_last else jnp.zeros((x.shape[0], extra), x.dtype)
        return jnp.concatenate([x, fill], axis=1)

    return StepGrid(jnp.stack([pad(g.times, True) for g in grids]), jnp.stack([pad(g.at_jump, True) for g in grids]),
                    grids[0].n_pre)


def solve_on_grid(model, y0: Float[Array, " n"], grid: StepGrid,
                  solver: diffrax.AbstractSolver) -> tuple[Float[Array, "K+1 n"], Array]:
    """States at the output times (grid.times[:, 0] and the last end) and diffrax's result code (``nonfinite`` if
    the step is too large for the model). A step that starts at a jump re-evaluates its first stage (``made_jump``);
    the others reuse the last stage of the step before (FSAL solvers). The grid may be traced (a vmapped batch)."""
    term = diffrax.ODETerm(model)
    times, at_jump = jnp.asarray(grid.times), jnp.asarray(grid.at_jump)
    eps = 1e-7 * jnp.diff(times, axis=1)
    lo = times[:, :-1] + jnp.where(at_jump[:, :-1], eps, 0.0)
    hi = times[:, 1:] - jnp.where(at_jump[:, 1:], eps, 0.0)
    a, b, jump = times[:, :-1], times[:, 1:], at_jump[:, :-1]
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
