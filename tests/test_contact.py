"""Loaded contact with profile deviations: load sharing against a root finder, zero errors = healthy, tip relief,
profile errors (monotone, gradients), thermal deviation and Blok's flash temperature."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import brentq

from jgear.faults import ProfileError, ThermalProfileError, TipRelief, blok_flash_temperature, tool_error_amplitude
from jgear.stiffness import MeshStiffness, severity_sweep, share_load

rev = eqx.filter_jit(lambda m, pp=64: m.revolution(pp))
contact = eqx.filter_jit(lambda m, t: m.loaded_contact(t))


def _load(pair, torque=20.0):
    return torque / float(pair.base_radius[0])


def test_share_load_matches_root_finder():
    rng = np.random.default_rng(1)
    for _ in range(200):
        n = rng.integers(1, 7)
        k = rng.uniform(1e7, 3e8, n) * (rng.uniform(size=n) > 0.2)
        if not k.any():
            k[0] = 1e8
        g = rng.uniform(0.0, 20e-6, n)
        F = rng.uniform(10.0, 5000.0)
        sol = share_load(k, g, F)
        phi = lambda d, k=k, g=g, F=F: np.sum(k * np.maximum(d - g, 0.0)) - F
        ref = brentq(phi, g[k > 0].min(), g.max() + F / k[k > 0].sum() + 1e-3, xtol=1e-20, rtol=1e-15)
        assert float(sol.approach) == pytest.approx(ref, rel=1e-9)
        loads = np.asarray(sol.loads)
        assert np.all(loads >= 0) and loads.sum() == pytest.approx(F, rel=1e-12)
        assert np.all(loads[k == 0] == 0)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_zero_error_equals_healthy_and_loads_balance(pair_23_84):
    F = _load(pair_23_84)
    healthy = MeshStiffness(pair_23_84)
    zero = MeshStiffness(pair_23_84, faults=(ProfileError("pinion", 0.0), TipRelief("gear", 0.0, 1e-3)), load=F)
    theta, k0, _ = rev(healthy)
    _, k, _ = rev(zero)
    np.testing.assert_allclose(k, k0, rtol=1e-15)
    assert np.array_equal(np.asarray(zero(theta[:20])), np.asarray(healthy(theta[:20])))  # eager: bit for bit
    c = contact(zero, theta)
    np.testing.assert_allclose(c.approach, F / k0, rtol=1e-12)  # δ = F / k
    np.testing.assert_allclose(c.tangent, k0, rtol=1e-12)
    relief = MeshStiffness(pair_23_84, faults=(TipRelief("pinion", 10e-6, 1e-3), TipRelief("gear", 10e-6, 1e-3)),
                           load=F)
    c = contact(relief, theta)
    np.testing.assert_allclose(c.loads.sum(-1), F, rtol=1e-12)
    assert float(c.loads.min()) >= 0.0


@pytest.mark.slow  # ~13-15 s: the default tier's 10 minutes (README, "Tests")
def test_tip_relief_softens_double_contact_and_smooths_the_handover(pair_23_84):
    p = pair_23_84
    F = _load(p)
    per = 512
    healthy = MeshStiffness(p)
    relief = MeshStiffness(p, faults=(TipRelief("pinion", 10e-6, 1e-3), TipRelief("gear", 10e-6, 1e-3)), load=F)
    _, k0, n0 = rev(healthy, per)
    _, k, _ = rev(relief, per)
    k0, k, n0 = (np.asarray(v)[:per] for v in (k0, k, n0))  # one mesh period
    double, single = n0 == 2, n0 == 1
    assert np.all(k[double] <= k0[double] * (1 + 1e-12))
    assert np.mean(k[double]) < 0.95 * np.mean(k0[double])  # the relieved tips carry less: softer double contact
    np.testing.assert_allclose(k[single], k0[single], rtol=1e-12)  # single contact lies below the relief
    # no engagement jump: the largest step between neighbours halves with the grid (continuous curve), whereas
    # the healthy curve's jumps stay
    def largest_step(m, per):
        k = np.asarray(rev(m, per)[1])[:per]
        return np.max(np.abs(np.diff(np.r_[k, k[0]])))

    assert largest_step(relief, 2 * per) < 0.6 * largest_step(relief, per)
    assert largest_step(healthy, 2 * per) > 0.95 * largest_step(healthy, per)
    assert largest_step(relief, per) < 0.1 * largest_step(healthy, per)
    # relief removes material: the loaded transmission error is never below the rigid-profile one, and is above it
    # in double contact, where the relieved tips take less load
    te = np.asarray(contact(relief, jnp.arange(per) * (2 * math.pi / 23 / per)).approach)
    assert np.all(te >= F / k0 * (1 - 1e-12))
    assert np.mean(te[double] - F / k0[double]) > 0.05 * np.mean(F / k0[double])


@pytest.mark.parametrize("shape", ["tip", "root", "convex", "concave"])
def test_profile_error_softens_monotonically(pair_23_84, shape):
    F = _load(pair_23_84)
    mesh = MeshStiffness(pair_23_84, faults=(ProfileError("pinion", 1e-6, shape),), load=F)
    amps = np.sort(np.random.default_rng(4).uniform(0, 20e-6, 12))
    _, k = severity_sweep(mesh, lambda m: m.faults[0].amplitude, amps)
    k = np.asarray(k)
    assert np.all(np.diff(k, axis=0) <= 1e-9 * k.max())
    # strictly softer while the second pair still closes its gap; once the error exceeds the deflection the
    # mesh runs on one pair at a time and the curve stops changing
    m = k.mean(-1)
    assert np.all(np.diff(m) <= 1e-12 * m[0]) and m[1] < m[0]


def test_transmission_error_gradient_matches_finite_difference(pair_23_84):
    F = _load(pair_23_84)
    mesh = MeshStiffness(pair_23_84, faults=(ProfileError("pinion", 4e-6, "tip"), TipRelief("gear", 6e-6, 1.2e-3)),
                         load=F)
    theta = jnp.linspace(-0.1, 0.1, 9)  # double and single contact around the pitch point

    @jax.jit
    def te(amps):
        m = eqx.tree_at(lambda m: (m.faults[0].amplitude, m.faults[1].amount), mesh, (amps[0], amps[1]))
        return m.loaded_contact(theta).approach

    a = jnp.array([4e-6, 6e-6])
    jac = jax.jacfwd(te)(a)
    for i in range(2):
        h = jnp.zeros(2).at[i].set(1e-11)
        fd = (te(a + h) - te(a - h)) / 2e-11
        np.testing.assert_allclose(jac[:, i], fd, rtol=1e-5, atol=1e-9)
    assert float(jnp.abs(jac).max()) > 0.1


def test_per_tooth_profile_errors_act_on_their_tooth(pair_23_84):
    F = _load(pair_23_84)
    amp = np.zeros(23)
    amp[5] = 8e-6
    mesh = MeshStiffness(pair_23_84, faults=(ProfileError("pinion", amp, "convex"),), load=F)
    theta, k, _ = rev(mesh)
    k0 = rev(MeshStiffness(pair_23_84))[1]
    changed = np.flatnonzero(np.abs(np.asarray(k - k0)) > 1e-9 * float(k0.max()))
    pitch = 2 * math.pi / 23
    start, end = (float(v) for v in pair_23_84.contact_window)
    loc = np.asarray(theta)[changed] - 5 * pitch
    assert changed.size > 0 and np.all((loc >= start - 1e-12) & (loc < end))


def test_thermal_deviation_and_flash_temperature(pair_23_84):
    mesh = MeshStiffness(pair_23_84)
    geom = mesh.member_geometry(0)
    xi = jnp.linspace(0, 1, 5)
    th = ThermalProfileError("pinion", 40.0, 0.0)
    d = th.deviation(geom, xi, jnp.zeros(5, int))
    assert np.all(np.asarray(d) < 0)  # expansion adds material
    np.testing.assert_allclose(ThermalProfileError("pinion", 80.0).deviation(geom, xi, jnp.zeros(5, int)), 2 * d)
    # Blok: 1.11 μ w |v1 − v2| / (B (√v1 + √v2) √b), here by hand
    t = blok_flash_temperature(0.05, 46250.0, 3.0, 2.0, 1e-4, 1.35e4)
    assert float(t) == pytest.approx(1.11 * 0.05 * 46250.0 / (1.35e4 * (math.sqrt(3) + math.sqrt(2)) * 0.01))
    assert float(tool_error_amplitude(3e-6, 4e-6)) == pytest.approx(5e-6)
    F = _load(pair_23_84)
    hot = MeshStiffness(pair_23_84, faults=(th, ThermalProfileError("gear", 40.0)), load=F)
    k = rev(hot)[1]
    assert np.all(np.isfinite(np.asarray(k)))
