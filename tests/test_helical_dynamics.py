"""The 13-DOF helical gear system with housing and mixed-EHL friction (the pitted-helical-gear
paper's model, docs/references.md).

One batch of three cases is simulated once (jit and vmap, Tsit5 on the jump-aligned grid, 10 ms transient + 40 ms =
four pinion revolutions at 51.2 kHz): healthy (a pit of zero depth: bit for bit the healthy mesh) and special
ellipsoid pits 4 mm and 8 mm long along the contact line on pinion tooth 0.
"""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear.dynamics import (
    ConstantStiffness,
    GridStepping,
    HelicalHousingSystem,
    MeshInterface,
    MixedEHLFriction,
    aligned_grid,
    helical_example_pair,
    helical_example_system,
    hertz_line_pressure,
    linearised,
    simulate,
    xu_kahraman,
)
from jgear.errors import JGearError
from jgear.faults import EllipsoidPit
from jgear.stiffness import MeshStiffness, tabulate

FS, DURATION, TRANSIENT = 51200.0, 0.04, 0.01
SLICES = 8
LENGTHS = (0.0, 4e-3, 8e-3)  # pit extent along the contact line (the paper's "pitting length"); 0: healthy


def _pit(length):
    """Special ellipsoid on pinion tooth 0: centre 2.75 mm above the root (the active profile spans 0.98–4.49 mm),
    face position 6 mm, 2 mm along the profile, 0.3 mm deep (zero depth for the healthy case)."""
    return EllipsoidPit("pinion", 0, 2.75e-3, 6e-3, 2e-3, max(length, 4e-3), 3e-4 if length > 0 else 0.0)


@pytest.fixture(scope="module")
def batch():
    pair = helical_example_pair()
    meshes = [MeshStiffness(pair, n_slices=SLICES, faults=(_pit(L),)) for L in LENGTHS]
    stacked = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *meshes)
    tables = eqx.filter_jit(eqx.filter_vmap(lambda m: tabulate(m, 33)))(stacked)
    models = [helical_example_system(table=jax.tree_util.tree_map(lambda x, i=i: x[i], tables), pair=pair)
              for i in range(3)]
    model = jax.tree_util.tree_map(lambda *x: jnp.stack(x), *models)
    n = int(round(DURATION * FS))
    ts = TRANSIENT + np.arange(n) / FS
    grid = aligned_grid(ts, FS, 2, models[0].jump_times(TRANSIENT + n / FS))
    run = eqx.filter_jit(eqx.filter_vmap(
        lambda m: simulate(m, DURATION, FS, TRANSIENT, GridStepping(grid=grid, solver=diffrax.Tsit5()))))
    r = run(model)
    return models, {k: np.asarray(v) for k, v in r.channels.items()}, np.asarray(r.time[0])


def test_xu_kahraman_against_hand_value():
    """The Xu–Kahraman law (Xu, Kahraman, Anderson & Maddock 2007) written out by hand with math (P_h in GPa), and its
    plausibility table (rounded to 1e-4)."""
    b = (-8.916465, 1.03303, 1.036077, -0.354068, 2.812084, -0.100601, 0.752755, -0.390958, 0.620305)
    sr, ph, ve, nu, s, r = 0.5, 1.0, 10.0, 10.0, 0.3, 0.02
    x = sr * ph * math.log10(nu)
    f = b[0] + b[3] * x + b[4] * math.exp(-x) + b[8] * math.exp(s)
    hand = math.exp(f) * ph ** b[1] * sr ** b[2] * ve ** b[5] * nu ** b[6] * r ** b[7]
    assert float(xu_kahraman(sr, ph, ve, r, nu, s)) == pytest.approx(hand, rel=1e-12)
    assert hand == pytest.approx(0.0144, abs=5e-5)
    table = {(0.1, 0.5): 0.0041, (0.1, 1.5): 0.0096, (1.0, 0.5): 0.0145, (1.0, 1.5): 0.0108}
    for (sr, ph), mu in table.items():
        assert float(MixedEHLFriction(10.0, 0.3)(sr, ph, 10.0, 0.02)) == pytest.approx(mu, abs=5e-5)
    assert float(xu_kahraman(0.0, 1.0, 10.0, 0.02, 10.0, 0.3)) == 0.0  # pitch point: no friction
    # rougher → more friction (the pitting roughness change)
    assert float(xu_kahraman(0.5, 1.0, 10.0, 0.02, 10.0, 0.6)) > hand


def test_hertz_pressure_is_classical_line_contact():
    """p₀ = √(w E* / (π R)), 1/E* = 2(1 − ν²)/E (Johnson, Contact Mechanics, eq. 4.45)."""
    w, r, e, nu = 1.5e5, 7.7e-3, 2e11, 0.3
    e_star = e / (2 * (1 - nu**2))
    assert float(hertz_line_pressure(w, r, e, nu)) == pytest.approx(math.sqrt(w * e_star / (math.pi * r)), rel=1e-12)


def test_mesh_frequency_and_static_force():
    model = helical_example_system(table=ConstantStiffness(2.4e8))
    assert float(model.mesh_frequency) == pytest.approx(3400.0, rel=1e-12)  # n z₁ / 60, not the paper's "340 Hz"
    rb = float(model.pair.base_radius[0])
    assert float(model.static_force) == pytest.approx(100.0 / rb, rel=1e-12)
    assert float(model.static_force) == pytest.approx(3036.0, abs=1.0)  # not the paper's 54,647 N


def _hand_matrices(model, k_mesh):
    """M, C, K assembled from the connectivity (not from the vector field)."""
    p = model.pair
    a, bb = float(p.working_pressure_angle), float(p.base_helix_angle)
    r1, r2 = (float(v) for v in p.base_radius)
    im, ip, ig, il = (float(v) for v in model.inertia)
    mp, mg, mf = (float(v) for v in model.mass)
    M = np.diag([im, ip, ig, il, mp, mp, mp, mg, mg, mg, mf, mf, mf])
    K, C = np.zeros((13, 13)), np.zeros((13, 13))

    def spring(i, j, k, c):
        for mat, v in ((K, k), (C, c)):
            mat[i, i] += v
            if j is not None:
                mat[j, j] += v
                mat[i, j] -= v
                mat[j, i] -= v

    (k1, k2), (c1, c2) = np.asarray(model.coupling_stiffness), np.asarray(model.coupling_damping)
    spring(0, 1, k1, c1)
    spring(2, 3, k2, c2)
    C[0, 0] += float(model.motor_damping)
    for d in range(3):
        spring(4 + d, 10 + d, float(model.bearing_stiffness[0, d]), float(model.bearing_damping[0, d]))
        spring(7 + d, 10 + d, float(model.bearing_stiffness[1, d]), float(model.bearing_damping[1, d]))
        spring(10 + d, None, 4 * float(model.bolt_stiffness[d]), 4 * float(model.bolt_damping[d]))
    n = [math.cos(bb) * math.cos(a), math.cos(bb) * math.sin(a), math.sin(bb)]
    g = np.array([0, r1 * math.cos(bb), -r2 * math.cos(bb), 0, *n, *[-v for v in n], 0, 0, 0])
    K += k_mesh * np.outer(g, g)
    C += float(model.mesh_damping) * np.outer(g, g)
    return M, C, K


def test_linearised_eigenvalues_match_hand_assembled_matrices():
    """Independent check of the equations: eigenvalues of the autodiff-linearised vector field at the mean stiffness
    against [[0, I], [−M⁻¹K, −M⁻¹C]] from hand-assembled M, C, K."""
    k = 2.4e8
    model = helical_example_system(table=ConstantStiffness(k))
    assert model.friction is None
    a, _ = eqx.filter_jit(linearised)(model)
    M, C, K = _hand_matrices(model, k)
    minv = np.linalg.inv(M)
    ref = np.block([[np.zeros((13, 13)), np.eye(13)], [-minv @ K, -minv @ C]])
    np.testing.assert_allclose(np.asarray(a), ref, rtol=1e-10, atol=1e-9 * np.abs(ref).max())
    lam = np.sort_complex(np.linalg.eigvals(np.asarray(a)))
    lam_ref = np.sort_complex(np.linalg.eigvals(ref))
    np.testing.assert_allclose(lam, lam_ref, rtol=1e-7, atol=1e-6)
    f = np.sort(lam.imag[lam.imag > 1.0]) / (2 * np.pi)
    assert f.size == 12 and 200 < f[0] and f[-1] < 20000  # 12 vibration modes, plus the rigid rotation


def test_mean_mesh_force_is_static_force(batch):
    """Mean transverse mesh force = T/r_bp − ⟨M_g⟩/r_bg (the gear's torque balance under friction), within the
    friction loss of T/r_bp; the normal force is F_t / cos β_b.

    The sample mean of the force is biased: the stiffness is a staircase (every slice of every pair enters and leaves
    once per mesh cycle) and the 2048 samples see only 256 phases of the cycle (51.2 kHz / 3400 Hz = 256/17). That
    bias is the sample mean of k(Ω t) against its exact mean over a mesh period: −6.0e-5 with 8 slices, −2.2e-4 with
    6 (which is why a 6-slice run misses the plain 2e-4 check). With it removed, the balance holds to 3e-6 here and
    5e-5 with 6 slices (what is left: the transient of the slow motor and load torsional modes, and the bias of the
    dynamic part of the force)."""
    models, c, _ = batch
    m = models[0]
    ft = c["transverse_mesh_force"][0]
    rb2 = float(m.pair.base_radius[1])
    static = float(m.static_force)
    balance = static - c["gear_friction_moment"][0].mean() / rb2
    assert ft.mean() == pytest.approx(balance, rel=2e-4)
    assert ft.mean() == pytest.approx(static, rel=5e-3)
    table = m.mesh.stiffness
    k = eqx.filter_jit(lambda tb, th: jax.vmap(tb)(th))
    n = ft.size
    sampled = float(jnp.mean(k(table, m.speed * (TRANSIENT + jnp.arange(n) / FS))))
    exact = float(jnp.mean(k(table, (jnp.arange(2**16) + 0.5) / 2**16 * (2 * jnp.pi / m.pair.teeth[0]))))
    bias = sampled / exact - 1
    assert abs(bias) > 2e-5  # the staircase bias is there
    assert ft.mean() / balance - 1 == pytest.approx(bias, abs=3e-5)
    bb = float(m.pair.base_helix_angle)
    assert c["dynamic_mesh_force"][0].mean() == pytest.approx(ft.mean() / math.cos(bb), rel=1e-12)


def _spectrum(x):
    amp = np.abs(np.fft.rfft(x - x.mean())) * 2 / x.size
    return np.fft.rfftfreq(x.size, 1 / FS), amp


def test_mesh_frequency_dominates_healthy_spectrum(batch):
    _, c, _ = batch
    for name in ("dynamic_mesh_force", "housing_y_acceleration"):
        f, amp = _spectrum(c[name][0])
        assert f[np.argmax(amp)] == pytest.approx(3400.0, abs=1.0)


def _sidebands(x, orders=(1, 2, 3)):
    f, amp = _spectrum(x)
    idx = [int(round((3400.0 + s * k * 100.0) / (FS / x.size))) for k in orders for s in (-1, 1)]
    return float(np.sqrt(np.sum(amp[idx] ** 2))), float(amp[int(round(3400.0 / (FS / x.size)))])


def test_pitting_sidebands_grow_with_pit_length(batch):
    """Sidebands f_m ± k f_s (f_s = 100 Hz, k = 1…3) of the housing accelerations: absent when healthy, growing with
    the pit length."""
    _, c, _ = batch
    for axis in "xyz":
        side = [_sidebands(c[f"housing_{axis}_acceleration"][i])[0] for i in range(3)]
        mesh = _sidebands(c[f"housing_{axis}_acceleration"][0])[1]
        assert side[0] < 5e-3 * mesh and side[0] < 0.05 * side[1], axis
        assert side[0] < side[1] < side[2], (axis, side)


def _tooth0_in_mesh(models, t):
    """Where pinion tooth 0 (pair 34k) has a slice in contact, at the record's times t (s after the transient)."""
    table = models[0].mesh.stiffness
    theta = float(models[0].speed) * (t + TRANSIENT)
    w0, w1 = (float(v) for v in table.window)
    off = np.asarray(table.offsets)
    loc = np.mod(theta - w0, 2 * np.pi) + w0
    return (loc >= w0 + off.min()) & (loc < w1 + off.max())


def test_pitting_gives_periodic_housing_impulses(batch):
    """The pit's extra housing acceleration peaks once per pinion revolution, while tooth 0 is in mesh, with the same
    amplitude every revolution, larger for the longer pit."""
    models, c, t = batch
    on = _tooth0_in_mesh(models, t)
    rev = int(round(FS / 100.0))
    peaks = []
    for i in (1, 2):
        res = c["housing_y_acceleration"][i] - c["housing_y_acceleration"][0]
        amps = []
        for k in range(4):
            seg = slice(k * rev, (k + 1) * rev)
            j = np.argmax(np.abs(res[seg]))
            assert on[seg][max(j - 16, 0): j + 1].any()  # within 16 samples (1.1 mesh periods) of the engagement
            amps.append(np.abs(res[seg]).max())
        assert np.ptp(amps) < 0.1 * np.mean(amps)
        peaks.append(np.mean(amps))
    assert peaks[0] < peaks[1]


def test_friction_rises_in_pitted_region(batch):
    """Σ μ_i F_i is higher while the pitted tooth is in mesh (roughness S L/L_spall, load on fewer slices) and
    unchanged elsewhere (to the small vibration change)."""
    models, c, t = batch
    on = _tooth0_in_mesh(models, t)
    ff = c["friction_force"]
    rise = [ff[i][on].mean() / ff[0][on].mean() - 1.0 for i in (1, 2)]
    away = np.abs(ff[2][~on].mean() / ff[0][~on].mean() - 1.0)
    assert 0.0 < rise[0] < rise[1]
    assert away < 0.5 * rise[1]
    assert 0.005 < c["friction_coefficient"][0].mean() < 0.05  # μ of the Xu–Kahraman range


def test_bad_input_names_the_parameter():
    pair = helical_example_pair()
    table = ConstantStiffness(2e8)
    args = dict(mesh=MeshInterface(table, 52 / 34), pair=pair, inertia=(0.02, 2e-4, 1e-3, 0.05), mass=(0.3, 0.8, 10.0),
                coupling_stiffness=1e5, coupling_damping=1.0, bearing_stiffness=1e8, bearing_damping=1e3,
                bolt_stiffness=5e7, bolt_damping=1e3, torque=100.0, speed=628.0)
    HelicalHousingSystem(**args)
    with pytest.raises(JGearError, match="system.mass"):
        HelicalHousingSystem(**{**args, "mass": (0.3, -0.8, 10.0)})
    with pytest.raises(JGearError, match="system.bolt_stiffness"):
        HelicalHousingSystem(**{**args, "bolt_stiffness": 0.0})
    with pytest.raises(JGearError, match="system.friction"):
        HelicalHousingSystem(**{**args, "friction": MixedEHLFriction()})
    with pytest.raises(JGearError, match="friction.viscosity"):
        MixedEHLFriction(viscosity=-1.0)
