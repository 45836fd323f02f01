"""Periodic steady states of the gear models: stroboscopic Poincaré sections, shooting for periodic orbits with their
Floquet multipliers, and speed sweeps by continuation (the jumps and hysteresis of the backlash
nonlinearity).

Without faults and rotation-order gear errors the models are periodic in time with the mesh period T_m = 1/f_m (the
stiffness and the tooth-meshing errors repeat every tooth), so their steady states are T-periodic orbits with
T = k·T_m: k = 1 (period 1), k = 2 after a period doubling, and so on. The flow map Φ_T(y₀) = y(T; y(0) = y₀) is the
stroboscopic Poincaré map: a period-k orbit is a fixed point of Φ_{kT_m}, k points of the section of Φ_{T_m}.

Shooting solves Φ_T(y₀) − y₀ = 0 by Newton's method (optimistix) with the Jacobian by forward-mode automatic
differentiation through the diffrax solve. The state is scaled (displacements by the static deflection, velocities by
that times 2π/T) so that one tolerance fits all components. At the solution, the monodromy matrix M = ∂Φ_T/∂y₀ has the
Floquet multipliers μ_i as eigenvalues; the orbit is asymptotically stable when all |μ_i| < 1. For a linear
time-invariant system M = exp(A T) and μ_i = exp(λ_i T).

Limitation: the derivatives are those of the discretised solve (discretise-then-differentiate). Where the vector
field is discontinuous in the state (the mesh damping switches off at contact loss, |δ| = b), the derivative of the
flow also carries a saltation matrix at each crossing that the discretised solve does not see, so with contact loss
the monodromy matrix and the multipliers are approximate and Newton converges more slowly; the orbit itself is still a
fixed point to the stated tolerance (its residual is reported). Stiffness jumps at tooth engagement happen at fixed
times (nominal angle Ω₁t) and are exact.
"""

from __future__ import annotations

from typing import Literal

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import lineax as lx
import optimistix as optx
from jaxtyping import Array, ArrayLike, Bool, Complex, Float, Int

from ..errors import JGearError
from ._base import AbstractGearModel
from ._mesh_interface import prepare
from ._simulate import Response

_DIFFRAX_OK = diffrax.RESULTS.successful._value
_OPTX_OK = optx.RESULTS.successful._value


def _period(model: AbstractGearModel, multiple: int, period) -> Float[Array, ""]:
    if period is not None:
        return jnp.asarray(period, dtype=float)
    if int(multiple) != multiple or multiple < 1:
        raise JGearError(f"periodic.multiple: the period is a whole number k ≥ 1 of mesh periods, got {multiple!r}")
    return int(multiple) / model.mesh_frequency


def _defaults(solver, controller, rtol: float = 1e-10, atol: float = 1e-13):
    solver = diffrax.Dopri8() if solver is None else solver
    controller = diffrax.PIDController(rtol=rtol, atol=atol) if controller is None else controller
    return solver, controller


def _solve(model, y0, t1, saveat, solver, controller, adjoint, max_steps, throw, dt0=None, scale=None):
    """diffeqsolve of ``model`` from y0 at t = 0 to t1, in the scaled state w = y / scale when a scale is given."""
    model = prepare(model)  # the mean stiffness (mesh damping) once, not at every step
    if scale is None:
        term = diffrax.ODETerm(model)
    else:
        term = diffrax.ODETerm(lambda t, w, args: model(t, w * scale, args) / scale)
    return diffrax.diffeqsolve(
        term,
        solver,
        t0=0.0,
        t1=t1,
        dt0=t1 / 64.0 if dt0 is None else dt0,
        y0=y0,
        saveat=saveat,
        stepsize_controller=controller,
        adjoint=adjoint,
        max_steps=max_steps,
        throw=throw,
    )


def state_scale(model: AbstractGearModel, period: Float[ArrayLike, ""] | None = None) -> Float[Array, " n"]:
    """Scale of each state component used by the shooting solver: the largest static displacement d of
    ``initial_state()`` (m or rad; 1e-6 if it is 0) for the displacements and d·2π/T for the velocities (T the
    period, default T_m)."""
    y = model.initial_state()
    n = y.shape[0] // 2
    d = jnp.max(jnp.abs(y[:n]))
    d = jnp.where(d > 0, d, 1e-6)
    t = 1.0 / model.mesh_frequency if period is None else jnp.asarray(period, dtype=float)
    return jnp.concatenate([jnp.full(n, d), jnp.full(y.shape[0] - n, d * 2 * jnp.pi / t)])


def poincare_section(
    model: AbstractGearModel,
    n_periods: int,
    *,
    y0: Float[Array, " n"] | None = None,
    transient_periods: int = 0,
    multiple: int = 1,
    phase: float = 0.0,
    solver: diffrax.AbstractSolver | None = None,
    stepsize_controller: diffrax.AbstractStepSizeController | None = None,
    adjoint: diffrax.AbstractAdjoint | None = None,
    max_steps: int | None = None,
    throw: bool = True,
) -> Float[Array, "n_periods n"]:
    """Stroboscopic Poincaré section: the state at t_j = (transient_periods + j + phase)·k·T_m, j = 0 … n_periods − 1.

    Args:
        model: a T_m-periodic model (no faults nor rotation-order gear errors, else the section is of a non-periodic
            flow); integrated from ``y0`` (default its static equilibrium) at t = 0.
        multiple: k, the section period in mesh periods (k = 2 shows a period-2 orbit as one point).
        phase: where in the period the section is taken, a fraction in [0, 1).
        solver, stepsize_controller, adjoint: diffrax objects (defaults ``Dopri8``, ``PIDController(rtol=1e-10,
            atol=1e-13)``, ``RecursiveCheckpointAdjoint``).
        max_steps: step budget (default 4096 per section period + 4096).
    Returns:
        States, shape (n_periods, n_state): one point for a period-k orbit, k points for a period-k·m orbit, a closed
        curve for a quasi-periodic one, a fractal cloud for a chaotic one.
    """
    n_periods, transient_periods = int(n_periods), int(transient_periods)
    if n_periods < 1 or transient_periods < 0:
        raise JGearError(f"poincare_section.n_periods: need n_periods ≥ 1 and transient_periods ≥ 0, got "
                         f"{n_periods}, {transient_periods}")
    period = _period(model, multiple, None)
    solver, controller = _defaults(solver, stepsize_controller)
    adjoint = diffrax.RecursiveCheckpointAdjoint() if adjoint is None else adjoint
    y0 = model.initial_state() if y0 is None else jnp.asarray(y0, dtype=float)
    total = transient_periods + n_periods
    ts = (transient_periods + jnp.arange(n_periods) + phase) * period
    max_steps = 4096 * total + 4096 if max_steps is None else max_steps
    t1 = (total - 1 + phase + 1e-6) * period  # just past the last section (rounding)
    sol = _solve(model, y0, t1, diffrax.SaveAt(ts=ts), solver, controller, adjoint, max_steps, throw, dt0=period / 64)
    return sol.ys


class PeriodicOrbit(eqx.Module):
    """A periodic steady state found by shooting.

    Fields:
        initial_state: y*(0), shape (n,), at t = 0 (mesh phase θ₁ = 0), with y*(T) = y*(0).
        period: T (s).
        monodromy: M = ∂Φ_T/∂y₀ at y*, shape (n, n), in the model's (unscaled) state.
        multipliers: Floquet multipliers μ (eigenvalues of M), shape (n,), complex, sorted by |μ| descending.
        spectral_radius: max |μ| over the multipliers that are not structurally neutral (see ``neutral``).
        stable: spectral_radius < 1 and the solve succeeded.
        residual: max |Φ_T(y*) − y*| / scale (dimensionless, scale of :func:`state_scale`).
        result: optimistix result code (0 successful); ode_result: diffrax result code of the last flow evaluation.
        newton_steps: Newton iterations taken.

    ``initial_state`` (and what is computed from it) is differentiable with respect to the model's leaves, by the
    implicit function theorem; ``monodromy``, ``multipliers`` and ``stable`` are not (gradients stopped).
    """

    initial_state: Float[Array, " n"]
    period: Float[Array, ""]
    monodromy: Float[Array, "n n"]
    multipliers: Complex[Array, " n"]
    spectral_radius: Float[Array, ""]
    stable: Bool[Array, ""]
    residual: Float[Array, ""]
    result: Int[Array, ""]
    ode_result: Int[Array, ""]
    newton_steps: Int[Array, ""]

    @property
    def ok(self) -> Bool[Array, ""]:
        return (self.result == _OPTX_OK) & (self.ode_result == _DIFFRAX_OK) & jnp.all(jnp.isfinite(self.initial_state))


@eqx.filter_jit
def _shoot(model, period, y_guess, multiple, settle_periods, scale, rtol, atol, max_newton, solver,
           stepsize_controller, adjoint, linear_solver, max_steps, neutral) -> PeriodicOrbit:
    T = _period(model, multiple, period)
    solver, controller = _defaults(solver, stepsize_controller)
    adjoint = diffrax.ForwardMode() if adjoint is None else adjoint
    max_steps = 4096 * (int(multiple) if period is None else 1) if max_steps is None else max_steps
    scale = state_scale(model, T) if scale is None else jnp.asarray(scale, dtype=float)
    if y_guess is None:
        y_guess = model.initial_state()
        if settle_periods:
            sol = _solve(model, y_guess, settle_periods * T, diffrax.SaveAt(t1=True), solver, controller,
                         diffrax.RecursiveCheckpointAdjoint(), max_steps * settle_periods, False)
            y_guess = sol.ys[-1]
    w_guess = jnp.asarray(y_guess, dtype=float) / scale

    def flow(w, model):
        sol = _solve(model, w, T, diffrax.SaveAt(t1=True), solver, controller, adjoint, max_steps, False, scale=scale)
        return sol.ys[-1], sol.result._value

    def residual(w, model):
        end, code = flow(w, model)
        return end - w, code

    newton = optx.Newton(rtol, atol, linear_solver=lx.AutoLinearSolver(well_posed=None) if linear_solver is None
                         else linear_solver)
    sol = optx.root_find(residual, newton, w_guess, model, has_aux=True, max_steps=max_newton, throw=False)
    w = sol.value
    # Residual and Floquet analysis at the converged orbit, in one forward-mode pass (no derivative of these is
    # propagated: the orbit's own derivatives come from root_find's implicit adjoint).
    frozen = jax.tree.map(lambda x: jax.lax.stop_gradient(x) if eqx.is_array(x) else x, model)
    w0 = jax.lax.stop_gradient(w)

    def flow_aux(v):
        end, code = flow(v, frozen)
        return end, (end, code)

    mw, (end, ode_code) = jax.jacfwd(flow_aux, has_aux=True)(w0)
    mw, end = jax.lax.stop_gradient(mw), jax.lax.stop_gradient(end)
    res = jnp.max(jnp.abs(end - w0))
    monodromy = mw * scale[:, None] / scale[None, :]
    mu = jnp.linalg.eigvals(monodromy)
    mu = mu[jnp.argsort(-jnp.abs(mu))]
    if neutral:
        keep = jnp.argsort(jnp.abs(mu - 1.0))[int(neutral):]
        radius = jnp.max(jnp.abs(mu[keep]))
    else:
        radius = jnp.max(jnp.abs(mu))
    code = jnp.asarray(sol.result._value)
    orbit = PeriodicOrbit(
        initial_state=w * scale,
        period=T,
        monodromy=monodromy,
        multipliers=mu,
        spectral_radius=radius,
        stable=(radius < 1.0) & (code == _OPTX_OK) & (ode_code == _DIFFRAX_OK),
        residual=res,
        result=code,
        ode_result=jnp.asarray(ode_code),
        newton_steps=jnp.asarray(sol.stats["num_steps"]),
    )
    return orbit


def periodic_orbit(
    model: AbstractGearModel,
    period: Float[ArrayLike, ""] | None = None,
    y_guess: Float[Array, " n"] | None = None,
    *,
    multiple: int = 1,
    settle_periods: int = 0,
    scale: Float[Array, " n"] | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    max_newton: int = 32,
    solver: diffrax.AbstractSolver | None = None,
    stepsize_controller: diffrax.AbstractStepSizeController | None = None,
    adjoint: diffrax.AbstractAdjoint | None = None,
    linear_solver: lx.AbstractLinearSolver | None = None,
    max_steps: int | None = None,
    neutral: int = 0,
    throw: bool = True,
) -> PeriodicOrbit:
    """Periodic orbit y*(t + T) = y*(t) by single shooting: Newton on Φ_T(y₀) − y₀ = 0.

    Args:
        model: a T-periodic model.
        period: T (s); default ``multiple``·T_m (``multiple`` k static: 2 finds period-2 orbits).
        y_guess: Newton's start (default the static equilibrium, first integrated for ``settle_periods``·T).
        scale: the state scale (default :func:`state_scale`); ``rtol``/``atol`` are Newton's tolerances on the scaled
            state (step and residual).
        solver, stepsize_controller: diffrax objects (defaults ``Dopri8``, ``PIDController(rtol=1e-10, atol=1e-13)``
            on the scaled state; Newton cannot converge below the solver's error).
        adjoint: must support forward mode (``jax.jacfwd`` builds Newton's Jacobian and M): ``ForwardMode``
            (default; forward-mode derivatives of orbit quantities, ``jax.jvp``/``jax.jacfwd``, by the implicit function
            theorem) or ``DirectAdjoint`` (about 2–3× slower; also reverse mode, ``jax.grad``).
        linear_solver: Newton's linear solver (default ``AutoLinearSolver(well_posed=None)``); with rigid-body modes
            M − I is singular: pass ``lineax.SVD()``.
        max_steps: step budget per flow evaluation (default 4096·k).
        neutral: number of multipliers that are 1 by structure (2 per rigid-body rotation, e.g. 2 for
            :class:`BendingTorsionPair`); the ``neutral`` ones closest to 1 are left out of ``stable``.
        throw: raise :class:`~jgear.errors.JGearError` when Newton or the ODE solve fails (outside ``jit``; under a
            transformation an ``equinox`` runtime error); with ``throw=False`` check ``orbit.ok``.
    """
    if int(multiple) != multiple or multiple < 1:
        raise JGearError(f"periodic.multiple: the period is a whole number k ≥ 1 of mesh periods, got {multiple!r}")
    period = None if period is None else jnp.asarray(period, dtype=float)  # traced, not a static jit argument
    orbit = _shoot(model, period, y_guess, int(multiple), int(settle_periods), scale, rtol, atol, int(max_newton),
                   solver, stepsize_controller, adjoint, linear_solver, max_steps, int(neutral))
    if throw:
        orbit = _check(orbit)
    return orbit


def _check(orbit: PeriodicOrbit) -> PeriodicOrbit:
    bad = ~orbit.ok
    msg = "periodic_orbit: shooting did not converge (Newton or the ODE solve failed; try y_guess, settle_periods, " \
          "a larger max_newton, or looser rtol/atol above the solver tolerance)"
    if isinstance(bad, jax.core.Tracer):
        return eqx.error_if(orbit, bad, msg)
    if bool(bad):
        newton, ode = int(orbit.result), int(orbit.ode_result)
        why = [f"Newton: {optx.RESULTS._index_to_message[newton]}" if newton != _OPTX_OK else "",
               f"ODE solve: {diffrax.RESULTS._index_to_message[ode]}" if ode != _DIFFRAX_OK else ""]
        why = "; ".join(w for w in why if w) or "non-finite state"
        raise JGearError(f"{msg}. {why} (residual {float(orbit.residual):.3g} after {int(orbit.newton_steps)} Newton "
                         "steps)")
    return orbit


def orbit_response(
    model: AbstractGearModel,
    orbit: PeriodicOrbit,
    n_samples: int = 256,
    *,
    solver: diffrax.AbstractSolver | None = None,
    stepsize_controller: diffrax.AbstractStepSizeController | None = None,
    adjoint: diffrax.AbstractAdjoint | None = None,
    max_steps: int = 4096,
) -> Response:
    """The model's channels over one period of ``orbit``: ``n_samples`` even samples t = jT/n, j = 0 … n − 1 (traceable
    in the model and the orbit; ``adjoint`` default ``RecursiveCheckpointAdjoint``)."""
    solver, controller = _defaults(solver, stepsize_controller)
    adjoint = diffrax.RecursiveCheckpointAdjoint() if adjoint is None else adjoint
    T = orbit.period
    ts = jnp.arange(n_samples) * (T / n_samples)
    sol = _solve(model, orbit.initial_state, T, diffrax.SaveAt(ts=ts), solver, controller, adjoint, max_steps, True)
    return Response(ts, model.channels(ts, sol.ys), sol.result._value, sol.stats["num_accepted_steps"])


class SpeedSweep(eqx.Module):
    """Steady response per speed of :func:`speed_sweep`; every array has shape (n_speeds,) (``direction="both"``:
    (2, n_speeds), index 0 the up-sweep and 1 the down-sweep), in the order of the ``speeds`` given.

    Fields:
        speed: Ω₁ (rad/s). mesh_frequency: f_m (Hz).
        dte_mean, dte_rms: mean (m) and RMS of the fluctuating part, √mean((DTE − mean DTE)²) (m), over the record.
        dynamic_factor: max F_dyn / F_m over the record, F_dyn the ``dynamic_mesh_force`` channel and F_m the model's
            ``load`` (N), which over whole periods of a periodic steady state is the mean of F_dyn.
        contact_loss: fraction of the samples with F_dyn ≤ 0 (drive flanks apart: free flight or back-flank
            contact); back_contact: fraction with F_dyn < 0 (back-flank impact, double-sided).
        final_state: the state the next speed starts from, shape (..., n).
        result: diffrax result code per speed (0 successful).
    """

    speed: Float[Array, "*d s"]
    mesh_frequency: Float[Array, "*d s"]
    dte_mean: Float[Array, "*d s"]
    dte_rms: Float[Array, "*d s"]
    dynamic_factor: Float[Array, "*d s"]
    contact_loss: Float[Array, "*d s"]
    back_contact: Float[Array, "*d s"]
    final_state: Float[Array, "*d s n"]
    result: Int[Array, "*d s"]

    @property
    def ok(self) -> Bool[Array, ""]:
        return jnp.all(self.result == _DIFFRAX_OK)


def _sweep_once(model, speeds, order, y0, periods, settle, samples, solver, controller, max_steps, throw):
    def step(y, speed):
        m = eqx.tree_at(lambda m: m.speed, model, speed)
        T = 1.0 / m.mesh_frequency
        t_record = settle * T
        ts = t_record + jnp.arange(periods * samples) * (T / samples)
        sol = _solve(m, y, (settle + periods) * T, diffrax.SaveAt(ts=ts, t1=True), solver, controller,
                     diffrax.RecursiveCheckpointAdjoint(), max_steps, throw, dt0=T / samples)
        ys, y_end = sol.ys[:-1], sol.ys[-1]
        ch = m.channels(ts, ys)
        dte, force = ch["dte"], ch["dynamic_mesh_force"]
        mean = jnp.mean(dte)
        out = (
            m.mesh_frequency,
            mean,
            jnp.sqrt(jnp.mean((dte - mean) ** 2)),
            jnp.max(force) / m.load,
            jnp.mean(force <= 0.0),
            jnp.mean(force < 0.0),
            y_end,
            sol.result._value,
        )
        return y_end, out

    y_last, outs = jax.lax.scan(step, y0, speeds[order])
    inverse = jnp.argsort(order)
    fm, mean, rms, factor, loss, back, y_end, code = (o[inverse] for o in outs)
    return y_last, SpeedSweep(speeds, fm, mean, rms, factor, loss, back, y_end, code)


def speed_sweep(
    model: AbstractGearModel,
    speeds: Float[ArrayLike, " s"],
    direction: Literal["up", "down", "both"] = "up",
    *,
    periods_per_speed: int = 8,
    settle_periods: int = 32,
    samples_per_period: int = 64,
    y0: Float[Array, " n"] | None = None,
    solver: diffrax.AbstractSolver | None = None,
    stepsize_controller: diffrax.AbstractStepSizeController | None = None,
    max_steps: int | None = None,
    throw: bool = False,
) -> SpeedSweep:
    """Steady response over pinion speeds by continuation (``jax.lax.scan`` over the speeds; jit- and vmap-able).

    The speeds are visited in increasing (``"up"``) or decreasing (``"down"``) order; ``"both"`` runs the up-sweep and
    then the down-sweep from its last state. Each speed starts from the final state of the previous one (the first
    from ``y0``, default the static equilibrium at that speed), is integrated for ``settle_periods`` mesh periods,
    then recorded for ``periods_per_speed`` periods at ``samples_per_period`` samples per period. With a nonlinearity
    (backlash) this follows a branch of coexisting steady states until it ends: up- and down-sweeps then differ over a
    band and jump at its edges. Each segment spans whole mesh periods, so the mesh phase is continuous from one speed
    to the next (the model must be T_m-periodic).

    Args:
        model: a model with leaves ``speed`` (rad/s) and ``load`` (N) and channels ``dte`` and
            ``dynamic_mesh_force``.
        speeds: Ω₁ (rad/s), shape (s,).
        solver, stepsize_controller: diffrax objects (defaults ``Dopri8``, ``PIDController(rtol=1e-8, atol=1e-14)``).
        max_steps: step budget per speed (default 512 per period).
        throw: raise on a failed solve (default False: see ``result`` and ``ok``).
    Returns:
        :class:`SpeedSweep` in the order of ``speeds``.
    """
    if direction not in ("up", "down", "both"):
        raise JGearError(f"speed_sweep.direction: 'up', 'down' or 'both', got {direction!r}")
    periods, settle, samples = int(periods_per_speed), int(settle_periods), int(samples_per_period)
    if periods < 1 or settle < 0 or samples < 2:
        raise JGearError("speed_sweep.periods_per_speed: need periods_per_speed ≥ 1, settle_periods ≥ 0 and "
                         "samples_per_period ≥ 2")
    speeds = jnp.asarray(speeds, dtype=float)
    solver, controller = _defaults(solver, stepsize_controller, 1e-8, 1e-14)
    max_steps = 512 * (settle + periods) if max_steps is None else max_steps
    up = jnp.argsort(speeds)
    down = up[::-1]
    first = down[0] if direction == "down" else up[0]
    if y0 is None:
        y0 = eqx.tree_at(lambda m: m.speed, model, speeds[first]).initial_state()
    args = (periods, settle, samples, solver, controller, max_steps, throw)
    if direction == "down":
        return _sweep_once(model, speeds, down, y0, *args)[1]
    y_top, res_up = _sweep_once(model, speeds, up, y0, *args)
    if direction == "up":
        return res_up
    _, res_down = _sweep_once(model, speeds, down, y_top, *args)
    return jax.tree.map(lambda a, b: jnp.stack([a, b]), res_up, res_down)


def phase_portrait(
    response: Response,
    path=None,
    *,
    displacement: str = "dte",
    velocity: str = "dte_velocity",
    section: Float[ArrayLike, "p n"] | None = None,
    model: AbstractGearModel | None = None,
    section_phase: float = 0.0,
    ax=None,
    title: str = "",
):
    """Phase portrait: the channel ``displacement`` (µm) against ``velocity`` (m/s) of ``response``, drawn on ``ax`` or
    saved to ``path`` (matplotlib imported only here); returns the axes.

    ``section`` adds Poincaré points: with ``model``, states from :func:`poincare_section` (taken at the fraction
    ``section_phase`` of the period), converted to the two channels by ``model.channels`` (with gear errors the
    channels are not the state: DTE = x + e); without ``model``, points (p, 2) already in the channels' SI units.
    """
    import numpy as np

    from ..plotting import pyplot

    x = np.asarray(response.channels[displacement])
    v = np.asarray(response.channels[velocity])
    fig = None
    if ax is None:
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(x * 1e6, v, lw=0.8)
    if section is not None:
        pts = jnp.asarray(section, dtype=float)
        if model is not None:
            t = jnp.full(pts.shape[0], section_phase / model.mesh_frequency)  # T_m-periodic: any whole period
            ch = model.channels(t, pts)
            pts = jnp.stack([ch[displacement], ch[velocity]], axis=-1)
        s = np.asarray(pts)
        ax.plot(s[:, 0] * 1e6, s[:, 1], "o", color="C3", ms=4, label="Poincaré section")
        ax.legend(loc="best", fontsize=8)
    ax.set(xlabel=f"{displacement} (µm)", ylabel=f"{velocity} (m/s)", title=title)
    if fig is not None and path is not None:
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        pyplot().close(fig)
    return ax
