"""Periodic steady states (the torsional pair with backlash): shooting and Floquet multipliers against closed forms and
long transients, Poincaré sections, and the jump / hysteresis of the backlash nonlinearity in speed sweeps."""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.dynamics import AdaptiveStepping, ConstantStiffness, MeshInterface, TorsionalPair, mesh_harmonic, simulate
from jgear.dynamics._periodic import orbit_response, periodic_orbit, poincare_section, speed_sweep, state_scale
from jgear.errors import JGearError
from jgear.stiffness import AbstractMeshStiffness, MeshStiffness, tabulate

J = (4.86e-5, 3.51e-3)  # pinion and gear rotational inertias (kg m²)
K = 4e8  # N/m, constant-stiffness reference
LOAD = 925.0
TE_AMPLITUDE, TE_PHASE = 2e-6, 0.7  # m, rad: e(θ) = a cos(23θ + β)


def _linear_te_model(base_radius, speed, damping_ratio=0.05):
    """Constant stiffness K, no backlash, harmonic TE of the pinion at the mesh frequency."""
    mesh = MeshInterface(ConstantStiffness(K), 84 / 23, 0.0, (mesh_harmonic("pinion", 23, TE_AMPLITUDE, TE_PHASE),))
    return TorsionalPair(mesh, J, base_radius, LOAD, speed, damping_ratio, 23)


@eqx.filter_jit
def _batched_orbits(base_radius, speeds):
    """Shooting for the linear TE model at several speeds at once (vmap; failures reported per case)."""
    return jax.vmap(lambda s: periodic_orbit(_linear_te_model(base_radius, s), throw=False))(speeds)


def _speeds(base_radius, ratios):
    """Pinion speeds (rad/s) for mesh frequencies ``ratios``·f_n of the constant-stiffness pair."""
    fn = math.sqrt(K / float(_linear_te_model(base_radius, 1.0).equivalent_mass)) / (2 * math.pi)
    return jnp.asarray(ratios) * 2 * math.pi * fn / 23


SPEED_LOW = 1500 * 2 * math.pi / 60 / 1000  # a mesh period of ~2e4 natural periods: beyond the step budget


def _closed_form(model):
    """m ẍ + c ẋ + k x = F + m a ω² cos(ωt + β) (the −m ë of the TE): x = F/k + Re[X e^{i(ωt+β)}], DTE = x + e."""
    me, c, w = float(model.equivalent_mass), float(model.mesh_damping), 23 * float(model.speed)
    X = me * TE_AMPLITUDE * w**2 / complex(K - me * w**2, c * w)
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-K / me, -c / me]]))
    return X, lam, w


def _sorted(mu):
    mu = np.asarray(mu)
    return mu[np.lexsort((mu.imag, np.round(mu.real, 12)))]


def test_shooting_matches_the_closed_form_harmonic_response_and_floquet_multipliers(pair_23_84):
    """Linear damped pair, harmonic TE, below / near / above resonance (vmapped shooting): the orbit's amplitude and
    phase, its monodromy matrix exp(AT) and the multipliers exp(λT) of the state matrix's eigenvalues λ."""
    from scipy.linalg import expm

    me = float(_linear_te_model(pair_23_84.base_radius, 1.0).equivalent_mass)
    speeds = _speeds(pair_23_84.base_radius, [0.5, 0.97, 1.6])
    orbits = _batched_orbits(pair_23_84.base_radius, speeds)
    assert bool(jnp.all(orbits.ok)) and bool(jnp.all(orbits.stable))
    assert np.all(np.asarray(orbits.newton_steps) <= 3)  # Φ is affine: one Newton step, one to confirm
    for i, speed in enumerate(np.asarray(speeds)):
        model = _linear_te_model(pair_23_84.base_radius, float(speed))
        X, lam, w = _closed_form(model)
        T = 2 * math.pi / w
        assert float(orbits.period[i]) == pytest.approx(T, rel=1e-14)
        x0, v0 = np.asarray(orbits.initial_state[i])
        phasor = (x0 - LOAD / K) - 1j * v0 / w  # x − F/k = Re[P e^{iωt}]: P = X e^{iβ}
        assert abs(phasor - X * np.exp(1j * TE_PHASE)) < 1e-9 * abs(X)  # amplitude and phase
        np.testing.assert_allclose(_sorted(orbits.multipliers[i]), _sorted(np.exp(lam * T)), rtol=0, atol=1e-9)
        exact = expm(np.array([[0.0, 1.0], [-K / me, -float(model.mesh_damping) / me]]) * T)
        units = np.array([[1.0, 1.0 / w], [w, 1.0]])  # ∂x/∂v in s, ∂v/∂x in 1/s
        assert np.max(np.abs(np.asarray(orbits.monodromy[i]) - exact) / units) < 1e-9
    # the resonance amplifies the TE: |X + a| / a ≈ 1/(2ζ) near f_n
    X_near = _closed_form(_linear_te_model(pair_23_84.base_radius, float(speeds[1])))[0]
    near = abs(X_near + TE_AMPLITUDE) / TE_AMPLITUDE
    assert 8 < near < 11


@pytest.fixture(scope="module")
def tvms_model(pair_23_84):
    pair = pair_23_84
    mesh = MeshInterface(tabulate(MeshStiffness(pair)), 84 / 23)
    return TorsionalPair(mesh, J, pair.base_radius, LOAD, 1500 * 2 * math.pi / 60, 0.05, 23)


@pytest.fixture(scope="module")
def tvms_orbit(tvms_model):
    return periodic_orbit(tvms_model)


def test_shooting_equals_the_end_of_a_long_transient(tvms_model, tvms_orbit):
    """Time-varying (tabulated) stiffness: the shooting orbit's state equals the state after a 6-mesh-period
    transient from the static equilibrium (the start decays as |μ|⁶ ≈ 5e-16)."""
    model, orbit = tvms_model, tvms_orbit
    assert bool(orbit.ok) and float(orbit.residual) < 1e-9 and bool(orbit.stable)
    fm = float(model.mesh_frequency)
    tight = diffrax.PIDController(rtol=1e-11, atol=1e-17)
    r = eqx.filter_jit(lambda m: simulate(m, 1 / fm, 64 * fm, transient=6 / fm,
                                          stepping=AdaptiveStepping(controller=tight, max_steps=20000)))(model)
    assert bool(r.ok)
    end = np.array([r.channels["dte"][0], r.channels["dte_velocity"][0]])  # = (x, ẋ) without gear errors
    s = np.asarray(state_scale(model))
    y = np.asarray(orbit.initial_state)
    assert np.max(np.abs(end - y) / s) < 1e-8
    # a genuine dynamic orbit: far from the static equilibrium at t = 0 (the transient matters)
    assert np.max(np.abs(y - np.asarray(model.initial_state())) / s) > 0.1


def test_poincare_section_contracts_by_the_monodromy_and_collapses(tvms_model, tvms_orbit):
    """From the static equilibrium, the section's deviations from the orbit obey δ_{j+1} = M δ_j (the system is
    linear in the state) and contract at the Floquet rate until the section is one point, the orbit's."""
    model, orbit = tvms_model, tvms_orbit
    s = np.asarray(state_scale(model))
    section = np.asarray(eqx.filter_jit(poincare_section)(model, 7))
    assert section.shape == (7, 2)
    delta = (section - np.asarray(orbit.initial_state)) / s
    m = np.asarray(orbit.monodromy) * s[None, :] / s[:, None]
    assert np.linalg.norm(delta[0]) > 0.1
    assert np.linalg.norm(delta[1] - m @ delta[0]) < 1e-6 * np.linalg.norm(delta[0])  # later δ: at the solver error
    rho = float(orbit.spectral_radius)
    assert 1e-4 < rho < 1e-2  # light damping, ~19 natural periods per mesh period: ≈ exp(−2πζ f_n/f_m)
    assert np.linalg.norm(delta[2]) < 10 * rho**2 * np.linalg.norm(delta[0])
    assert np.max(np.abs(delta[4:])) < 1e-7  # collapsed to the orbit's point (to the solver error)


def test_period_two_shooting_gives_the_squared_multipliers(pair_23_84):
    """multiple=2 finds the same (period-1) closed-form orbit over T = 2T_m; the multipliers of Φ_{2T_m} are
    μ² = exp(2λT_m)."""
    model = _linear_te_model(pair_23_84.base_radius, 1500 * 2 * math.pi / 60 * 12)
    two = periodic_orbit(model, multiple=2)
    X, lam, w = _closed_form(model)
    T = 2 * math.pi / w
    assert float(two.period) == pytest.approx(2 * T, rel=1e-14)
    x0, v0 = np.asarray(two.initial_state)
    assert abs((x0 - LOAD / K) - 1j * v0 / w - X * np.exp(1j * TE_PHASE)) < 1e-9 * abs(X)
    np.testing.assert_allclose(_sorted(two.multipliers), _sorted(np.exp(lam * 2 * T)), rtol=0, atol=1e-9)


def test_failure_is_reported_not_nan(pair_23_84):
    """A mesh period of ~2e4 natural periods exceeds the step budget: flagged per case in a batch, raised as
    JGearError otherwise, never returned as a silent NaN."""
    speeds = _speeds(pair_23_84.base_radius, [0.5, 0.97, 1.6]).at[1].set(SPEED_LOW)
    orbits = _batched_orbits(pair_23_84.base_radius, speeds)
    np.testing.assert_array_equal(np.asarray(orbits.ok), [True, False, True])
    assert not bool(orbits.stable[1]) and int(orbits.ode_result[1]) != 0
    with pytest.raises(JGearError, match="periodic_orbit: shooting did not converge.*maximum number of solver steps"):
        periodic_orbit(_linear_te_model(pair_23_84.base_radius, SPEED_LOW), multiple=2)
    with pytest.raises(JGearError, match="multiple"):
        periodic_orbit(_linear_te_model(pair_23_84.base_radius, SPEED_LOW), multiple=0)


def test_orbit_dte_rms_derivative_matches_the_closed_form(pair_23_84):
    """d(DTE RMS of the orbit)/dζ by forward-mode AD through Newton (implicit function theorem) and diffrax
    (``ForwardMode``) equals the derivative of the closed form |X + a|/√2 (central difference of the formula).
    Reverse mode, ``jax.grad`` with ``periodic_orbit(..., adjoint=DirectAdjoint())``, gives the same (checked outside
    the suite: 1e-9 from the closed form) but compiles about twice as long."""
    model0 = _linear_te_model(pair_23_84.base_radius, 1500 * 2 * math.pi / 60 * 12)

    def rms(zeta):
        m = eqx.tree_at(lambda m: m.damping_ratio, model0, zeta)
        orbit = periodic_orbit(m)
        d = orbit_response(m, orbit, 64, adjoint=diffrax.ForwardMode()).channels["dte"]
        return jnp.sqrt(jnp.mean((d - d.mean()) ** 2))

    def closed(zeta):
        X, _, _ = _closed_form(eqx.tree_at(lambda m: m.damping_ratio, model0, jnp.asarray(zeta)))
        return abs(X + TE_AMPLITUDE) / math.sqrt(2)

    value, tangent = jax.jit(lambda z: jax.jvp(rms, (z,), (jnp.ones(()),)))(jnp.asarray(0.05))
    assert float(value) == pytest.approx(closed(0.05), rel=1e-8)
    h = 1e-5
    reference = (closed(0.05 + h) - closed(0.05 - h)) / (2 * h)
    assert reference < 0  # more damping, less response
    assert float(tangent) == pytest.approx(reference, rel=1e-6)


class _HarmonicStiffness(AbstractMeshStiffness):
    """k(θ) = k̄ (1 + ε cos zθ): a time-varying stiffness with a small parametric excitation."""

    mean: float
    eps: float
    teeth: int = eqx.field(static=True)

    def __call__(self, theta):
        return self.mean * (1.0 + self.eps * jnp.cos(self.teeth * jnp.asarray(theta)))

    def contacts(self, theta):
        return self(theta)[..., None, None], jnp.zeros(jnp.shape(theta) + (1, 1))


@pytest.mark.slow  # 16-20 s: in the slow tier to keep the default pytest under 10 minutes
def test_backlash_jump_and_hysteresis_vanish_at_high_load(pair_23_84):
    """Light load: sweeping the mesh frequency through the primary resonance f_n = √(k̄/m_e)/2π up and down gives two
    branches over a band below f_n (softening: contact loss lowers the effective stiffness), with jumps at its edges
    and contact loss on the upper branch. 15× the load: one curve, no contact loss (the load-independent TE is
    then small against the static deflection; a parametric excitation alone would scale with the load, so the
    stiffness fluctuation here is kept small, ε = 3 %). In the band, shooting from the end states of the two sweeps
    finds two distinct stable periodic orbits at the same speed."""
    kbar, half_backlash, zeta = 4e8, 1e-5, 0.05
    mesh = MeshInterface(_HarmonicStiffness(kbar, 0.03, 23), 84 / 23, half_backlash,
                         (mesh_harmonic("pinion", 23, 1e-7, math.pi),))
    light = TorsionalPair(mesh, J, pair_23_84.base_radius, 100.0, 1.0, zeta, 23)
    fn = math.sqrt(kbar / float(light.equivalent_mass)) / (2 * math.pi)
    ratios = np.linspace(0.6, 1.3, 15)
    speeds = jnp.asarray(2 * math.pi * ratios * fn / 23)
    sweep = eqx.filter_jit(lambda m, s: speed_sweep(m, s, "both", periods_per_speed=8, settle_periods=40,
                                                    samples_per_period=32))
    heavy = eqx.tree_at(lambda m: m.load, light, 1500.0)
    for model in (light, heavy):
        res = sweep(model, speeds)
        assert bool(res.ok)
        np.testing.assert_allclose(res.mesh_frequency[0], ratios * fn, rtol=1e-12)
        up, down = np.asarray(res.dte_rms[0]), np.asarray(res.dte_rms[1])
        rel = np.abs(up - down) / down
        loss_up, loss_down = np.asarray(res.contact_loss[0]), np.asarray(res.contact_loss[1])
        if model is heavy:
            assert np.max(rel) < 1e-4
            assert np.all(loss_up == 0) and np.all(loss_down == 0)
            peak = np.argmax(up)
            assert abs(ratios[peak] - 1.0) < 0.03  # linear resonance
            assert np.all(np.asarray(res.dynamic_factor) < 2)
            continue
        band = np.flatnonzero(rel > 0.1)
        assert band.size >= 3 and np.all(np.diff(band) == 1), band  # one contiguous hysteresis band
        assert ratios[band[-1]] < 1.0  # below the linear resonance: softening
        outside = np.setdiff1d(np.arange(ratios.size), band)
        assert np.max(rel[outside]) < 1e-3
        assert np.all(down[band] > 1.5 * up[band])  # the down-sweep rides the upper (impacting) branch
        assert np.all(loss_down[band] > 0.3) and np.all(loss_up[band] == 0)
        lo, hi = band[0], band[-1]
        assert up[hi + 1] > 1.5 * up[hi]  # the up-sweep jumps up past the band
        assert down[lo - 1] < down[lo] / 3  # the down-sweep drops below it
        assert np.max(loss_up) > 0.3  # the up-sweep loses contact too, once on the upper branch
        assert np.max(np.asarray(res.dynamic_factor)) > 3
        # two coexisting stable periodic orbits at one speed in the band: shooting from each sweep's end state
        i = band[band.size // 2]
        at = eqx.tree_at(lambda m: m.speed, model, speeds[i])
        s = np.asarray(state_scale(at))
        for branch in (0, 1):
            orbit = periodic_orbit(at, y_guess=res.final_state[branch, i])
            assert bool(orbit.stable) and float(orbit.residual) < 1e-8
            assert np.max(np.abs(np.asarray(orbit.initial_state - res.final_state[branch, i])) / s) < 1e-4
        gap = np.asarray(res.final_state[1, i] - res.final_state[0, i]) / s  # s ≈ b: the backlash dominates
        assert np.max(np.abs(gap)) > 0.02  # distinct orbits (200× the agreement above)
