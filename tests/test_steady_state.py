"""The periodic steady state by parallel multiple shooting (jgear/dynamics/_steady_state.py) against the time-domain
fixed-grid solve after a long transient (the reference), its derivatives against central differences, and contact
loss reported, not hidden."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.case import build_mesh, build_model, example_case_path, load_case
from jgear.dynamics import GridStepping, MeshInterface, aligned_grid, mesh_harmonic, simulate, state_scale
from jgear.dynamics._mesh_interface import prepare
from jgear.dynamics._steady_state import periodic_steady_state

pytestmark = pytest.mark.slow  # compiles for about a minute per test on 2 cores

N = 4096  # samples per pinion revolution (1500 rpm: 102 kHz, 7.8 samples per period of the 13 kHz mesh mode)
SOLVER = diffrax.Tsit5(scan_kind="bounded")
CHANNELS = ("pinion_y_displacement", "gear_y_displacement", "pinion_y_acceleration", "dynamic_mesh_force", "dte")


@pytest.fixture(scope="module")
def example():
    case = load_case(example_case_path())
    model = prepare(build_model(case, *build_mesh(case)))
    period = 2 * np.pi / float(model.speed)  # one pinion revolution: the healthy mesh repeats 23 times in it
    return model, period, N / period


def _orbit_grid(model, t0, period, rate):
    ts = t0 + np.arange(N + 1) / rate
    jumps = model.mesh.jump_times(model.speed, ts[-1])
    return aligned_grid(ts, rate, 1, jumps[jumps > t0], chunk=128, start=ts[0])


def _orbit(model, grid, period):
    return periodic_steady_state(model, grid, SOLVER, model.initial_state(), state_scale(model, period))


def _orders(x, rate, t0):
    """Complex order coefficients of samples from t0 (phase referred to t = 0)."""
    q = np.arange(x.shape[0] // 2 + 1)
    return np.fft.rfft(x, axis=0) / x.shape[0] * np.exp(-2j * np.pi * q * rate / x.shape[0] * t0)[:, None]


def test_orbit_equals_the_time_domain_solve_after_a_long_transient(example):
    """The orbit's order coefficients at the first ten mesh harmonics (displacements, accelerations, the mesh force)
    equal those of the fixed-grid solve of the same steps after 5 revolutions of transient to 1e-6 of the harmonic,
    and the samples to 1e-6 of their range; one Newton step suffices (the pair in contact is affine in its
    state)."""
    model, period, rate = example
    t0 = 5 * period
    grid = _orbit_grid(model, t0, period, rate)
    orbit = eqx.filter_jit(_orbit)(model, grid, period)
    assert int(orbit.result) == 0 and int(orbit.iterations) == 1 and float(orbit.residual) < 1e-9
    ref = simulate(model, N / rate, rate, t0, GridStepping(steps_per_sample=1, solver=SOLVER))
    ts = t0 + np.arange(N) / rate
    mine = model.channels(jnp.asarray(ts), orbit.ys)
    q = 23 * np.arange(1, 11)
    for name in CHANNELS:
        a = _orders(np.asarray(mine[name])[:, None], rate, t0)[q, 0]
        b = _orders(np.asarray(ref.channels[name])[:, None], rate, t0)[q, 0]
        rel = np.abs(a - b) / np.abs(b)
        assert np.max(rel) < 1e-6, (name, rel)
        assert np.max(np.abs(np.asarray(mine[name]) - np.asarray(ref.channels[name]))) < 1e-6 * np.ptp(
            np.asarray(ref.channels[name]))


def test_orbit_derivatives_equal_central_differences(example):
    """d/dξ and d/dF of the pinion y displacement's first and tenth mesh harmonics: forward mode and reverse mode
    through the orbit agree with each other and with central differences of the orbit itself (to 1e-7)."""
    model, period, rate = example
    t0 = 0.0
    grid = _orbit_grid(model, t0, period, rate)
    scale = state_scale(model, period)

    def harmonics(p):
        m = eqx.tree_at(lambda m: (m.damping_ratio, m.load), model, (p[0], p[1]))
        st = periodic_steady_state(m, grid, SOLVER, m.initial_state(), scale)
        c = jnp.fft.rfft(st.ys[:, 1]) / N
        return jnp.stack([jnp.abs(c[23]), jnp.abs(c[230])]) * 1e9  # nm

    f = eqx.filter_jit(harmonics)
    p0 = jnp.asarray([float(model.damping_ratio), float(model.load)])
    jac_fwd = np.asarray(eqx.filter_jit(jax.jacfwd(harmonics))(p0))
    jac_rev = np.asarray(eqx.filter_jit(jax.jacrev(harmonics))(p0))
    np.testing.assert_allclose(jac_rev, jac_fwd, rtol=1e-9, atol=1e-12 * np.abs(jac_fwd).max())
    for k in range(2):  # 4th-order central differences, steps of 1e-3 (the orbits are exact to ~1e-12 only)
        dp = jnp.zeros(2).at[k].set(1e-3 * p0[k])
        g = lambda x: np.asarray(f(x))
        fd = (8 * (g(p0 + dp) - g(p0 - dp)) - (g(p0 + 2 * dp) - g(p0 - 2 * dp))) / (12 * float(dp[k]))
        np.testing.assert_allclose(jac_fwd[:, k], fd, rtol=1e-7)


def test_contact_loss_is_reported(example):
    """A half backlash of 5 µm, a light load and a 3 µm mesh-order transmission error (the teeth separate): the
    step maps are piecewise affine and Newton from the in-contact orbit does not converge; the result code says so
    and the residual stays above the tolerance (never a silent wrong orbit)."""
    model, period, rate = example
    mesh = model.mesh
    te = (mesh_harmonic("pinion", 23, 3e-6, 0.0),)
    mesh = MeshInterface(mesh.stiffness, mesh.ratio, 5e-6, te, mesh.mean)
    light = eqx.tree_at(lambda m: (m.load, m.mesh), model, (jnp.asarray(0.05 * float(model.load)), mesh))
    t0 = 5 * period
    ref = simulate(light, N / rate, rate, t0, GridStepping(steps_per_sample=1, solver=SOLVER))
    defl = np.asarray(ref.channels["dte"])
    assert defl.min() < float(light.mesh.half_backlash) < defl.max()  # the teeth do separate
    orbit = eqx.filter_jit(_orbit)(light, _orbit_grid(light, t0, period, rate), period)
    assert int(orbit.result) == int(diffrax.RESULTS.max_steps_reached._value) and float(orbit.residual) > 1e-9
