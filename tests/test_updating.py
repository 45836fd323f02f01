"""Model updating: the support FRF against its derivation, gradients, recovery of known supports from
noisy FRFs with honest intervals, the whole-model fit, measured-file input and its errors, and ``jgear update``.

Run time is kept down by compiling :func:`fit_support_jit` once for one FRF shape (200 frequencies, 2×2, no
coherence) and reusing it in the recovery, coverage and command-line tests.
"""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.case import example_case_path, load_case
from jgear.dynamics import BendingTorsionPair, ConstantStiffness, MeshInterface, natural_frequencies
from jgear.errors import JGearError
from jgear.updating import (
    DOFS,
    NAMES,
    MeasuredFRF,
    SupportBounds,
    SupportParameterisation,
    SupportParams,
    dynamic_stiffness,
    fit_model_support,
    fit_support_jit,
    frf_error,
    frf_residual,
    linear_matrices,
    model_frf,
    read_frf,
    read_uff,
    residual_weight,
    run_adam_lbfgs,
    support_frf,
    write_csv,
    write_uff,
)

MASS = 5.0
N_FREQ = 200


def fit(measured, guess, method="lm"):
    """The support fit, compiled once per FRF shape and method (``jgear update`` calls it the same way)."""
    return fit_support_jit(measured, guess, method=method)


def support(kxx, kyy, zx, zy, rk=(0.0, 0.0), rc=(0.0, 0.0), mass=MASS):
    """Per-bearing support from direct stiffness, damping ratios ζ = c/√(2km) and coupling ratios."""
    cxx, cyy = zx * math.sqrt(2 * kxx * mass), zy * math.sqrt(2 * kyy * mass)
    sk, sc = math.sqrt(kxx * kyy), math.sqrt(cxx * cyy)
    return SupportParams.from_values(kxx, kyy, cxx, cyy, mass, rk[0] * sk, rk[1] * sk, rc[0] * sc, rc[1] * sc)


def grid_for(p: SupportParams, n=N_FREQ):
    fn = np.sqrt(2 * np.diagonal(np.asarray(p.stiffness)) / float(p.mass)) / (2 * np.pi)
    return np.geomspace(0.3 * fn.min(), 2.5 * fn.max(), n)


def noisy(p: SupportParams, seed: int, level=0.02, f=None) -> MeasuredFRF:
    """FRFs of ``p`` with complex noise of ``level`` × |A| on every entry."""
    f = grid_for(p) if f is None else f
    a = np.asarray(support_frf(p, f))
    rng = np.random.default_rng(seed)
    a = a * (1 + level * (rng.normal(size=a.shape) + 1j * rng.normal(size=a.shape)) / math.sqrt(2))
    return MeasuredFRF.from_arrays(f, a)


def off_by_10(p: SupportParams, up: bool) -> SupportParams:
    """A guess 10× off: k_xx, c_xx and the cross terms ×10 (÷10), k_yy, c_yy ÷10 (×10)."""
    s = 10.0 if up else 0.1
    return SupportParams.from_vector(np.asarray(p.values()) * np.array([s, s, s, 1 / s, s, s, s, 1 / s]), MASS)


# --- the support FRF -------------------------------------------------------------------------------------------


def test_closed_form_is_seed_form_and_solve():
    """support_frf = −ω² D⁻¹ (direct solve of the dynamic stiffness) = the cylindrical-gear fault study's printed
    matrix, entry by entry."""
    p = support(3e7, 2e8, 0.03, 0.07, (0.25, -0.3), (0.2, 0.1))
    f = grid_for(p, 50)
    a = np.asarray(support_frf(p, f))
    w = 2 * np.pi * f
    direct = -(w**2)[:, None, None] * np.linalg.solve(np.asarray(dynamic_stiffness(p, f)), np.eye(2))
    np.testing.assert_allclose(a, direct, rtol=1e-12, atol=1e-12 * np.abs(a).max())
    (kxx, kxy), (kyx, kyy) = np.asarray(p.stiffness)
    (cxx, cxy), (cyx, cyy) = np.asarray(p.damping)
    m, j = MASS, 1j
    h = (m - 2 * j * cxx / w - 2 * kxx / w**2) * (m - 2 * j * cyy / w - 2 * kyy / w**2) - \
        (2 * kxy / w**2 + 2 * j * cxy / w) * (2 * kyx / w**2 + 2 * j * cyx / w)
    seed = np.stack([np.stack([m - 2 * j * cyy / w - 2 * kyy / w**2, 2 * kxy / w**2 + 2 * j * cxy / w], -1),
                     np.stack([2 * kyx / w**2 + 2 * j * cyx / w, m - 2 * j * cxx / w - 2 * kxx / w**2], -1)], -2)
    np.testing.assert_allclose(a, seed / h[:, None, None], rtol=1e-12)
    # quantity conversions: A = jω V = −ω² X
    np.testing.assert_allclose(np.asarray(support_frf(p, f, "displacement")) * -(w**2)[:, None, None], a, rtol=1e-12)


def test_closed_form_matches_time_domain():
    """The steady state of m ẍ + 2(C ẋ + K x) = F cos ωt (scipy, from rest, transient decayed) has the acceleration
    Re(A F e^{jωt}) of the FRF, to 1e-4."""
    from scipy.integrate import solve_ivp

    p = support(4e7, 9e7, 0.15, 0.2, (0.3, -0.2), (0.2, 0.3))
    k, c = 2 * np.asarray(p.stiffness), 2 * np.asarray(p.damping)
    force = np.array([1.0, 0.4])
    f0 = 600.0
    w = 2 * np.pi * f0

    def rhs(t, y):
        acc = (force * np.cos(w * t) - c @ y[2:] - k @ y[:2]) / MASS
        return np.concatenate([y[2:], acc])

    t_end = 40 / f0
    t = np.linspace(t_end - 5 / f0, t_end, 2001)
    sol = solve_ivp(rhs, (0, t_end), np.zeros(4), t_eval=t, rtol=1e-10, atol=1e-14, method="DOP853")
    acc = np.array([rhs(ti, yi)[2:] for ti, yi in zip(sol.t, sol.y.T)])
    expected = np.real(np.asarray(support_frf(p, np.array([f0])))[0] @ force * np.exp(1j * w * t)[:, None])
    np.testing.assert_allclose(acc, expected, atol=1e-4 * np.abs(expected).max())


def test_support_frf_vmap_and_grad():
    f = jnp.linspace(50.0, 2000.0, 64)
    batch = SupportParams.from_vector(jnp.array([[1e8, 1e7, -2e7, 2e8, 300.0, 20.0, 10.0, 400.0],
                                                 [5e7, 0.0, 0.0, 6e7, 100.0, 0.0, 0.0, 150.0]]), jnp.full(2, MASS))
    frf = jax.jit(lambda p: support_frf(p, f))
    vm = jax.jit(jax.vmap(frf))(batch)
    for i in range(2):
        one = SupportParams(batch.stiffness[i], batch.damping[i], MASS)
        np.testing.assert_allclose(vm[i], frf(one), rtol=1e-13)
    g = eqx.filter_jit(eqx.filter_grad(lambda p: jnp.sum(jnp.abs(frf(p)) ** 2)))(
        SupportParams(batch.stiffness[0], batch.damping[0], MASS))
    assert np.all(np.isfinite(np.asarray(g.stiffness))) and np.all(np.asarray(g.stiffness) != 0)


def test_frf_error_gradient_matches_finite_differences():
    """∂E/∂p for all eight parameters and the mass (jax.grad through the closed form) = central differences."""
    truth = support(8e7, 1.5e8, 0.04, 0.06, (0.2, -0.15), (0.1, 0.2))
    meas = noisy(truth, 0, f=grid_for(truth, 120))
    p0 = SupportParams.from_vector(np.asarray(truth.values()) * np.array([1.1, 0.8, 1.3, 0.93, 1.2, 0.7, 1.4, 0.85]),
                                   MASS * 1.05)

    @jax.jit
    def err(v, mass):
        return frf_error(SupportParams.from_vector(v, mass), meas)

    v0 = jnp.asarray(p0.values())
    g_v, g_m = jax.jit(jax.grad(err, argnums=(0, 1)))(v0, p0.mass)
    for i in range(8):
        h = 1e-5 * abs(float(v0[i]))
        e = jnp.zeros(8).at[i].set(h)
        fd = (err(v0 + e, p0.mass) - err(v0 - e, p0.mass)) / (2 * h)
        np.testing.assert_allclose(g_v[i], fd, rtol=1e-5, err_msg=NAMES[i])
    h = 1e-6 * MASS
    fd = (err(v0, p0.mass + h) - err(v0, p0.mass - h)) / (2 * h)
    np.testing.assert_allclose(g_m, fd, rtol=1e-5)


# --- recovery and uncertainty ----------------------------------------------------------------------------------


TOL = np.array([0.01, 0.05, 0.05, 0.01, 0.10, 0.10, 0.10, 0.10])  # direct k 1 %, cross k 5 %, damping 10 %


def _check_recovery(result, truth, where):
    v, tv = np.asarray(result.values), np.asarray(truth.values())
    assert bool(result.converged), where
    # cross-coupled damping relative to the direct damping scale (it may be small); all else to its own value
    scale = np.abs(tv)
    scale[5:7] = np.maximum(scale[5:7], 0.1 * math.sqrt(tv[4] * tv[7]))
    rel = np.abs(v - tv) / scale
    assert np.all(rel < TOL), f"{where}: relative errors {dict(zip(NAMES, rel.round(4)))}"


@pytest.mark.parametrize("truth", [
    pytest.param(support(1e7, 1e9, 0.01, 0.10, (0.3, -0.3), (0.3, 0.2)), marks=pytest.mark.slow),  # ~15 s
    pytest.param(support(1e9, 1e7, 0.10, 0.01, (-0.1, 0.3), (-0.2, 0.3)), marks=pytest.mark.slow),  # ~16 s
    support(2e8, 3e8, 0.02, 0.05, (0.3, 0.3), (0.1, -0.1)),
], ids=["1e7-1e9", "1e9-1e7", "close-modes"])
def test_recovery_from_10x_off_guesses(truth):
    """Extremes of the required range (direct 1e7–1e9 N/m, coupling 30 %, ζ 1–10 %), 2 % complex noise, guesses
    10× off in each direction."""
    meas = noisy(truth, 1)
    for up in (True, False):
        result = fit(meas, off_by_10(truth, up))
        _check_recovery(result, truth, f"guess {'10x' if up else '1/10x'}")
        assert np.all(np.asarray(result.lower) < result.values) and np.all(result.values < np.asarray(result.upper))


@pytest.mark.slow  # 50 fits (1.5-3 min): the statistical coverage check runs in the slow tier
def test_interval_coverage_in_50_seeded_trials():
    """50 trials, each with its own random support in the required range and noise, and a 10× off guess: every
    trial within the tolerances, and each parameter's 95 % interval holds the truth in ≥ 90 % of the trials.
    (Binomial(50, 0.95) falls below 45 with probability 4 %; the seeds are fixed.)"""
    rng = np.random.default_rng(2024)
    covered = []
    for trial in range(50):
        kxx, kyy = 10 ** rng.uniform(7, 9, 2)
        zx, zy = rng.uniform(0.01, 0.10, 2)
        rk = rng.uniform(0.1, 0.3, 2) * rng.choice([-1, 1], 2)
        rc = rng.uniform(0.1, 0.3, 2) * rng.choice([-1, 1], 2)
        truth = support(kxx, kyy, zx, zy, rk, rc)
        result = fit(noisy(truth, 100 + trial), off_by_10(truth, trial % 2 == 0))
        _check_recovery(result, truth, f"trial {trial}")
        covered.append(np.asarray(result.covers(truth)))
    coverage = np.mean(covered, axis=0)
    assert np.all(coverage >= 0.9), dict(zip(NAMES, coverage))


def test_interval_width_matches_the_noise():
    """The residual standard deviation s estimates the noise (2 % complex → 1.414 % per real part) and the
    intervals shrink as √(points)."""
    truth = support(5e7, 8e7, 0.03, 0.03, (0.2, -0.1), (0.1, 0.1))
    result = fit(noisy(truth, 3), truth)
    assert float(result.sigma) == pytest.approx(0.02 / math.sqrt(2), rel=0.05)
    assert int(result.dof) == 2 * 4 * N_FREQ - 8


def test_optax_adam_then_lbfgs_reaches_the_lm_optimum_inside_its_bounds():
    """Adam then L-BFGS (optax) on the same residual, from a start a factor 1.4–2 off, ends at Levenberg–Marquardt's
    optimum; with an upper bound below the optimum on the coupling ratio k_xy / √(k_xx k_yy) it ends on that
    bound (projection)."""
    truth = support(5e7, 8e7, 0.03, 0.05, (0.2, -0.1), (0.1, 0.1))
    meas = noisy(truth, 4)
    lm = fit(meas, off_by_10(truth, True))
    param = SupportParameterisation.about(lm.params)  # θ* = (0, ρ_kxy, ρ_kyx, 0, 0, ρ_cxy, ρ_cyx, 0)
    residual = lambda th, m: frf_residual(param.params(th), m)
    run = jax.jit(lambda th0, lo, hi, m: run_adam_lbfgs(residual, th0, m, lo, hi))
    th0 = param.theta(lm.params) + jnp.array([0.4, -0.1, 0.1, -0.35, 0.7, -0.1, 0.1, -0.7])
    lo, hi = jnp.full(8, -20.0), jnp.full(8, 20.0)
    th, _, ok = run(th0, lo, hi, meas)
    assert bool(ok)
    np.testing.assert_allclose(param.values(th), lm.values, rtol=1e-4, atol=1e-6 * float(jnp.abs(lm.values).max()))
    rho = float(param.theta(lm.params)[1])
    assert rho > 0.15
    th, _, _ = run(th0, lo, hi.at[1].set(0.15), meas)
    assert float(th[1]) == pytest.approx(0.15, abs=1e-12)


def test_parameterisation_round_trip_and_bounds():
    p = SupportParams.from_values(1e8, 2e8, 300.0, 500.0, MASS, k_xy=-3e7, k_yx=2e7, c_xy=40.0, c_yx=-10.0)
    param = SupportParameterisation.about(SupportParams.from_values(3e7, 5e8, 100.0, 100.0, MASS))
    np.testing.assert_allclose(param.values(param.theta(p)), p.values(), rtol=1e-12)
    lo, hi = param.box(SupportBounds(stiffness=(1e6, 1e10), damping=(1.0, 1e4), coupling=0.5))
    assert float(param.values(lo)[0]) == pytest.approx(1e6) and float(param.values(hi)[7]) == pytest.approx(1e4)
    assert float(hi[1]) == 0.5 and float(lo[5]) == -0.5
    with pytest.raises(JGearError, match="initial guess needs direct stiffness and damping > 0"):
        SupportParameterisation.about(SupportParams.from_values(1e8, 1e8, 0.0, 1.0, MASS))


def test_weights_coherence_and_resonance():
    p = support(5e7, 8e7, 0.02, 0.02)
    f = grid_for(p, 40)
    a = np.asarray(support_frf(p, f))
    coh = np.full(a.shape, 0.9)
    coh[:, 1, 1] = 0.5
    m = MeasuredFRF.from_arrays(f, a, coherence=coh, channels=("xx", "yy"))
    w = np.asarray(m.weight)
    np.testing.assert_allclose(w[:, 0, 0], 3.0)  # √(0.9 / 0.1)
    np.testing.assert_allclose(w[:, 1, 1], 1.0)
    assert np.all(w[:, 0, 1] == 0) and np.all(w[:, 1, 0] == 0)
    rw = np.asarray(residual_weight(m, resonance_weight=1.0))  # absolute error: w·|A| / |A| / rms(|A|) ∝ w
    np.testing.assert_allclose(rw[:, 0, 0] / rw[0, 0, 0], 1.0)
    r0 = np.asarray(residual_weight(m))
    np.testing.assert_allclose(r0[:, 0, 0] * np.abs(a[:, 0, 0]), 3.0)


# --- the whole gear model --------------------------------------------------------------------------------------


R_B = (0.0216, 0.0789)


def pair_model(k_pinion, k_gear, c=1e3):
    return BendingTorsionPair(MeshInterface(ConstantStiffness(3.5e8), 84 / 23), (0.22, 1.9), (4.86e-5, 3.51e-3), R_B,
                              [k_pinion, k_gear], c, 925.0, 157.0, 0.05, 0.0, 23)


def test_model_matrices_and_frf():
    """K, C, M from the linearised vector field equal the hand-assembled ones (supports + k v vᵀ with
    v = (0, 1, r_b1, 0, −1, r_b2)); the FRF is the solve of the dynamic stiffness; its gradient w.r.t. the support
    stiffness matches central differences."""
    ks = np.array([[[1.2e8, 1e7], [-2e7, 0.8e8]], [[2e8, 0.0], [0.0, 1.5e8]]])
    model = pair_model(ks[0], ks[1])
    f = np.array([300.0, 1500.0, 4000.0])
    m, c, k, a = (np.asarray(x) for x in eqx.filter_jit(
        lambda mdl: (*linear_matrices(mdl), model_frf(mdl, f, ["pinion_y", "gear_x"], DOFS)))(model))
    v = np.array([0, 1, R_B[0], 0, -1, R_B[1]])
    k_ref = 3.5e8 * np.outer(v, v)
    for mm, sl in ((0, [0, 1]), (1, [3, 4])):
        k_ref[np.ix_(sl, sl)] += ks[mm]
    np.testing.assert_allclose(k, k_ref, rtol=1e-10, atol=1e-6)
    np.testing.assert_allclose(c[np.ix_([0, 1], [0, 1])] - float(model.mesh_damping) * np.outer(v, v)[:2, :2],
                               1e3 * np.eye(2), rtol=1e-10)
    np.testing.assert_allclose(np.diagonal(m), [0.22, 0.22, 4.86e-5, 1.9, 1.9, 3.51e-3])
    w = 2 * np.pi * f
    for n in range(f.size):
        h = np.linalg.inv(k - w[n] ** 2 * m + 1j * w[n] * c)
        np.testing.assert_allclose(a[n], -(w[n] ** 2) * h[:, [1, 3]], rtol=1e-9)

    def mag(kp):
        mdl = eqx.tree_at(lambda mm: mm.support_stiffness, model, model.support_stiffness.at[0, 1, 1].set(kp))
        return jnp.sum(jnp.abs(model_frf(mdl, f, ["pinion_y"], ["pinion_y", "gear_y"])) ** 2)

    g = jax.jit(jax.grad(mag))(0.8e8)
    mag = jax.jit(mag)
    fd = (mag(0.8e8 * (1 + 1e-6)) - mag(0.8e8 * (1 - 1e-6))) / (2 * 0.8e8 * 1e-6)
    np.testing.assert_allclose(g, fd, rtol=1e-5)


def test_whole_model_fit_moves_the_first_two_resonances():
    """Housing FRFs (x, y at both bearings, 2 % noise) of the pair with other supports; fitting the four diagonal
    support stiffness values of the model puts its first two resonances within 0.5 % of the measured ones."""
    dofs = ["pinion_x", "pinion_y", "gear_x", "gear_y"]
    base = pair_model(1e8, 1e8)
    true = pair_model(np.diag([1.6e8, 0.7e8]), np.diag([2.5e8, 0.5e8]))
    f = np.geomspace(300.0, 8000.0, 200)
    a = np.asarray(eqx.filter_jit(model_frf)(true, f, dofs, dofs))
    rng = np.random.default_rng(5)
    a = a * (1 + 0.02 * (rng.normal(size=a.shape) + 1j * rng.normal(size=a.shape)) / math.sqrt(2))
    result = eqx.filter_jit(lambda m, ms: fit_model_support(m, ms, dofs, dofs))(base, MeasuredFRF.from_arrays(f, a))
    assert bool(result.converged)
    before = natural_frequencies(base).frequencies[:2]
    measured = natural_frequencies(true).frequencies[:2]
    after = natural_frequencies(result.model).frequencies[:2]
    assert np.all(np.abs(before / measured - 1) > 0.05)
    np.testing.assert_allclose(after, measured, rtol=0.005)
    np.testing.assert_allclose(result.values, [1.6e8, 0.7e8, 2.5e8, 0.5e8], rtol=0.01)
    assert np.all((np.asarray(result.lower) < result.values) & (result.values < np.asarray(result.upper)))


# --- measured files --------------------------------------------------------------------------------------------


def _measured(channels=("xx", "xy", "yx", "yy"), n=40, coherence=None):
    p = support(5e7, 8e7, 0.03, 0.04, (0.2, -0.1))
    f = np.arange(1, n + 1) * 25.0
    return MeasuredFRF.from_arrays(f, np.asarray(support_frf(p, f)), coherence=coherence, channels=channels)


@pytest.mark.parametrize("suffix", [".uff", ".csv"])
def test_round_trip(tmp_path, suffix):
    coh = np.full((40, 2, 2), 0.95)
    m = _measured(("xx", "xy", "yy"), coherence=coh)
    path = tmp_path / f"frf{suffix}"
    (write_uff if suffix == ".uff" else write_csv)(path, m)
    r = read_frf(path)
    assert r.channels == ("xx", "xy", "yy") and r.source == str(path)
    np.testing.assert_allclose(r.frequency, m.frequency, rtol=5e-6)
    np.testing.assert_allclose(r.frf, m.frf, rtol=1e-10, atol=1e-12 * float(np.abs(m.frf).max()))
    np.testing.assert_allclose(r.weight, m.weight, rtol=1e-10)
    assert not list(tmp_path.glob(".frf*"))


def test_uff_directions_and_quantities(tmp_path):
    """A −Y response flips the sign; a velocity FRF (ordinate type 11) becomes accelerance by jω."""
    import pyuff

    m = _measured()
    f, a = np.asarray(m.frequency), np.asarray(m.frf)
    common = dict(binary=0, rsp_node=1, ref_node=1, x=f, abscissa_spacing=0, abscissa_spec_data_type=18, func_type=4,
                  orddenom_spec_data_type=13)
    recs = [pyuff.prepare_58(rsp_dir=1, ref_dir=1, data=a[:, 0, 0], ordinate_spec_data_type=12, **common),
            pyuff.prepare_58(rsp_dir=-2, ref_dir=1, data=-a[:, 1, 0], ordinate_spec_data_type=12, **common),
            pyuff.prepare_58(rsp_dir=2, ref_dir=2, data=a[:, 1, 1] / (1j * 2 * np.pi * f), ordinate_spec_data_type=11,
                             **common)]
    path = tmp_path / "dirs.uff"
    pyuff.UFF(str(path)).write_sets(recs, mode="add")
    r = read_uff(path)
    assert r.channels == ("xx", "yx", "yy")
    np.testing.assert_allclose(np.asarray(r.frf)[:, [0, 1, 1], [0, 0, 1]], a[:, [0, 1, 1], [0, 0, 1]], rtol=1e-9)


def _uff(path, records):
    import pyuff

    pyuff.UFF(str(path)).write_sets(records, mode="add")
    return path


def _rec(f, data, rsp=1, ref=1, func=4):
    import pyuff

    return pyuff.prepare_58(binary=0, func_type=func, rsp_node=1, rsp_dir=rsp, ref_node=1, ref_dir=ref, x=np.asarray(f),
                            data=np.asarray(data), abscissa_spacing=0, abscissa_spec_data_type=18,
                            ordinate_spec_data_type=12 if func == 4 else 0,
                            orddenom_spec_data_type=13 if func == 4 else 0)


def _text(path, text):
    path.write_text(text)
    return path


def _nan_uff(path):
    """pyuff writes NaN as 0, so the NaN goes into the text (as a file from another program would have it)."""
    _uff(path, [_rec(F40, A40)])
    line = "  2.00000e+02   1.00000000000e+00   5.00000000000e-01"
    text = path.read_text()
    assert line in text
    path.write_text(text.replace(line, "  2.00000e+02                 NaN   5.00000000000e-01"))
    return path


def _csv(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(str(x) for x in r) for r in rows) + "\n")
    return path


F40 = np.arange(1, 41) * 25.0
A40 = (1 + 0.5j) * np.ones(40)


@pytest.mark.parametrize("make, message", [
    (lambda d: _uff(d / "nodes.uff", [__import__("pyuff").prepare_15(node_nums=[1, 2], def_cs=[0, 0], disp_cs=[0, 0],
                                                                      color=[1, 1], x=[0.0, 1.0], y=[0.0, 0.0],
                                                                      z=[0.0, 0.0])]),
     "no type-58 record"),
    (lambda d: _uff(d / "axes.uff", [_rec(F40, A40), _rec(F40 * 1.01, A40, 2, 2)]), "frequency axes differ"),
    (lambda d: _uff(d / "coh.uff", [_rec(F40, A40), _rec(F40[:-1], np.ones(39), func=6)]), "frequency axes differ"),
    (lambda d: _uff(d / "zero.uff", [_rec(F40 - 25.0, A40)]), "frequencies must be > 0"),
    (lambda d: _uff(d / "neg.uff", [_rec(F40 - 100.0, A40)]), "frequencies must be > 0"),
    (lambda d: _nan_uff(d / "nan.uff"), "channel xx holds NaN"),
    (lambda d: _uff(d / "short.uff", [_rec(F40[:5], A40[:5])]), "5 frequency points, fewer than the 8 parameters"),
    (lambda d: _uff(d / "z.uff", [_rec(F40, A40, rsp=3)]), "only the x (±1) and y (±2)"),
    (lambda d: _uff(d / "twice.uff", [_rec(F40, A40), _rec(F40, A40)]), "two FRF records for channel xx"),
    (lambda d: _uff(d / "psd.uff", [_rec(F40, np.ones(40), func=9)]), "no type-58 record of function type 4"),
    (lambda d: _text(d / "junk.uff", "this is not\na universal file\n"), "no type-58 record"),
    (lambda d: d / "missing.uff", "cannot read the FRF file"),
    (lambda d: _csv(d / "zero.csv", "frequency,xx_real,xx_imag", [(f - 25, 1, 0) for f in F40]),
     "frequencies must be > 0"),
    (lambda d: _csv(d / "nan.csv", "frequency,xx_real,xx_imag,yy_real,yy_imag",
                    [(f, 1, 0, "nan" if f == 100 else 1, 0) for f in F40]), "channel yy holds NaN"),
    (lambda d: _csv(d / "short.csv", "frequency,xx_real,xx_imag", [(f, 1, 0) for f in F40[:7]]),
     "7 frequency points, fewer than the 8 parameters"),
    (lambda d: _csv(d / "cols.csv", "frequency,xx_real,xx_imag,xz_real", [(f, 1, 0, 1) for f in F40]),
     "unknown column 'xz_real'"),
    (lambda d: _csv(d / "half.csv", "frequency,xx_real", [(f, 1) for f in F40]), "needs both xx_real and xx_imag"),
    (lambda d: _csv(d / "text.csv", "frequency,xx_real,xx_imag", [(f, "one", 0) for f in F40]), "not a number"),
    (lambda d: _csv(d / "order.csv", "frequency,xx_real,xx_imag", [(f, 1, 0) for f in F40[::-1]]),
     "strictly increasing"),
    (lambda d: _csv(d / "coh.csv", "frequency,xx_real,xx_imag,xx_coherence", [(f, 1, 0, 1.5) for f in F40]),
     "must lie in [0, 1]"),
    (lambda d: _text(d / "frf.txt", "x"), "unknown FRF file type"),
])
def test_bad_measured_files_name_the_file_and_the_problem(tmp_path, make, message):
    path = make(tmp_path)
    with pytest.raises(JGearError) as err:
        read_frf(path)
    text = str(err.value)
    assert str(path) in text and message in text, text
    assert "\n" not in text


def test_fit_refuses_too_few_points():
    m = MeasuredFRF.from_arrays(F40[:6], np.ones((6, 2, 2), complex), source="six.csv")
    with pytest.raises(JGearError, match="six.csv: 6 frequency points, fewer than the 8 parameters"):
        fit(m, support(5e7, 8e7, 0.03, 0.03))


# --- the case file and the command -----------------------------------------------------------------------------

GOOD = example_case_path().read_text()


@pytest.mark.parametrize("value, expected", [
    ("1.0e8", np.stack([1e8 * np.eye(2)] * 2)),
    ("[1.0e8, 2.0e8]", np.stack([1e8 * np.eye(2), 2e8 * np.eye(2)])),
    ("[[1.0e8, -2.0e7], [3.0e7, 2.0e8]]", np.stack([[[1e8, -2e7], [3e7, 2e8]]] * 2)),
    ("[[[1.0e8, -2.0e7], [3.0e7, 2.0e8]], [[3.0e8, 0.0], [0.0, 4.0e8]]]",
     np.array([[[1e8, -2e7], [3e7, 2e8]], [[3e8, 0.0], [0.0, 4e8]]])),
])
def test_case_support_forms(tmp_path, value, expected):
    from jgear.case import support_matrices

    text = GOOD.replace("stiffness = 1.0e8 ", f"stiffness = {value} ")
    case = tmp_path / "case.toml"
    case.write_text(text)
    np.testing.assert_array_equal(support_matrices(load_case(case).support, "stiffness"), expected)


@pytest.mark.parametrize("value, message", [
    ("[[1.0e8, 0.0], [0.0, -1.0e8]]", "support.stiffness: must be > 0"),
    ("[[1.0e8, 0.0, 1.0], [0.0, 1.0e8]]", "support.stiffness: expected a number"),
    ("[1.0e8, 1.0e8, 1.0e8]", "support.stiffness: expected a number"),
    ("[[[1.0e8, 0.0], [0.0, 1.0e8]], [[0.0, 0.0], [0.0, 1.0e8]]]", "support.stiffness: must be > 0"),
    ('"stiff"', "support.stiffness: expected a number"),
])
def test_case_support_bad_forms_exit_2(tmp_path, capsys, value, message):
    from jgear.cli import main

    case = tmp_path / "case.toml"
    case.write_text(GOOD.replace("stiffness = 1.0e8 ", f"stiffness = {value} "))
    out = tmp_path / "r.csv"
    assert main(["simulate", str(case), "--out", str(out), "--duration", "0.01"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_jgear_update_end_to_end(tmp_path, capsys):
    """A housing FRF of the example pinion (mass 0.22 kg) on a cross-coupled support: ``jgear update`` writes a
    case that loads, keeps the rest of the original, and holds 2 × the identified per-bearing values for the
    pinion (the gear's unchanged); the report and its figures exist; a bad FRF writes nothing."""
    from jgear.case import support_matrices
    from jgear.cli import main

    m_p = 0.22
    truth = support(7e7, 4e7, 0.02, 0.03, (0.15, -0.1), (0.1, 0.1), mass=m_p)
    frf = tmp_path / "pinion.uff"
    write_uff(frf, noisy(truth, 7))
    out, report = tmp_path / "updated.toml", tmp_path / "rep" / "report.md"
    code = main(["update", str(example_case_path()), "--frf", str(frf), "--out", str(out), "--report", str(report),
                 "--duration", "0.01", "--transient", "0"])
    assert code == 0, capsys.readouterr().err
    assert "wrote" in capsys.readouterr().out
    text = out.read_text()
    for line in GOOD.splitlines():
        if line and not line.startswith(("stiffness", "damping")):
            assert line in text
    written = load_case(out).support
    k, c = support_matrices(written, "stiffness"), support_matrices(written, "damping")
    ident = fit(MeasuredFRF(*(getattr(read_frf(frf), a) for a in ("frequency", "frf", "weight")), None),
                SupportParams(0.5e8 * np.eye(2), 500.0 * np.eye(2), m_p))
    np.testing.assert_allclose(k[0], 2 * np.asarray(ident.params.stiffness), rtol=1e-12)
    np.testing.assert_allclose(c[0], 2 * np.asarray(ident.params.damping), rtol=1e-12)
    np.testing.assert_allclose(k[0], 2 * np.asarray(truth.stiffness), rtol=0.01, atol=2e5)
    np.testing.assert_array_equal(k[1], 1e8 * np.eye(2))
    np.testing.assert_array_equal(c[1], 1e3 * np.eye(2))
    md = report.read_text()
    assert "95 % interval" in md and "k_xy" in md and "natural frequencies" in md
    for name in ("report_frf.png", "report_spectrum.png"):
        assert (report.parent / name).stat().st_size > 1000
    bad = tmp_path / "bad.csv"
    _csv(bad, "frequency,xx_real,xx_imag", [(f, "nan", 0) for f in F40])
    out2 = tmp_path / "never.toml"
    assert main(["update", str(example_case_path()), "--frf", str(bad), "--out", str(out2)]) == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err and "NaN" in err and err.count("\n") == 1
    assert not out2.exists() and not list(tmp_path.glob(".never*"))


def test_updated_case_text_keeps_the_rest_and_falls_back_to_tomli_w():
    import tomllib

    from jgear.updating._case_update import updated_case_text

    k = np.array([[[1.2e8, 3e6], [-2e6, 1.5e8]], [[1e8, 0.0], [0.0, 1e8]]])
    multi = GOOD.replace("stiffness = 1.0e8             # N/m", "stiffness = [\n  1.0e8,  # pinion\n  2.0e8,\n]")
    new = updated_case_text(multi, {"stiffness": k}, "identified")
    doc = tomllib.loads(new)
    assert doc["support"]["stiffness"] == k.tolist() and doc["support"]["damping"] == 1.0e3
    assert "# identified" in new and "teeth = [23, 84]              # pinion, gear" in new and "# pinion\n" not in new
    dotted = GOOD.replace("[support]\nstiffness = 1.0e8             # N/m\ndamping = 1.0e3               # N s/m\n", "")
    dotted = "support.stiffness = 1.0e8\nsupport.damping = 1.0e3\n" + dotted
    doc = tomllib.loads(updated_case_text(dotted, {"stiffness": k}))
    assert doc["support"] == {"stiffness": k.tolist(), "damping": 1.0e3} and doc["pair"]["teeth"] == [23, 84]


# --- complete files, the channels a fit needs, the example FRF ---------------------------------------------------


def _cut_uff(tmp_path):
    """A complete four-channel UFF file with coherences, and its bytes."""
    full = tmp_path / "full.uff"
    write_uff(full, _measured(coherence=np.full((40, 2, 2), 0.95)))
    return full, full.read_bytes()


def test_truncated_uff_and_missing_channels_exit_2_and_write_nothing(tmp_path, capsys):
    """pyuff drops an unterminated last dataset without a word: a file cut at 30 % of its bytes (only xx would
    survive) and one cut between datasets (a complete file that holds xx only) are refused, naming the file and
    what is incomplete or missing; exit 2, one line, nothing written."""
    from jgear.cli import main

    full, raw = _cut_uff(tmp_path)
    assert read_frf(full).channels == ("xx", "xy", "yx", "yy")
    cut = tmp_path / "cut.uff"
    cut.write_bytes(raw[: int(0.3 * len(raw))])
    lines = raw.splitlines(True)
    ends = [i for i, ln in enumerate(lines) if ln.strip() == b"-1"][1::2]
    only_xx = tmp_path / "only_xx.uff"
    only_xx.write_bytes(b"".join(lines[: ends[1] + 1]))  # the xx FRF and its coherence, both complete
    short = tmp_path / "short.uff"
    short.write_bytes(b"".join(lines[:20] + lines[23:]))  # three points of the first dataset gone, still terminated
    for path, message in ((cut, "the last (from line"), (cut, "is not terminated"),
                          (only_xx, "the support fit needs channels xx, yy and xy or yx; the file holds xx: missing "
                                    "yy, xy or yx"),
                          (short, "dataset 1 of 8 (type 58) holds 37 points, its header gives 40")):
        out = tmp_path / "never.toml"
        assert main(["update", str(example_case_path()), "--frf", str(path), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert str(path) in err and message in err, err
        assert err.count("\n") == 1 and "Traceback" not in err
        assert not out.exists() and not list(tmp_path.glob(".never*"))
    with pytest.raises(JGearError, match="is not terminated"):
        read_uff(cut)
    assert read_uff(only_xx).channels == ("xx",)  # the reader alone takes any complete channels
    xx_xy = tmp_path / "xx_xy.csv"
    write_csv(xx_xy, _measured(("xx", "xy")))
    with pytest.raises(JGearError, match="xx_xy.csv: the support fit needs .* missing yy$"):
        read_frf(xx_xy)


def test_measured_and_uff_import_one_way():
    """No import circle between the FRF container and the UFF reader, and no private names across modules:
    _read -> _uff -> _measured."""
    import ast
    import importlib

    def imports(name):
        tree = ast.parse(importlib.util.find_spec(f"jgear.updating.{name}").loader.get_source(f"jgear.updating.{name}"))
        return [(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.level == 1
                for a in n.names]

    measured, uff, read = imports("_measured"), imports("_uff"), imports("_read")
    assert not [m for m, _ in measured if m in ("_uff", "_read")]
    assert not [m for m, _ in uff if m == "_read"]
    assert not [(m, a) for m, a in uff + read if m == "_measured" and a.startswith("_")]


def test_example_frf_file_is_shipped_and_reproducible(tmp_path):
    """jgear/data/example_support_frf.uff (package data, < 200 kB): the four channels and coherences of the example
    pinion's support, made by examples/example_frf.py from the example case's model, byte for byte."""
    import importlib.util
    import tomllib
    from pathlib import Path

    import jgear

    shipped = Path(jgear.__file__).parent / "data" / "example_support_frf.uff"
    assert shipped.stat().st_size < 200_000
    root = Path(jgear.__file__).resolve().parents[1]
    globs = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["jgear"]
    assert any(shipped.relative_to(shipped.parents[1]).match(g) for g in globs)
    m = read_frf(shipped)
    assert m.channels == ("xx", "xy", "yx", "yy") and m.coherence is not None and m.frequency.shape == (200,)
    spec = importlib.util.spec_from_file_location("example_frf", root / "examples" / "example_frf.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    again = tmp_path / "again.uff"
    assert script.main(["--out", str(again)]) == 0
    assert again.read_bytes() == shipped.read_bytes()
    truth = script.true_support(0.22)  # the example pinion's mass
    a = np.asarray(support_frf(truth, np.asarray(m.frequency)))
    assert np.median(np.abs(np.asarray(m.frf) / a - 1)) < 0.1
