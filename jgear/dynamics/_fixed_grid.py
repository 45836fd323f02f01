"""A fixed-step solve on a grid aligned to the samples and to the stiffness jumps (tooth engagement).

An adaptive solver spends most of its steps and rejections at the jumps of k(θ), and under ``vmap`` every case waits
for the slowest. With the jump times known (stiffness at the nominal angle Ω t), the grid can hold them: each sample
interval is cut into ``steps_per_sample`` equal steps plus the jumps that fall inside it, and each step is one step
of a diffrax Runge–Kutta solver (its tableau, ``solver.step``) with the step's window as ``args``, so the vector
field sees the stiffness of that step's side of a jump even at its end stages (:func:`~jgear.dynamics._base.step_time`).
No step straddles a jump, so the solver keeps its order; every case of a batch takes the same steps, so ``vmap``
costs one vectorised loop. The price is no error control: the accuracy is that of the step (measured in
``benchmarks/dynamics.py`` against a tight adaptive reference).

Layout: the steps are stored in chunks of ``chunk`` output intervals, each chunk padded with zero-length steps to
one width. A jump adds a step to its chunk only, so the padding costs (most jumps per chunk − mean) / width of the
work; the earlier layout padded every sample interval to the widest one (a third of the steps were empty at
2 steps per sample, two thirds at 1).
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from ._base import StepWindow


class StepGrid(eqx.Module):
    """A jump-aligned step grid in chunks: ``times`` (C, S+1) the step times of each chunk (padded with its end),
    ``at_jump`` (C, S+1) which of them are jumps, ``outputs`` (C, L) the step (1 … S) at whose end each output of
    the chunk lies; ``n_out`` the number of outputs (the start, then one per output interval) and ``n_pre`` how many
    of them precede the first sample (the transient), both static. Leaves are arrays, so the grids of a batch (cases
    at different speeds: different jump times) stack (:func:`stack_grids`) and ``vmap``."""

    times: Float[Array, "C S1"]
    at_jump: Array
    outputs: Int[Array, "C L"]
    n_out: int = eqx.field(static=True)
    n_pre: int = eqx.field(static=True)

    @property
    def width(self) -> int:
        """Steps per chunk (S), padding included."""
        return self.times.shape[-1] - 1

    @property
    def steps(self) -> Array:
        """Number of non-empty steps."""
        return jnp.sum(jnp.diff(self.times, axis=-1) > 0, axis=(-1, -2))

    def padded(self, width: int) -> StepGrid:
        """The same grid with every chunk padded to ``width`` steps (zero-length steps at its end)."""
        extra = width - self.width
        if extra < 0:
            raise ValueError(f"StepGrid.padded: width {width} is below the grid's {self.width} steps per chunk")
        if extra == 0:
            return self
        pad = lambda x: jnp.concatenate([x, jnp.repeat(x[..., -1:], extra, axis=-1)], axis=-1)
        return StepGrid(pad(self.times), pad(self.at_jump), self.outputs, self.n_out, self.n_pre)


def aligned_grid(ts: np.ndarray, sample_rate: float, steps_per_sample: int, jump_ts: np.ndarray,
                 width: int | None = None, chunk: int = 64, start: float = 0.0) -> StepGrid:
    """The step grid for outputs ``start``, the transient [start, ts[0]) cut into sample intervals, then the sample
    times ts: each output interval [o_k, o_k+1] is cut into ``steps_per_sample`` equal steps plus the jumps that fall
    inside it. An interior even point closer than 1e-6 of a step to a jump is moved onto the jump. The steps are
    stored in chunks of ``chunk`` output intervals; ``width`` (≥ the natural one) pads every chunk to that many
    steps, so that grids of several cases or parameter values share one compiled solve. Vectorised NumPy."""
    ts = np.asarray(ts, dtype=float)
    if steps_per_sample < 1 or chunk < 1:
        raise ValueError(f"aligned_grid: steps_per_sample and chunk must be >= 1, got {steps_per_sample}, {chunk}")
    m = int(np.ceil((ts[0] - start) * sample_rate - 1e-9))
    pre = np.linspace(start, ts[0], m + 1)[:-1] if m > 0 else np.zeros(0)
    outs = np.concatenate([pre, ts])
    a, b = outs[:-1], outs[1:]
    h = (b - a)[:, None] / steps_per_sample
    interior = (a[:, None] + h * np.arange(1, steps_per_sample)[None, :]).ravel()
    h_int = np.repeat(h[:, 0], steps_per_sample - 1)
    jumps = np.sort(np.asarray(jump_ts, dtype=float).ravel())
    jumps = jumps[(jumps > outs[0]) & (jumps < outs[-1])]
    if jumps.size and interior.size:  # an interior even point within 1e-6 of a step of a jump is dropped
        i = np.searchsorted(interior, jumps)
        for j in (np.clip(i - 1, 0, interior.size - 1), np.clip(i, 0, interior.size - 1)):
            near = np.abs(interior[j] - jumps) < 1e-6 * h_int[j]
            interior = np.where(np.isin(np.arange(interior.size), j[near]), np.nan, interior)
        keep = ~np.isnan(interior)
        interior = interior[keep]
    pts = np.unique(np.concatenate([outs, interior, jumps]))
    pos = np.searchsorted(pts, outs)  # where each output is (exact: the same floats)
    n_out = outs.size
    n_chunks = -(-(n_out - 1) // chunk)
    pos = np.concatenate([pos, np.full(n_chunks * chunk + 1 - n_out, pos[-1])])
    first = pos[:-1:chunk]  # each chunk's first point
    last = pos[chunk::chunk]
    natural = int((last - first).max())
    if width is None:
        width = natural
    if width < natural:
        raise ValueError(f"aligned_grid.width: at least {natural} steps per chunk are needed, got {width}")
    idx = np.minimum(first[:, None] + np.arange(width + 1)[None, :], last[:, None])
    times = pts[idx]
    at_jump = np.isin(times, jumps) if jumps.size else np.zeros(times.shape, bool)
    outputs = pos[1:].reshape(n_chunks, chunk) - first[:, None]
    return StepGrid(jnp.asarray(times), jnp.asarray(at_jump), jnp.asarray(outputs, dtype=jnp.int32), int(n_out),
                    int(pre.size))


def stack_grids(grids: list[StepGrid]) -> StepGrid:
    """Stack the grids of several cases (same outputs) into one batched grid, padding each chunk to the widest."""
    if len({(g.n_pre, g.n_out, g.outputs.shape) for g in grids}) != 1:
        raise ValueError("stack_grids: the grids must have the same output times")
    width = max(g.width for g in grids)
    return jax.tree_util.tree_map(lambda *x: jnp.stack(x), *(g.padded(width) for g in grids))


def step_windows(grid: StepGrid) -> tuple[Array, Array, Array, Array]:
    """(a, b, lo, hi), each (C, S): every step's ends and the window its mesh is evaluated in (:class:`StepWindow`:
    an end at a jump moved inwards by 1e-7 of the step)."""
    times, at_jump = jnp.asarray(grid.times), jnp.asarray(grid.at_jump)
    eps = 1e-7 * jnp.diff(times, axis=-1)
    lo = times[:, :-1] + jnp.where(at_jump[:, :-1], eps, 0.0)
    hi = times[:, 1:] - jnp.where(at_jump[:, 1:], eps, 0.0)
    return times[:, :-1], times[:, 1:], lo, hi


def solve_on_grid(model, y0: Float[Array, " n"], grid: StepGrid,
                  solver: diffrax.AbstractSolver) -> tuple[Float[Array, "K n"], Array]:
    """States at the grid's ``n_out`` output times and diffrax's result code (``nonfinite`` if the step is too large
    for the model). The grid may be traced (a vmapped batch).

    A model whose mesh is a function of time alone (:func:`samples_mesh_in_time`: the stiffness at the nominal angle
    Ω t) with an explicit Runge–Kutta solver takes the fast path :func:`solve_sampled`: the mesh is evaluated for
    every stage of a block of steps at once (its stage times are known from the grid) and the steps then run the
    tableau with those values. Any other model or solver: diffrax's ``solver.step`` per step, where a step that starts
    at a jump re-evaluates its first stage (``made_jump``) and the others reuse the last stage of the step before
    (FSAL solvers). The two give the same steps of the same method (to rounding, ~1e-15)."""
    tableau = explicit_tableau(solver)
    if tableau is not None and samples_mesh_in_time(model):
        return solve_sampled(model, y0, grid, tableau)
    term = diffrax.ODETerm(model)
    a, b, lo, hi = step_windows(grid)
    jump = jnp.asarray(grid.at_jump)[:, :-1]
    state0 = solver.init(term, a[0, 0], b[0, 0], y0, StepWindow(lo[0, 0], hi[0, 0]))

    def substep(carry, step):
        y, state = carry
        a, b, lo, hi, jump = step
        y1, _, _, state1, _ = solver.step(term, a, b, y, StepWindow(lo, hi), state, made_jump=jump)
        keep = b > a  # padding: zero-length steps change nothing
        carry = jax.tree_util.tree_map(lambda new, old: jnp.where(keep, new, old), (y1, state1), (y, state))
        return carry, carry[0]

    def one_chunk(carry, row):
        *steps, out = row
        carry, ys = jax.lax.scan(substep, carry, tuple(steps))
        return carry, ys[out - 1]

    _, ys = jax.lax.scan(one_chunk, (y0, state0), (a, b, lo, hi, jump, grid.outputs))
    ys = jnp.concatenate([y0[None], ys.reshape(-1, y0.size)[: grid.n_out - 1]])
    return ys, _result(ys)


def _result(ys):
    finite = jnp.all(jnp.isfinite(ys))
    return jnp.where(finite, diffrax.RESULTS.successful._value, diffrax.RESULTS.nonfinite._value)


# ---- the fast path: the mesh sampled at the stage times of a block of steps -----------------------------------------

BLOCK_STEPS = 1024  # steps whose stage values of the mesh are evaluated together (memory: steps x stages x contacts)


def explicit_tableau(solver) -> tuple[np.ndarray, tuple[np.ndarray, ...], np.ndarray] | None:
    """(c, a, b) of an explicit diffrax Runge–Kutta solver (one Butcher tableau), the trailing stages of weight 0
    dropped (the FSAL stage f(t1, y1) is the next step's first); None for any other solver."""
    if not isinstance(solver, diffrax.AbstractERK):
        return None
    tab = solver.tableau
    if not isinstance(tab, diffrax.ButcherTableau) or tab.implicit or float(tab.c1) != 0.0:
        return None
    b = np.asarray(tab.b_sol, dtype=float)
    c = np.concatenate([[0.0], np.asarray(tab.c, dtype=float)])
    a = tuple(np.asarray(row, dtype=float) for row in tab.a_lower)
    s = b.size
    while s > 1 and b[s - 1] == 0.0:
        s -= 1
    return c[:s], a[: s - 1], b[:s]


def samples_mesh_in_time(model) -> bool:
    """Whether ``model``'s vector field reads its mesh only through ``mesh.stiffness.contacts(θ)`` and
    ``.local_angles(θ)`` at the nominal angle θ = Ω·step_time(t) (so the mesh is a function of the step's time, not
    of the state): the 6-DOF pair without ``parametric`` and the torsional pair, over a plain :class:`MeshInterface`.
    Other models (gear trains, the helical housing, modulated meshes) take diffrax's step."""
    from ._bending_torsion import BendingTorsionPair
    from ._mesh_interface import MeshInterface
    from ._torsional import TorsionalPair

    if type(model) is BendingTorsionPair:
        if model.parametric:
            return False
    elif type(model) is not TorsionalPair:
        return False
    return type(model.mesh) is MeshInterface and model.mesh.mean is not None


class SampledStiffness(eqx.Module):
    """The contacts of a mesh stiffness at one stage, evaluated beforehand: what a model's
    :meth:`MeshInterface.force_and_sliding` reads (``contacts``, ``local_angles``); the angle it is called with is
    the one the values were computed at (:func:`solve_sampled`)."""

    k: Array
    gap: Array
    local: Array

    def contacts(self, theta):
        return self.k, self.gap

    def local_angles(self, theta):
        return self.local

    def __call__(self, theta):
        raise NotImplementedError("SampledStiffness: only contacts and local_angles are sampled")


def solve_sampled(model, y0: Float[Array, " n"], grid: StepGrid,
                  tableau: tuple[np.ndarray, tuple[np.ndarray, ...], np.ndarray]) -> tuple[Float[Array, "K n"], Array]:
    """:func:`solve_on_grid` for a model whose mesh is a function of time (:func:`samples_mesh_in_time`) with the
    explicit tableau (c, a, b) (:func:`explicit_tableau`).

    The steps are taken in blocks of whole chunks (about ``BLOCK_STEPS`` steps). For a block the stage times
    t = clip(a + c_i h, lo, hi) of all its steps are known, so the mesh contacts at Ω t are evaluated for all of them
    in one vectorised call; each step then evaluates the model's vector field at its stages with the mesh replaced by
    that stage's values (:class:`SampledStiffness`): the same arithmetic as evaluating the mesh inside the vector
    field, without a table look-up in the sequential loop (the states equal diffrax's ``solver.step`` on the grid to
    rounding; the solve of a 1 s record is about twice as fast). The stage loop is rolled (unrolled, XLA compiles
    longer and runs no faster). Every step evaluates its first stage at its own start (no FSAL reuse): after a jump
    it must; elsewhere it equals the previous step's last stage (same time, state and window), so the count of
    vector-field evaluations is the same."""
    c, a_rows, b_w = tableau
    ns = c.size
    stiffness = model.mesh.stiffness
    times = jnp.asarray(grid.times)
    t0, t1, lo, hi = step_windows(grid)
    n_chunks, width = t0.shape
    per = max(1, min(n_chunks, BLOCK_STEPS // max(width, 1)))  # chunks per block
    n_blocks = -(-n_chunks // per)
    extra = n_blocks * per - n_chunks
    outputs = grid.outputs
    if extra:  # padding chunks of zero-length steps at the end time
        end = jnp.broadcast_to(times[-1:, -1:], (extra, width))
        t0, t1, lo, hi = (jnp.concatenate([x, end]) for x in (t0, t1, lo, hi))
        outputs = jnp.concatenate([outputs, jnp.ones((extra, outputs.shape[1]), outputs.dtype)])
    block = lambda x: x.reshape((n_blocks, per * width) + x.shape[2:])
    offsets = (jnp.arange(per) * width)[:, None]  # each chunk's first step in its block
    out_idx = (outputs.reshape(n_blocks, per, -1) - 1 + offsets).reshape(n_blocks, -1)
    A = np.zeros((ns, ns))  # the stage coefficients, row i for stage i (row 0: the first stage, at the step's start)
    for i, row in enumerate(a_rows):
        A[i + 1, : row.size] = row
    A, c_stage, weights = jnp.asarray(A), jnp.asarray(c), jnp.asarray(b_w)

    def step(y, xs):
        a, b, lo, hi, k, gap, local = xs
        h = b - a
        window = StepWindow(lo, hi)

        def stage(i, ks):  # as diffrax's stage loop: the increments h f_i in the rows of ks
            yi = y + (A[i][:, None] * ks).sum(0)
            at = eqx.tree_at(lambda m: m.mesh.stiffness, model, SampledStiffness(k[i], gap[i], local[i]))
            return ks.at[i].set(h * at(a + c_stage[i] * h, yi, window))

        ks = jax.lax.fori_loop(0, ns, stage, jnp.zeros((ns, y.size), y.dtype))
        y1 = y + weights @ ks
        y1 = jnp.where(b > a, y1, y)  # padding: zero-length steps change nothing
        return y1, y1

    def one_block(y, row):
        a, b, lo, hi, out = row
        ts = jnp.clip(a[:, None] + c[None, :] * (b - a)[:, None], lo[:, None], hi[:, None])  # (steps, stages)
        theta = model.speed * ts
        k, gap = stiffness.contacts(theta)
        local = stiffness.local_angles(theta)
        y, ys = jax.lax.scan(step, y, (a, b, lo, hi, k, gap, local))
        return y, ys[out]

    _, ys = jax.lax.scan(one_block, y0, (block(t0), block(t1), block(lo), block(hi), out_idx))
    ys = jnp.concatenate([y0[None], ys.reshape(-1, y0.size)[: grid.n_out - 1]])
    return ys, _result(ys)


def throw_if_failed(ys, result, throw: bool):
    if not throw:
        return ys
    return eqx.error_if(ys, result != diffrax.RESULTS.successful._value,
                        "simulate: the fixed-grid solve gave non-finite states (the step is too large for this model: "
                        "raise steps_per_sample or use AdaptiveStepping)")
