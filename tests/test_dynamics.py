"""Dynamic models: reference systems with known answers, the 6-DOF pair, the simulate command."""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.dynamics import (
    AdaptiveStepping,
    BendingTorsionPair,
    ConstantStiffness,
    MeshInterface,
    TorsionalPair,
    backlash,
    simulate,
)
from jgear.stiffness import MeshStiffness, tabulate

J = (4.86e-5, 3.51e-3)  # pinion and gear rotational inertias (kg m²)
SPEED = 1500 * 2 * math.pi / 60


def _torsional(stiffness, pair_23_84, damping_ratio=0.0, half_backlash=0.0, load=925.0):
    mesh = MeshInterface(stiffness, 84 / 23, half_backlash)
    return TorsionalPair(mesh, J, pair_23_84.base_radius, load, SPEED, damping_ratio, 23)


def test_backlash_function():
    x = jnp.array([-3.0, -1.0, 0.0, 0.5, 2.0])
    np.testing.assert_array_equal(backlash(x, 1.0), [-2.0, 0.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(backlash(x, 0.0), x)
    # a drive-flank gap g delays that contact only: x − b − g beyond b + g, 0 before, the back flank unchanged
    np.testing.assert_array_equal(backlash(x, 1.0, 0.5), [-2.0, 0.0, 0.0, 0.0, 0.5])
    np.testing.assert_array_equal(backlash(x, 0.0, 1.0), [-3.0, -1.0, 0.0, 0.0, 1.0])


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_a_pair_with_a_gap_beyond_the_approach_carries_no_load(pair_23_84):
    """Unilateral contact per pair: with a 15 µm tip error (gaps up to 15 µm) and an approach of 5 µm, the mesh
    force is the sum over the pairs whose gap is below 5 µm of k_i (δ − g_i), never negative, and continuous in δ."""
    from jgear.faults import ProfileError

    mesh = MeshStiffness(pair_23_84, faults=(ProfileError("pinion", 15e-6, "tip"),), load=925.0)
    iface = MeshInterface(tabulate(mesh), 84 / 23)
    theta = jnp.linspace(0.0, 2 * jnp.pi / 23, 201)
    k, gap = (np.asarray(v) for v in iface.stiffness.contacts(theta))
    assert (k > 0).sum(-1).sum(-1).min() >= 1 and gap.max() > 5e-6  # some pair in mesh has a gap beyond the approach
    for delta in (5e-6, 30e-6):
        f = np.asarray(iface.force(theta, jnp.full(theta.shape, delta), jnp.zeros(theta.shape), 0.0))
        expected = (k * np.clip(delta - gap, 0.0, None)).sum((-1, -2))
        np.testing.assert_allclose(f, expected, rtol=1e-12, atol=1e-9 * expected.max())
        assert f.min() >= 0.0
    lo, hi = (np.asarray(iface.force(theta, jnp.full(theta.shape, d), jnp.zeros(theta.shape), 0.0))
              for d in (0.0, 1e-12))
    assert np.all(hi - lo <= k.sum((-1, -2)) * 1e-12 * (1 + 1e-9))  # no jump at first contact


def test_undamped_constant_stiffness_conserves_energy(pair_23_84):
    k = 4e8
    model = _torsional(ConstantStiffness(k), pair_23_84)
    y0 = model.initial_state() + jnp.array([1e-6, 0.0])
    periods = 1000
    duration = periods / float(model.mesh_frequency)
    r = eqx.filter_jit(lambda m: simulate(m, duration, 20000.0, y0=y0))(model)
    x, v = np.asarray(r.channels["dte"]), np.asarray(r.channels["dte_velocity"])
    me, F = float(model.equivalent_mass), float(model.load)
    energy = 0.5 * me * v**2 + 0.5 * k * x**2 - F * x
    oscillation = 0.5 * k * 1e-12
    assert np.ptp(energy) < 1e-3 * oscillation


def test_damped_constant_stiffness_matches_closed_form(pair_23_84):
    k, zeta = 4e8, 0.05
    model = _torsional(ConstantStiffness(k), pair_23_84, damping_ratio=zeta)
    r = eqx.filter_jit(lambda m: simulate(m, 0.004, 200000.0, y0=jnp.zeros(2)))(model)  # step load from rest
    t = np.asarray(r.time)
    w = math.sqrt(k / float(model.equivalent_mass))
    wd = w * math.sqrt(1 - zeta**2)
    x_ref = float(model.load) / k * (1 - np.exp(-zeta * w * t)
                                     * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)))
    np.testing.assert_allclose(r.channels["dte"], x_ref, atol=1e-6 * float(model.load) / k)


def test_quasi_static_dte_is_load_over_stiffness(pair_23_84):
    """At low speed the DTE follows F / k(θ): its mean is F·mean(1/k) (within 1 %). The simpler estimate "load / mean
    stiffness" differs from it by Jensen's inequality (about 7 % for this pair), so both are reported."""
    table = tabulate(MeshStiffness(pair_23_84))
    mesh = MeshInterface(table, 84 / 23)
    rpm = 30.0
    model = BendingTorsionPair(mesh, (0.22, 1.9), J, pair_23_84.base_radius, 1e8, 1e3, 925.0, rpm * 2 * math.pi / 60,
                               0.1, 0.0, 23)
    periods = 6
    duration = periods / float(model.mesh_frequency)
    r = eqx.filter_jit(lambda m: simulate(m, duration, 20000.0))(model)
    theta = float(model.speed) * np.asarray(r.time)
    k = np.asarray(table(theta))
    dte = np.asarray(r.channels["dte"])
    assert float(np.mean(dte)) == pytest.approx(float(np.mean(925.0 / k)), rel=1e-2)
    err = np.abs(dte * k / 925.0 - 1)
    # follows F/k except for the short free vibration each stiffness jump (tooth engagement) starts
    assert np.median(err) < 2e-3 and np.mean(err < 0.05) > 0.98
    assert abs(float(np.mean(dte)) * float(mesh.mean_stiffness()) / 925.0 - 1) < 0.1


def test_six_dof_starts_in_equilibrium_and_is_jittable(pair_23_84):
    mesh = MeshInterface(ConstantStiffness(4e8), 84 / 23)
    model = BendingTorsionPair(mesh, (0.22, 1.9), J, pair_23_84.base_radius, [[1e8, 2e7], [1e7, 1.2e8]], 1e3, 925.0,
                               SPEED, 0.05, 0.0, 23)
    y0 = model.initial_state()
    np.testing.assert_allclose(eqx.filter_jit(lambda m, y: m(0.0, y))(model, y0), 0.0, atol=1e-6)
    r = eqx.filter_jit(lambda m: simulate(m, 0.002, 51200.0))(model)
    assert bool(r.ok)
    np.testing.assert_allclose(r.channels["dynamic_mesh_force"], 925.0, rtol=1e-9)


def _spectrum(x, fs, window=True):
    x = np.asarray(x) - np.mean(x)
    w = np.hanning(x.size) if window else np.ones(x.size)
    X = np.abs(np.fft.rfft(x * w)) * 2 / w.sum()
    return np.fft.rfftfreq(x.size, 1 / fs), X


def test_eigenfrequencies_match_the_impulse_response(pair_23_84):
    from scipy.signal import find_peaks

    from jgear.dynamics import natural_frequencies

    mesh = MeshInterface(ConstantStiffness(4e8), 84 / 23)
    model = BendingTorsionPair(mesh, (0.22, 1.9), J, pair_23_84.base_radius, [1e8, 1.3e8], 1e2, 925.0, SPEED,
                               0.002, 0.0, 23)
    modes = natural_frequencies(model)
    assert modes.frequencies.size == 5  # 6 DOF minus the rigid rotation
    fs = 51200.0
    y0 = model.initial_state().at[6:].add(jnp.array([0.01, 0.01, 1.0, 0.01, 0.01, 0.1]))
    r = eqx.filter_jit(lambda m: simulate(m, 0.5, fs, y0=y0))(model)
    names = [f"{m}_{a}_displacement" for m in ("pinion", "gear") for a in ("x", "y")] + ["dte"]
    refined = []
    for name in names:  # spectral peaks of every channel, refined by parabolic interpolation of the log spectrum
        f, X = _spectrum(r.channels[name], fs)
        peaks, _ = find_peaks(X, height=X.max() * 1e-4, prominence=X.max() * 1e-4)
        for i in peaks:
            a, b, c = np.log(X[i - 1:i + 2])
            refined.append(f[i] + 0.5 * (a - c) / (a - 2 * b + c) * (f[1] - f[0]))
    refined = np.array(refined)
    for fn in modes.frequencies:
        assert np.min(np.abs(refined - fn)) / fn < 5e-3, (fn, refined)


def _cracked_model(pair, depth, support_damping=1e3):
    from jgear.faults import RootCrack

    mesh = MeshStiffness(pair, faults=(RootCrack("pinion", 0, depth),))
    return BendingTorsionPair(MeshInterface(tabulate(mesh), 84 / 23), (0.22, 1.9), J, pair.base_radius, 1e8,
                              support_damping, 925.0, SPEED, 0.05, 0.0, 23)


@pytest.mark.slow  # ~15-25 s: the default tier's 10 minutes (README, "Tests")
def test_crack_adds_sidebands_at_the_pinion_speed(pair_23_84):
    """Healthy: lines at n·f_m only; a cracked pinion tooth adds n·f_m ± k·f_pinion (in the DTE; an acceleration
    sampled without an anti-alias filter also carries the aliases of the mesh harmonics near the ~13 kHz mesh mode)."""
    fs, revs = 25600.0, 4
    f_p = SPEED / (2 * math.pi)
    duration = revs / f_p
    levels = {}
    for depth in (0.0, 2e-3):
        model = _cracked_model(pair_23_84, depth)
        r = eqx.filter_jit(lambda m: simulate(m, duration, fs, transient=0.02))(model)
        f, X = _spectrum(r.channels["dte"], fs, window=False)  # whole revolutions: every order on a bin
        at = lambda freq, f=f, X=X: X[np.argmin(np.abs(f - freq))]
        fm = 23 * f_p
        levels[depth] = (max(at(n * fm) for n in (1, 2, 3)),
                         max(at(n * fm + s * f_p) for n in (1, 2, 3) for s in (-1, 1)))
    (mesh0, side0), (mesh1, side1) = levels[0.0], levels[2e-3]
    assert side0 < 1e-3 * mesh0  # healthy: no sidebands (leakage only)
    assert side1 > 5e-3 * mesh1 and side1 > 10 * side0


@pytest.mark.slow  # minutes of compilation: the second tier (pytest -m slow)
def test_batch_equals_loop_and_gradient_matches_finite_differences(pair_23_84):
    depths = jnp.array([0.0, 1e-3, 2e-3])
    base = _cracked_model(pair_23_84, 1e-3)
    mesh0 = MeshStiffness(pair_23_84, faults=base.mesh.stiffness.mesh.faults)

    def rms(depth, k_support):
        mesh = eqx.tree_at(lambda m: m.faults[0].depth, mesh0, depth)
        model = eqx.tree_at(lambda m: (m.mesh.stiffness, m.support_stiffness), base,
                            (tabulate(mesh), base.support_stiffness * k_support))
        tight = diffrax.PIDController(rtol=1e-11, atol=1e-16)  # finite differences need the solver far below h
        a = simulate(model, 0.004, 25600.0, 0.0, AdaptiveStepping(controller=tight)).channels["pinion_y_acceleration"]
        return jnp.sqrt(jnp.mean(a**2))

    batch = jax.jit(jax.vmap(rms, in_axes=(0, None)))(depths, 1.0)
    loop = jnp.stack([jax.jit(rms)(d, 1.0) for d in depths])
    np.testing.assert_allclose(batch, loop, rtol=1e-6)  # to the solver tolerance (batched steps round differently)
    g = jax.jit(jax.grad(rms, argnums=(0, 1)))(1.5e-3, 1.0)
    for i, h in enumerate((1e-7, 1e-4)):
        args = [1.5e-3, 1.0]
        up, down = list(args), list(args)
        up[i] += h
        down[i] -= h
        fd = (jax.jit(rms)(*up) - jax.jit(rms)(*down)) / (2 * h)
        assert float(g[i]) == pytest.approx(float(fd), rel=1e-4)
