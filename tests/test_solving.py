"""Solving: jump times, the jump-aligned fixed grid, channel selection, bad input."""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.dynamics import BendingTorsionPair, ConstantStiffness, MeshInterface, TorsionalPair, aligned_grid, simulate
from jgear.errors import JGearError
from jgear.faults import RootCrack
from jgear.stiffness import MeshStiffness, tabulate

J = (4.86e-5, 3.51e-3)  # pinion and gear rotational inertias (kg m²)
SPEED = 1500 * 2 * math.pi / 60
FS = 51200.0


def _model(pair, depth=1.5e-3, damping_ratio=0.05, support=1e8):
    mesh = MeshStiffness(pair, faults=(RootCrack("pinion", 0, depth),))
    return BendingTorsionPair(MeshInterface(tabulate(mesh), 84 / 23), (0.22, 1.9), J, pair.base_radius, support, 1e3,
                              20.0 / float(pair.base_radius[0]), SPEED, damping_ratio, 0.0, 23)


def test_jump_times_are_where_the_stiffness_jumps(pair_23_84):
    model = _model(pair_23_84)
    table = model.mesh.stiffness
    t1 = 0.004
    jumps = model.jump_times(t1)
    assert jumps.size == 2 * int(np.floor(t1 * float(model.mesh_frequency))) + (jumps.size % 2)
    theta = SPEED * jumps
    step = np.asarray(table(jnp.asarray(theta + 1e-10))) - np.asarray(table(jnp.asarray(theta - 1e-10)))
    assert np.all(np.abs(step) > 5e7)  # a pair enters (+) or leaves (−): tens of percent of k
    # and nowhere else: between the jumps k changes by at most a small fraction per fine step
    fine = np.linspace(1e-9, SPEED * t1 - 1e-9, 8001)
    k = np.asarray(table(jnp.asarray(fine)))
    big = np.flatnonzero(np.abs(np.diff(k)) > 1e7)
    nearest = np.min(np.abs(fine[big][:, None] - theta[None, :]), axis=1)
    assert np.all(nearest < 2 * (fine[1] - fine[0]))


def test_jump_aligned_grid_matches_the_tight_adaptive_solution(pair_23_84):
    """Dopri8 on the grid with 2 steps per sample plus the jumps: ≤ 1e-5 relative RMS error of the acceleration
    against the adaptive solve at rtol 1e-12 (measured 7e-8); without the jumps on the grid it is far worse."""
    model = _model(pair_23_84)
    duration = 0.006
    jumps = model.jump_times(duration + 1 / FS)
    tight = diffrax.PIDController(rtol=1e-12, atol=1e-13, dtmin=1e-13)
    ref = eqx.filter_jit(lambda m: simulate(m, duration, FS, stepsize_controller=tight, jump_ts=jumps))(model)
    grid = eqx.filter_jit(lambda m: simulate(m, duration, FS, steps_per_sample=2, jump_ts=jumps))(model)
    blind = eqx.filter_jit(lambda m: simulate(m, duration, FS, steps_per_sample=2, jump_ts=np.zeros(0)))(model)
    err = lambda r: float(np.sqrt(np.mean((np.asarray(r.channels["pinion_y_acceleration"])
                                           - np.asarray(ref.channels["pinion_y_acceleration"])) ** 2)
                                  / np.mean(np.asarray(ref.channels["pinion_y_acceleration"]) ** 2)))
    assert err(grid) < 1e-5
    assert err(blind) > 100 * err(grid)
    assert bool(grid.ok)
    for name in ("dte", "dynamic_mesh_force", "pinion_x_velocity"):
        np.testing.assert_allclose(grid.channels[name], ref.channels[name], rtol=0,
                                   atol=1e-6 * float(np.abs(np.asarray(ref.channels[name])).max()))


@pytest.mark.slow  # minutes of compilation: the second tier (pytest -m slow)
def test_grid_batch_equals_loop_and_its_gradients_match_finite_differences(pair_23_84):
    """vmap over crack depths on the shared grid = one case at a time (bit for bit up to vectorised rounding); the
    gradient of the RMS acceleration w.r.t. support stiffness, mesh damping ratio and crack depth = central
    differences to 1e-4 (reverse mode, and forward mode with the bounded stage loop)."""
    base = _model(pair_23_84, 1e-3)
    duration = 0.003
    jumps = base.jump_times(duration + 1 / FS)
    mesh0 = base.mesh.stiffness.mesh

    def rms(p, solver=None):
        depth, k_support, zeta = p[0], p[1], p[2]
        mesh = eqx.tree_at(lambda m: m.faults[0].depth, mesh0, depth)
        model = eqx.tree_at(lambda m: (m.mesh.stiffness, m.support_stiffness, m.damping_ratio), base,
                            (tabulate(mesh), base.support_stiffness * k_support, zeta))
        a = simulate(model, duration, FS, steps_per_sample=2, jump_ts=jumps,
                     solver=solver).channels["pinion_y_acceleration"]
        return jnp.sqrt(jnp.mean(a**2))

    ps = jnp.array([[0.0, 1.0, 0.05], [1e-3, 1.0, 0.05], [2e-3, 1.0, 0.05]])
    batch = jax.jit(jax.vmap(rms))(ps)
    loop = jnp.stack([jax.jit(rms)(p) for p in ps])
    np.testing.assert_allclose(batch, loop, rtol=1e-12)
    p0 = jnp.array([1.5e-3, 1.0, 0.05])
    g = jax.jit(jax.grad(rms))(p0)
    bounded = diffrax.Dopri8(scan_kind="bounded")
    g_fwd = jax.jit(jax.jacfwd(lambda p: rms(p, bounded)))(p0)
    f = jax.jit(rms)
    for i, h in enumerate((1e-7, 1e-4, 1e-5)):
        e = jnp.zeros(3).at[i].set(h)
        fd = (f(p0 + e) - f(p0 - e)) / (2 * h)
        assert float(g[i]) == pytest.approx(float(fd), rel=1e-4), i
        assert float(g_fwd[i]) == pytest.approx(float(g[i]), rel=1e-9), i


def test_aligned_grid_holds_samples_and_jumps_with_little_padding(pair_23_84):
    """The chunked grid: every output time and every jump is a step boundary, each output is read at the end of the
    step that ends there, the steps between outputs are equal (2 per sample) or split at a jump, and the padding of
    the chunks costs under 3 % of the steps (the per-interval layout before it padded a third)."""
    model = _model(pair_23_84)
    transient, n = 0.002, 700  # not a whole number of chunks
    ts = transient + np.arange(n) / FS
    jumps = model.jump_times(ts[-1])
    grid = aligned_grid(ts, FS, 2, jumps, chunk=64)
    times, out = np.asarray(grid.times), np.asarray(grid.outputs)
    n_pre = int(np.ceil(transient * FS - 1e-9))
    assert grid.n_pre == n_pre and grid.n_out == n_pre + n
    read = np.take_along_axis(times, out, axis=1).ravel()[: grid.n_out - 1]
    np.testing.assert_array_equal(read, np.concatenate([np.linspace(0, transient, n_pre + 1)[1:], ts[1:]]))
    steps = np.unique(times)
    assert np.all(np.isin(jumps[jumps < ts[-1]], steps))
    np.testing.assert_array_equal(np.asarray(grid.at_jump), np.isin(times, jumps))
    h = np.diff(steps)
    plain = ~(np.isin(steps[:-1], jumps) | np.isin(steps[1:], jumps))
    interval = np.where(steps[:-1] < transient, transient / n_pre, 1 / FS)  # the transient: equal cuts of ~1/fs
    np.testing.assert_allclose(h[plain], 0.5 * interval[plain], rtol=1e-6)
    assert int(grid.steps) == steps.size - 1 == 2 * (grid.n_out - 1) + np.sum((jumps > 0) & (jumps < ts[-1]))
    assert grid.times.size - grid.times.shape[0] < 1.03 * int(grid.steps) + 2 * 64  # + the last chunk's tail
    with pytest.raises(ValueError, match="width"):
        aligned_grid(ts, FS, 2, jumps, width=grid.width - 1)


def test_simulate_rejects_bad_input(pair_23_84):
    model = _model(pair_23_84)
    with pytest.raises(JGearError, match="simulate.channels: unknown channel 'pinion_z_acceleration'"):
        simulate(model, 0.002, FS, channels=("pinion_z_acceleration",))
    with pytest.raises(JGearError, match=r"simulate.duration: must be at least one mesh period \(0.001739 s\)"):
        simulate(model, 0.001, FS)
    with pytest.raises(JGearError, match="simulate.sample_rate: must exceed twice mesh harmonic 50"):
        simulate(model, 0.002, FS, harmonics=50)
    with pytest.raises(JGearError, match="simulate.steps_per_sample"):
        simulate(model, 0.002, FS, steps_per_sample=2, stepsize_controller=diffrax.PIDController(rtol=1e-6, atol=1e-9))
    # inside jit the operating point is traced: the check runs with the solve
    with pytest.raises(Exception, match="simulate.duration: must be at least one mesh period"):
        eqx.filter_jit(lambda m: simulate(m, 0.001, FS))(model)
    mesh = MeshInterface(ConstantStiffness(3e8), 84 / 23)
    rb = pair_23_84.base_radius
    with pytest.raises(JGearError, match="pair.mass"):
        BendingTorsionPair(mesh, (0.0, 1.9), J, rb, 1e8, 1e3, 925.0, SPEED)
    with pytest.raises(JGearError, match="pair.inertia"):
        TorsionalPair(mesh, (4.86e-5, -1.0), rb, 925.0, SPEED)
    with pytest.raises(JGearError, match="support.stiffness"):
        BendingTorsionPair(mesh, (0.22, 1.9), J, rb, 0.0, 1e3, 925.0, SPEED)
    with pytest.raises(JGearError, match="support.damping"):
        BendingTorsionPair(mesh, (0.22, 1.9), J, rb, 1e8, -1.0, 925.0, SPEED)
    with pytest.raises(JGearError, match="parametric"):
        BendingTorsionPair(mesh, (0.22, 1.9), J, rb, 1e8, 1e3, 925.0, SPEED, parametric=True).jump_times(0.01)
