"""Total mesh stiffness: contact bookkeeping, exact mean, interpolant, slicing, and jit/vmap/grad."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.stiffness import MeshStiffness, tabulate


def _with(pair, name, value):
    value = jnp.asarray(value, dtype=float)
    if name == "bore_radius":
        return eqx.tree_at(lambda p: p.bore_radius, pair, pair.bore_radius * value)
    return eqx.tree_at(lambda p: getattr(p, name), pair, value)


call = eqx.filter_jit(lambda f, x: f(x))  # jit: eager op-by-op dispatch is slow


def test_pairs_in_contact_follow_contact_ratio(pair_23_84):
    mesh = MeshStiffness(pair_23_84)
    theta, k, pairs = eqx.filter_jit(lambda m: m.revolution(512))(mesh)
    eps = float(pair_23_84.transverse_contact_ratio)
    assert set(np.unique(pairs)) == {1, 2}
    # fraction of the revolution in double contact = ε_α − 1 (to the grid resolution)
    assert float((pairs == 2).mean()) == pytest.approx(eps - 1, abs=1.0 / 512)
    # periodic over one mesh period and over the revolution
    np.testing.assert_allclose(call(mesh, theta + 2 * math.pi), k, rtol=1e-12)
    np.testing.assert_allclose(call(mesh, theta[:512] + 2 * math.pi / 23), k[:512], rtol=1e-12)


def test_mean_is_the_integral_mean(pair_23_84):
    mesh = MeshStiffness(pair_23_84)
    # midpoint rule on a fine grid converges (first order at the jumps) to the Gauss–Legendre exact mean
    n = 23 * 20000
    theta = (np.arange(n) + 0.5) * 2 * math.pi / n
    assert float(call(mesh, theta).mean()) == pytest.approx(float(mesh.mean()), rel=2e-5)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_table_interpolant_matches_direct(pair_23_84):
    mesh = MeshStiffness(pair_23_84)
    table = tabulate(mesh)
    theta = np.random.default_rng(0).uniform(-20.0, 20.0, 4000)
    np.testing.assert_allclose(call(table, theta), call(mesh, theta), rtol=2e-7)
    # differentiable in θ: matches a central difference away from the jumps
    t0 = 0.05
    d = jax.grad(table)(t0)
    fd = (table(t0 + 1e-7) - table(t0 - 1e-7)) / 2e-7
    assert float(d) == pytest.approx(float(fd), rel=1e-5)


def test_slicing_with_zero_helix_equals_spur(pair_23_84):
    theta = np.linspace(0, 2 * math.pi / 23, 300)
    spur = call(MeshStiffness(pair_23_84), theta)
    sliced = call(MeshStiffness(pair_23_84, n_slices=7), theta)
    np.testing.assert_allclose(sliced, spur, rtol=1e-12)


@pytest.mark.parametrize("name, value",
                         [("young", 2.06e11)] + [pytest.param(*v, marks=pytest.mark.slow)  # the second tier
                                                 for v in (("face_width", 0.02), ("module", 2e-3),
                                                           ("bore_radius", 1.0))])
def test_gradients_match_central_differences(pair_23_84, name, value):
    def stats(v):
        mesh = MeshStiffness(_with(pair_23_84, name, v))
        return jnp.stack([mesh.mean(), mesh.revolution(16)[1].min()])

    f = jax.jit(stats)
    jac = jax.jit(jax.jacfwd(stats))(value)
    rev = jax.jit(jax.jacrev(stats))(value)
    h = 1e-4 * value
    fd = (f(value + h) - f(value - h)) / (2 * h)
    np.testing.assert_allclose(jac, fd, rtol=1e-5)
    np.testing.assert_allclose(rev, jac, rtol=1e-10)
    assert np.all(np.abs(fd) > 0)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_vmap_over_1000_face_widths_equals_loop(pair_23_84):
    widths = jnp.linspace(0.005, 0.05, 1000)

    @jax.jit
    def one(b):
        mesh = MeshStiffness(_with(pair_23_84, "face_width", b))
        return jnp.concatenate([mesh.mean()[None], mesh.revolution(4)[1]])

    batched = jax.jit(jax.vmap(one))(widths)
    looped = np.stack([np.asarray(one(b)) for b in widths])
    np.testing.assert_allclose(batched, looped, rtol=1e-13)


def test_no_recompilation_on_second_call(pair_23_84):
    traces = []

    @eqx.filter_jit
    def curve(mesh):
        traces.append(1)
        return mesh.revolution(8)[1]

    curve(MeshStiffness(pair_23_84))
    curve(MeshStiffness(_with(pair_23_84, "young", 2.1e11)))
    assert len(traces) == 1


def test_max_pairs_guard_inside_jit(pair_23_84):
    mesh = MeshStiffness(pair_23_84, max_pairs=1)
    with pytest.raises(Exception, match="max_pairs"):
        jax.block_until_ready(eqx.filter_jit(lambda m: m(0.1))(mesh))


def test_bounds_checked_inside_jit(pair_23_84):
    # a traced sweep that pushes the bore past the root circle must fail loudly, not return numbers
    f = jax.jit(lambda s: MeshStiffness(_with(pair_23_84, "bore_radius", s)).mean())
    assert np.isfinite(float(f(1.0)))
    with pytest.raises(Exception, match="bore_radius"):
        jax.block_until_ready(f(3.0))
