"""Solving a dynamic model with diffrax: samples at the acquisition rate, transient removal, named channels.

Failures are reported, never returned as NaN: with ``throw=True`` (default) diffrax raises with its result code;
with ``throw=False`` (vmapped sweeps) the :class:`Response` carries ``result`` per case and :func:`failed_cases`
lists them.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..errors import JGearError
from ._base import AbstractGearModel
from ._fixed_grid import StepGrid, aligned_grid, solve_on_grid, throw_if_failed
from ._mesh_interface import prepare


class Response(eqx.Module):
    """A simulated record: time (s, starting at 0 after the removed transient), channels (SI), the solver result
    code and the number of accepted steps."""

    time: Float[Array, " T"]
    channels: dict
    result: Array
    steps: Array

    @property
    def ok(self) -> Array:
        return self.result == diffrax.RESULTS.successful._value


def simulate(
    model: AbstractGearModel,
    duration: float,
    sample_rate: float = 51200.0,
    transient: float = 0.0,
    solver: diffrax.AbstractSolver | None = None,
    stepsize_controller: diffrax.AbstractStepSizeController | None = None,
    adjoint: diffrax.AbstractAdjoint | None = None,
    y0: Float[Array, " n"] | None = None,
    max_steps: int | None = None,
    dt0: float | None = None,
    throw: bool = True,
    jump_ts: Float[Array, " J"] | None = None,
    channels: tuple[str, ...] | None = None,
    harmonics: int = 1,
    steps_per_sample: int | None = None,
    grid: StepGrid | None = None,
) -> Response:
    """Integrate ``model`` from its static equilibrium for ``transient`` + ``duration`` seconds and sample the last
    ``duration`` at ``sample_rate``.

    Args:
        solver, stepsize_controller, adjoint: any diffrax objects (defaults: ``Dopri8``,
            ``PIDController(rtol=1e-8, atol=1e-12)``, ``RecursiveCheckpointAdjoint``).
        max_steps: step budget (default 64 steps per sample + 4096).
        jump_ts: times (s) where the vector field jumps (tooth engagement: ``model.jump_times(t1)``), given to an
            adaptive controller through ``diffrax.ClipStepSizeController`` so that no step straddles them. The
            model sees a jump at Ω t to within rounding, so a step can still straddle one by an ulp; at very tight
            tolerances (rtol ~1e-12) such a sliver step would have to shrink below the resolution of t and the solve
            stalls: give the controller a ``dtmin`` (e.g. 1e-13 s) so that it is accepted.
        channels: the channels to return (default all); an unknown name is an error that lists the known ones.
        steps_per_sample: instead of an adaptive solve, a fixed-step solve with this many steps per sample interval
            on a grid that also holds ``jump_ts`` (default ``model.jump_times``): no error control, same steps for
            every case of a vmapped batch (:mod:`jgear.dynamics._fixed_grid`). Needs concrete jump times. Reverse
            mode works with the default solver; forward mode (``jax.jvp``) needs ``Dopri8(scan_kind="bounded")``.
        grid: a precomputed :class:`~jgear.dynamics.StepGrid` (``aligned_grid``) instead of ``steps_per_sample``;
            its leaves may be traced, so a vmapped batch of cases at different speeds passes one grid per case.
        harmonics: the highest mesh harmonic the record must resolve: the sample rate must exceed twice its
            frequency (checked at once for a concrete model, when it runs under jit).
    """
    model, ts, ys, result, steps = solve_states(
        model, duration, sample_rate, transient, solver=solver, stepsize_controller=stepsize_controller,
        adjoint=adjoint, y0=y0, max_steps=max_steps, dt0=dt0, throw=throw, jump_ts=jump_ts, channels=channels,
        harmonics=harmonics, steps_per_sample=steps_per_sample, grid=grid)
    return _response(model, ts, ys, transient, channels, result, steps)


def solve_states(
    model: AbstractGearModel,
    duration: float,
    sample_rate: float = 51200.0,
    transient: float = 0.0,
    solver: diffrax.AbstractSolver | None = None,
    stepsize_controller: diffrax.AbstractStepSizeController | None = None,
    adjoint: diffrax.AbstractAdjoint | None = None,
    y0: Float[Array, " n"] | None = None,
    max_steps: int | None = None,
    dt0: float | None = None,
    throw: bool = True,
    jump_ts: Float[Array, " J"] | None = None,
    channels: tuple[str, ...] | None = None,
    harmonics: int = 1,
    steps_per_sample: int | None = None,
    grid: StepGrid | None = None,
) -> tuple:
    """:func:`simulate` up to the states: (the model as solved, with its meshes' mean stiffness cached; the times ts
    of the samples; the states ys (T, n) at ts; the solver's result code; its number of steps). A caller that
    derives the channels itself (:meth:`jgear.signals.AcquisitionPlan.chain`) compiles the solve and the channels
    as two programs. Arguments as :func:`simulate`'s."""
    n = int(round(duration * sample_rate))
    if not sample_rate > 0:
        raise JGearError(f"simulate.sample_rate: must be > 0, got {sample_rate!r}")
    if n < 2:
        raise JGearError(f"simulate.duration: must cover at least 2 samples at {sample_rate:g} Hz, got {duration!r} s")
    fm = model.mesh_frequency
    short = f"simulate.duration: must be at least one mesh period, got {duration!r} s"
    slow = f"simulate.sample_rate: must exceed twice mesh harmonic {harmonics}, got {sample_rate:g} Hz"
    if not isinstance(fm, jax.core.Tracer):
        fm = float(fm)
        if duration < 1.0 / fm:
            raise JGearError(short.replace("period,", f"period ({1.0 / fm:.4g} s),"))
        if sample_rate <= 2.0 * harmonics * fm:
            raise JGearError(slow.replace(", got", f" ({2.0 * harmonics * fm:.6g} Hz), got"))
    ts = transient + jnp.arange(n) / sample_rate
    if isinstance(fm, jax.core.Tracer):  # traced operating point (jit/vmap): checked when it runs
        ts = eqx.error_if(ts, duration * fm < 1.0, short)
        ts = eqx.error_if(ts, sample_rate <= 2.0 * harmonics * fm, slow)
    solver = diffrax.Dopri8() if solver is None else solver
    model = prepare(model)
    y0 = model.initial_state() if y0 is None else y0
    if channels is not None:  # names checked before the solve (shapes only, nothing computed)
        known = jax.eval_shape(model.channels, ts[:1], y0[None])
        unknown = [c for c in channels if c not in known]
        if unknown:
            raise JGearError(f"simulate.channels: unknown channel {unknown[0]!r}; known: {', '.join(sorted(known))}")
    if steps_per_sample is not None and grid is not None:
        raise JGearError("simulate.grid: give either steps_per_sample or a precomputed grid, not both")
    if steps_per_sample is not None:
        if stepsize_controller is not None:
            raise JGearError("simulate.steps_per_sample: a fixed-grid solve takes no step-size controller")
        if jump_ts is None:
            if isinstance(model.speed, jax.core.Tracer):
                raise JGearError("simulate.jump_ts: the operating point is traced (jit/vmap); compute "
                                 "model.jump_times(t1) outside and pass it")
            jump_ts = model.jump_times(transient + n / sample_rate)
        grid = aligned_grid(transient + np.arange(n) / sample_rate, sample_rate, int(steps_per_sample),
                            np.asarray(jump_ts))
    if grid is not None:
        if stepsize_controller is not None:
            raise JGearError("simulate.grid: a fixed-grid solve takes no step-size controller")
        if grid.n_out - grid.n_pre != n:
            raise JGearError(f"simulate.grid: made for {grid.n_out - grid.n_pre} samples, the record has {n}")
        ys, result = solve_on_grid(model, y0, grid, solver)
        ys = throw_if_failed(ys[grid.n_pre:], result, throw)
        return model, ts, ys, result, grid.steps
    controller = diffrax.PIDController(rtol=1e-8, atol=1e-12) if stepsize_controller is None else stepsize_controller
    if jump_ts is not None:
        if not isinstance(controller, diffrax.AbstractAdaptiveStepSizeController):
            raise JGearError("simulate.jump_ts: needs an adaptive step-size controller "
                             "(a StepTo grid should hold them)")
        controller = diffrax.ClipStepSizeController(controller, jump_ts=jnp.asarray(jump_ts, dtype=float))
    if isinstance(controller, diffrax.StepTo):
        dt0 = None
    elif dt0 is None:
        dt0 = 0.25 / sample_rate
    adjoint = diffrax.RecursiveCheckpointAdjoint() if adjoint is None else adjoint
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(model),
        solver,
        t0=0.0,
        # one sample past the last saved time (diffrax rejects ts[-1] = t1 at some lengths)
        t1=transient + n / sample_rate,
        dt0=dt0,
        y0=y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=controller,
        adjoint=adjoint,
        max_steps=64 * n + 4096 if max_steps is None else max_steps,
        throw=throw,
    )
    return model, ts, sol.ys, sol.result._value, sol.stats["num_accepted_steps"]


def _response(model, ts, ys, transient, channels, result, steps) -> Response:
    out = model.channels(ts, ys)
    if channels is not None:
        out = {c: out[c] for c in channels}
    return Response(ts - transient, out, result, steps)


def failed_cases(response: Response) -> list[int]:
    """Indices of the failed cases of a vmapped sweep run with ``throw=False``."""
    import numpy as np

    ok = np.asarray(jax.device_get(response.result)) == diffrax.RESULTS.successful._value
    return [int(i) for i in np.flatnonzero(~np.atleast_1d(ok))]
