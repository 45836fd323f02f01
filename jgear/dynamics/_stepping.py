"""How :func:`~jgear.dynamics.simulate` steps through a record: a stepping object, in the style of diffrax's solvers
and controllers.

* :class:`AdaptiveStepping`: ``diffrax.diffeqsolve`` under a step-size controller (default: Dopri8 with a PID
  controller, rtol 1e-8), told the stiffness jumps if given them; the reference.
* :class:`GridStepping`: fixed Runge–Kutta steps on the jump-aligned grid (:mod:`jgear.dynamics._fixed_grid`): no
  error control, the same steps for every case of a vmapped batch; the fast path.

A stepping is used in two stages: :meth:`AbstractStepping.for_record` checks it against the record (concrete
numbers, outside any trace: errors are raised at once) and fills in every default that depends on it (the step
budget, the first step, the grid); :meth:`AbstractStepping.solve` then integrates (traceable: jit, vmap, grad).
"""

from __future__ import annotations

import abc

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..errors import JGearError
from ._fixed_grid import StepGrid, aligned_grid, solve_on_grid, throw_if_failed


class AbstractStepping(eqx.Module):
    """How a record is stepped through. Subclasses implement :meth:`for_record` and :meth:`solve`."""

    @abc.abstractmethod
    def for_record(self, model, transient: float, n: int, sample_rate: float) -> AbstractStepping:
        """This stepping checked against a record of ``n`` samples at ``sample_rate`` starting at ``transient`` s
        of the (prepared) ``model``, with every default filled in. Raises :class:`~jgear.errors.JGearError` where
        the two do not fit. Called once per :func:`simulate`, before :meth:`solve`."""

    @abc.abstractmethod
    def solve(self, model, y0: Float[Array, " n"], ts: Float[Array, " T"], t1, throw: bool) -> tuple:
        """Integrate the (prepared) ``model`` from ``y0`` at t = 0 to ``t1`` (one sample past ``ts[-1]``): (the
        states (T, n) at the sample times ``ts``, diffrax's result code, the number of steps). With ``throw`` a
        failure raises; without, it is only reported in the result code."""


class AdaptiveStepping(AbstractStepping):
    """``diffrax.diffeqsolve`` under a step-size controller, saving at the sample times.

    Args:
        solver, controller, adjoint: any diffrax objects (defaults: ``Dopri8``,
            ``PIDController(rtol=1e-8, atol=1e-12)``, ``RecursiveCheckpointAdjoint``). A ``StepTo`` controller
            takes its own steps (``dt0`` unused).
        dt0: the first step (default a quarter of the sample interval).
        max_steps: step budget (default 64 steps per sample + 4096).
        jump_ts: times (s) where the vector field jumps (tooth engagement: ``model.jump_times(t1)``), given to an
            adaptive controller through ``diffrax.ClipStepSizeController`` so that no step straddles them. The
            model sees a jump at Ω t to within rounding, so a step can still straddle one by an ulp; at very tight
            tolerances (rtol ~1e-12) such a sliver step would have to shrink below the resolution of t and the solve
            stalls: give the controller a ``dtmin`` (e.g. 1e-13 s) so that it is accepted. May be traced.
    """

    solver: diffrax.AbstractSolver | None = None
    controller: diffrax.AbstractStepSizeController | None = None
    adjoint: diffrax.AbstractAdjoint | None = None
    dt0: float | None = None
    max_steps: int | None = eqx.field(default=None, static=True)
    jump_ts: Float[Array, " J"] | None = None

    def __check_init__(self):
        if self.jump_ts is not None and self.controller is not None and not isinstance(
                self.controller, diffrax.AbstractAdaptiveStepSizeController):
            raise JGearError("AdaptiveStepping.jump_ts: needs an adaptive step-size controller "
                             "(a StepTo grid should hold them)")

    def for_record(self, model, transient, n, sample_rate) -> AdaptiveStepping:
        controller = diffrax.PIDController(rtol=1e-8, atol=1e-12) if self.controller is None else self.controller
        if self.jump_ts is not None:
            controller = diffrax.ClipStepSizeController(controller, jump_ts=jnp.asarray(self.jump_ts, dtype=float))
        if isinstance(controller, diffrax.StepTo):
            dt0 = None
        else:
            dt0 = 0.25 / sample_rate if self.dt0 is None else self.dt0
        return AdaptiveStepping(
            solver=diffrax.Dopri8() if self.solver is None else self.solver,
            controller=controller,
            adjoint=diffrax.RecursiveCheckpointAdjoint() if self.adjoint is None else self.adjoint,
            dt0=dt0,
            max_steps=64 * n + 4096 if self.max_steps is None else self.max_steps,
        )

    def solve(self, model, y0, ts, t1, throw):
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(model),
            self.solver,
            t0=0.0,
            # one sample past the last saved time (diffrax rejects ts[-1] = t1 at some lengths)
            t1=t1,
            dt0=self.dt0,
            y0=y0,
            saveat=diffrax.SaveAt(ts=ts),
            stepsize_controller=self.controller,
            adjoint=self.adjoint,
            max_steps=self.max_steps,
            throw=throw,
        )
        return sol.ys, sol.result._value, sol.stats["num_accepted_steps"]


class GridStepping(AbstractStepping):
    """Fixed steps of a diffrax ``solver`` (default ``Dopri8``) on a grid that holds the samples and the stiffness
    jumps (:mod:`jgear.dynamics._fixed_grid`): no error control, the same steps for every case of a vmapped batch.
    Give one of:

    Args:
        steps_per_sample: this many equal steps per sample interval, plus the jumps ``jump_ts`` (default
            ``model.jump_times(t1)``, which needs a concrete operating point: under jit or vmap over speeds compute
            them outside and pass them). The grid is built in NumPy, so ``jump_ts`` must be concrete.
        grid: a precomputed :class:`~jgear.dynamics.StepGrid` (``aligned_grid``) for the record's samples; its
            leaves may be traced, so a vmapped batch of cases at different speeds passes one grid per case.

    Reverse mode works with the default solver; forward mode (``jax.jvp``) needs ``Dopri8(scan_kind="bounded")``.
    """

    steps_per_sample: int | None = eqx.field(default=None, static=True)
    grid: StepGrid | None = None
    solver: diffrax.AbstractSolver | None = None
    jump_ts: Float[Array, " J"] | None = None

    def __check_init__(self):
        if (self.steps_per_sample is None) == (self.grid is None):
            raise JGearError("GridStepping.grid: give either steps_per_sample or a precomputed grid "
                             f"({'not both' if self.grid is not None else 'neither was given'})")
        if self.grid is not None and self.jump_ts is not None:
            raise JGearError("GridStepping.jump_ts: a precomputed grid holds its jumps already; give jump_ts to "
                             "aligned_grid or use steps_per_sample")

    def for_record(self, model, transient, n, sample_rate) -> GridStepping:
        solver = diffrax.Dopri8() if self.solver is None else self.solver
        grid = self.grid
        if grid is None:
            jump_ts = self.jump_ts
            if jump_ts is None:
                if isinstance(model.speed, jax.core.Tracer):
                    raise JGearError("GridStepping.jump_ts: the operating point is traced (jit/vmap); compute "
                                     "model.jump_times(t1) outside and pass it")
                jump_ts = model.jump_times(transient + n / sample_rate)
            grid = aligned_grid(transient + np.arange(n) / sample_rate, sample_rate, int(self.steps_per_sample),
                                np.asarray(jump_ts))
        if grid.n_out - grid.n_pre != n:
            raise JGearError(f"GridStepping.grid: made for {grid.n_out - grid.n_pre} samples, the record has {n}")
        return GridStepping(grid=grid, solver=solver)

    def solve(self, model, y0, ts, t1, throw):
        ys, result = solve_on_grid(model, y0, self.grid, self.solver)
        ys = throw_if_failed(ys[self.grid.n_pre:], result, throw)
        return ys, result, self.grid.steps
