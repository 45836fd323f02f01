"""The periodic steady state on a jump-aligned step grid, by multiple shooting over every step at once.

A model whose excitation repeats with a period T (one revolution of a faulty member; the mesh at the nominal angle
Ω t) settles on a T-periodic orbit. :func:`simulate` reaches it by stepping through a start-up transient and then
the period, one step after the other: the cost grows with the number of steps, that is with T (low speeds: long
revolutions), and none of it runs in parallel. Here every step of the period's grid is a shooting node. With
S_m the Runge–Kutta step map of step m (the same step of the same solver as the fixed-grid solve) and y_m the state
at node m, the orbit solves

    y_{m+1} = S_m(y_m),  m = 0 … M − 1,  y_M = y_0.

Newton's method linearises every step at once (``vmap`` of ``jacfwd`` of S_m: Φ_m = ∂S_m/∂y) and the correction d
of the cyclic, block-bidiagonal system d_{m+1} = Φ_m d_m + r_m (r_m = S_m(y_m) − y_{m+1}) follows from the
prefix compositions of the affine maps (Φ_m, r_m) (``jax.lax.associative_scan``, log-depth): with
(P_m, G_m) the composition of the first m maps, (I − P_M) d_0 = G_M and d_m = P_m d_0 + G_m. P_M is the monodromy
matrix. A model that is affine in the state along the orbit (the teeth stay in contact: the gear pair of the
diagnosis at any load that keeps them together) is solved by one Newton step exactly — the same discrete solution
the time-stepping reaches after an infinitely long transient; the second step measures the residual. Contact loss
(backlash) makes the step maps piecewise affine; from the in-contact orbit Newton then does not converge (measured on
the example pair with a 5 µm half backlash, 5 % load and a 3 µm mesh-order error: the mismatch grows, with or
without a backtracking line search), and the residual above the tolerance is reported in the result code: such
orbits are the time-domain solve's (or :func:`~jgear.dynamics.periodic_orbit`'s, shooting on one period).

A free rotation of the two gears (δ unchanged) is a zero mode: I − P_M is singular in it (a Jordan block at
multiplier 1: the angle grows with the conserved momentum, zero here). The correction is the minimum-norm solution
(pseudo-inverse with a relative cut-off), which leaves that rotation where the guess put it; no channel sees it.

Derivatives: the iterations run on parameters with their gradients stopped; one last Newton step from the converged
orbit, with Φ frozen, carries them: at the solution (r = 0) its derivative is the implicit-function one,
dy = (I − Φ-cycle)⁻¹ ∂r/∂p, for forward and reverse mode alike, at the cost of one more parallel step evaluation and
scan per tangent.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._base import StepWindow
from ._fixed_grid import StepGrid, step_windows

_BLOCK = 2048  # steps linearised together (memory: block × n × n × stages)
_RCOND = 1e-11  # relative singular-value cut-off of the cyclic solve (the free rotation)


class SteadyState(eqx.Module):
    """The orbit at the grid's outputs: ``ys`` (K, n) states (the last output, one period after the first, is
    dropped: it equals the first), ``residual`` the largest step mismatch |S_m(y_m) − y_{m+1}| in scaled units
    (state / ``scale``) before the final step, ``result`` diffrax's result code (``successful``, or
    ``max_steps_reached`` when Newton did not reach the tolerance, ``nonfinite``), ``iterations`` Newton steps."""

    ys: Float[Array, "K n"]
    residual: Float[Array, ""]
    result: Array
    iterations: Array


def _flat_steps(grid: StepGrid):
    return tuple(x.reshape(-1) for x in step_windows(grid))


def _step_map(model, solver, scale):
    """S(w; a, b, lo, hi) in scaled state w = y / scale: one step of ``solver`` (its first stage evaluated at the
    step's start, as after a jump); zero-length steps (padding) are the identity."""
    term = diffrax.ODETerm(model)

    def step(w, a, b, lo, hi):
        y = w * scale
        window = StepWindow(lo, hi)
        state = solver.init(term, a, b, y, window)
        y1 = solver.step(term, a, b, y, window, state, made_jump=True)[0]
        return jnp.where(b > a, y1 / scale, w)

    return step


def _blocked(fn, *xs):
    """``vmap(fn)`` over the leading axis in blocks of ``_BLOCK`` (bounded memory)."""
    m = xs[0].shape[0]
    per = min(_BLOCK, m)
    n_blocks = -(-m // per)
    pad = n_blocks * per - m
    padded = [jnp.concatenate([x, jnp.repeat(x[-1:], pad, axis=0)]) if pad else x for x in xs]
    blocks = [x.reshape((n_blocks, per) + x.shape[1:]) for x in padded]
    out = jax.lax.map(lambda row: jax.vmap(fn)(*row), tuple(blocks))
    return jax.tree_util.tree_map(lambda o: o.reshape((n_blocks * per,) + o.shape[2:])[:m], out)


def _compose(first, second):
    (p1, g1), (p2, g2) = first, second
    return p2 @ p1, jnp.einsum("...ij,...j->...i", p2, g1) + g2


def _cyclic_correction(phi, r):
    """d (M, n) with d_{m+1} = Φ_m d_m + r_m, d_M = d_0 (minimum norm in the singular directions)."""
    p, g = jax.lax.associative_scan(_compose, (phi, r))
    n = phi.shape[-1]
    p_total, g_total = jax.lax.stop_gradient(p[-1]), g[-1]
    d0 = jnp.linalg.pinv(jnp.eye(n) - p_total, rtol=_RCOND) @ g_total
    rest = jnp.einsum("mij,j->mi", p[:-1], d0) + g[:-1]
    return jnp.concatenate([d0[None], rest])


def periodic_steady_state(model, grid: StepGrid, solver: diffrax.AbstractSolver, y0: Float[Array, " n"],
                          scale: Float[Array, " n"], *, iterations: int = 8,
                          tol: float = 1e-9) -> SteadyState:
    """The T-periodic orbit of ``model`` on ``grid`` (outputs from t₀ to t₀ + T: the period's sample times and its
    end; :func:`aligned_grid` with ``start = ts[0]``), stepped with ``solver`` (any diffrax Runge–Kutta solver),
    from the guess ``y0`` (replicated at every node: e.g. the static equilibrium). ``scale`` (n,) sets the units of
    the tolerance ``tol`` on the largest step mismatch (:func:`~jgear.dynamics.state_scale`). At most
    ``iterations`` Newton steps (one is exact for a model affine in the state). Traceable: jit, vmap, forward and
    reverse mode."""
    if grid.n_pre:
        raise ValueError("periodic_steady_state: the grid must start at its first output (aligned_grid start=ts[0])")
    a, b, lo, hi = _flat_steps(grid)
    n_steps = a.shape[0]
    frozen = jax.lax.stop_gradient((model, scale))
    step = _step_map(frozen[0], solver, frozen[1])

    def linearise(w):
        def one(w_m, a, b, lo, hi):
            def value_twice(v):  # (Φ, S(w)) from one evaluation: jacfwd returns the aux alongside
                y = step(v, a, b, lo, hi)
                return y, y

            return jax.jacfwd(value_twice, has_aux=True)(w_m)

        return _blocked(one, w[:-1], a, b, lo, hi)

    def mismatch(w, s):
        return s - jnp.concatenate([w[1:-1], w[:1]])

    def close(w, d):
        return jnp.concatenate([w[:-1] + d, w[:1] + d[:1]])

    def body(carry):  # one Newton step, then the mismatch at the new orbit (step values only)
        w, _, _, it = carry
        phi, s = linearise(w)
        w = close(w, _cyclic_correction(phi, mismatch(w, s)))
        res = jnp.max(jnp.abs(mismatch(w, _blocked(step, w[:-1], a, b, lo, hi))))
        return w, phi, jnp.where(jnp.isfinite(res), res, jnp.inf), it + 1

    def more(carry):
        _, _, res, it = carry
        return (res > tol) & (it < iterations)

    w0 = jnp.broadcast_to(jax.lax.stop_gradient(y0) / frozen[1], (n_steps + 1, y0.size))
    phi0 = jnp.zeros((n_steps, y0.size, y0.size))
    w, phi, res, it = jax.lax.while_loop(more, body, (w0, phi0, jnp.asarray(jnp.inf), jnp.asarray(0)))

    # the derivative-carrying step from the orbit: the parameters enter through the step maps, Φ frozen (the last
    # linearisation: exact for an affine model, one iterate old for a piecewise-affine one)
    live = _step_map(model, solver, frozen[1])
    w = close(w, _cyclic_correction(phi, mismatch(w, _blocked(live, w[:-1], a, b, lo, hi))))
    ys = w * frozen[1]
    out = _output_nodes(grid)
    ys = ys[out[:-1]]
    ok = diffrax.RESULTS.successful._value
    result = jnp.where(~jnp.all(jnp.isfinite(ys)), diffrax.RESULTS.nonfinite._value,
                       jnp.where(res <= tol, ok, diffrax.RESULTS.max_steps_reached._value))
    return SteadyState(ys, res, result, it)


def _output_nodes(grid: StepGrid) -> Array:
    """Node index (0 … M) of each of the grid's ``n_out`` outputs."""
    n_chunks, width = grid.times.shape[0], grid.width
    nodes = (jnp.arange(n_chunks)[:, None] * width + grid.outputs).reshape(-1)
    return jnp.concatenate([jnp.zeros(1, nodes.dtype), nodes])[: grid.n_out]
