"""Torsional trains (the profile-error papers) and the four-inertia drive with gear errors (Lees, Friswell & Litak
2011): known answers."""

import math

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg

from jgear.dynamics import (
    AdaptiveStepping,
    ApproximateConstraintDrive,
    ConstantStiffness,
    FourierGearError,
    MeshInterface,
    TorsionalPair,
    boiler_feed_pump,
    four_inertia_drive,
    natural_frequencies,
    simulate,
    two_inertia_pair,
    two_stage_train,
)
from jgear.dynamics._four_inertia import BOILER_FEED_PUMP
from jgear.errors import JGearError
from jgear.stiffness import MeshStiffness, tabulate

J = (4.86e-5, 3.51e-3)  # pinion and gear rotational inertias (kg m²)
SPEED = 1500 * 2 * math.pi / 60


def test_free_two_inertia_pair_equals_the_line_of_action_model(pair_23_84):
    """With no shaft springs the coupled two-inertia form is the torsional pair of the spur profile-error paper
    (backlash, time-varying stiffness): the same DTE from a different set of coordinates."""
    mesh = MeshInterface(tabulate(MeshStiffness(pair_23_84)), 84 / 23, 2e-6)
    rb = pair_23_84.base_radius
    loa = TorsionalPair(mesh, J, rb, 20.0 / float(rb[0]), SPEED, 0.05, 23)
    coupled = two_inertia_pair(mesh, J, rb, 20.0, SPEED, 23, 0.05)
    duration = 4 / float(loa.mesh_frequency)
    a = eqx.filter_jit(lambda m: simulate(m, duration))(loa)
    b = eqx.filter_jit(lambda m: simulate(m, duration))(coupled)
    dte = np.asarray(a.channels["dte"])
    np.testing.assert_allclose(b.channels["dte"], dte, atol=1e-6 * np.ptp(dte) + 1e-6 * np.abs(dte).max())
    np.testing.assert_allclose(b.channels["dynamic_mesh_force"], a.channels["dynamic_mesh_force"], rtol=1e-5, atol=1e-3)


def test_two_inertia_with_shafts_natural_frequencies(pair_23_84):
    """Eigen-analysis of the linearised model = the generalised eigenproblem of K = [[k_θ1 + k r1², −k r1 r2],
    [−k r1 r2, k_θ2 + k r2²]], M = diag(I₁, I₂)."""
    k, kt = 3.5e8, (2e3, 5e4)
    rb = np.asarray(pair_23_84.base_radius)
    model = two_inertia_pair(MeshInterface(ConstantStiffness(k), 84 / 23), J, rb, 20.0, SPEED, 23, 0.0, kt)
    kmat = np.array([[kt[0] + k * rb[0] ** 2, -k * rb[0] * rb[1]], [-k * rb[0] * rb[1], kt[1] + k * rb[1] ** 2]])
    ref = np.sqrt(scipy.linalg.eigh(kmat, np.diag(J), eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(natural_frequencies(model).frequencies, ref, rtol=1e-10)


def _two_stage(pair, k=(3.5e8, 4.0e8), damping=(0.0, 0.0), errors=((), ())):
    meshes = tuple(MeshInterface(ConstantStiffness(kk), 84 / 23, 0.0, e) for kk, e in zip(k, errors))
    rb = np.asarray(pair.base_radius)
    return two_stage_train(meshes, (4.86e-5, 3.51e-3, 4.86e-5, 3.51e-3), (rb, rb), (23, 23), 20.0, SPEED, 1e4,
                           damping[1], damping[0])


def test_two_stage_train_modes_speeds_and_equilibrium(pair_23_84):
    model = _two_stage(pair_23_84)
    rb = np.asarray(pair_23_84.base_radius)
    # nominal speeds: the intermediate shaft turns at Ω/i, the output at Ω/i²
    np.testing.assert_allclose(model.speeds, SPEED * np.array([1, 23 / 84, 23 / 84, (23 / 84) ** 2]), rtol=1e-14)
    np.testing.assert_allclose(model.mesh_frequencies, [23 * SPEED / (2 * np.pi), 23 * SPEED * 23 / 84 / (2 * np.pi)])
    # the static equilibrium is a fixed point of the constant-stiffness train
    y0 = model.initial_state()
    assert float(jnp.abs(model(0.0, y0)).max()) < 1e-9 * 20.0 / 4.86e-5
    # modes: K from the two meshes and the shaft, free train (one rigid mode dropped)
    g1 = np.array([rb[0], -rb[1], 0, 0])
    g2 = np.array([0, 0, rb[0], -rb[1]])
    s = np.array([0, 1, -1, 0])
    kmat = 3.5e8 * np.outer(g1, g1) + 4.0e8 * np.outer(g2, g2) + 1e4 * np.outer(s, s)
    lam = scipy.linalg.eigh(kmat, np.diag([4.86e-5, 3.51e-3, 4.86e-5, 3.51e-3]), eigvals_only=True)
    ref = np.sqrt(lam[1:]) / (2 * np.pi)
    np.testing.assert_allclose(natural_frequencies(model).frequencies, ref, rtol=1e-9)


def test_two_stage_undamped_energy_is_conserved(pair_23_84):
    """Constant stiffness, no damping: kinetic + elastic − work of the torques is constant."""
    model = _two_stage(pair_23_84)
    y0 = model.initial_state().at[0].add(2e-4)  # pinion 1 turned against the rest: no rigid-body drift
    duration = 200 / float(model.mesh_frequency)
    tight = diffrax.PIDController(rtol=1e-10, atol=1e-14)  # the drift scales with the tolerance (1e-8: 1.5e-5)
    r = eqx.filter_jit(lambda m: simulate(m, duration, 51200.0, 0.0, AdaptiveStepping(controller=tight), y0=y0))(model)
    q = np.stack([r.channels[f"inertia{i}_angle"] for i in range(4)], 1)
    v = np.stack([r.channels[f"inertia{i}_angular_velocity"] for i in range(4)], 1)
    rb = np.asarray(pair_23_84.base_radius)
    d1, d2 = rb[0] * q[:, 0] - rb[1] * q[:, 1], rb[0] * q[:, 2] - rb[1] * q[:, 3]
    energy = (0.5 * (v**2 * np.array([4.86e-5, 3.51e-3, 4.86e-5, 3.51e-3])).sum(1) + 0.5 * 3.5e8 * d1**2
              + 0.5 * 4.0e8 * d2**2 + 0.5 * 1e4 * (q[:, 1] - q[:, 2]) ** 2 - q @ np.asarray(model.torque))
    rb1 = float(rb[0])
    oscillation = 0.5 * 3.5e8 * (rb1 * 2e-4) ** 2
    assert np.ptp(energy) < 1e-6 * oscillation


@pytest.mark.slow  # ~15-25 s: the default tier's 10 minutes (README, "Tests")
def test_two_stage_responds_more_than_one_stage_to_the_same_error(pair_23_84):
    """Profile-error papers: the same transmission error (2 µm at the mesh frequency) on both meshes of a two-stage
    train gives a larger vibration at the output than one stage alone, because the excitations cascade through the
    intermediate shaft. That needs a shaft that couples the stages (here 2e5 N m/rad, a 40 mm shaft 100 mm long);
    with a soft one (1e3 N m/rad) the stages decouple and stage 1 behaves as the single pair."""
    table = tabulate(MeshStiffness(pair_23_84))
    rb = np.asarray(pair_23_84.base_radius)
    mesh = MeshInterface(table, 84 / 23, 0.0, (FourierGearError("pinion", (23,), (2e-6,)),))
    single = two_inertia_pair(mesh, J, rb, 20.0, SPEED, 23, 0.05)
    duration = 23 * 2 / float(single.mesh_frequency)
    run = eqx.filter_jit(lambda m: simulate(m, duration, transient=0.02))
    a = run(single).channels
    std = lambda c, k: float(np.std(np.asarray(c[k])))
    for shaft, more in ((2e5, True), (1e3, False)):
        b = run(two_stage_train((mesh, mesh), J + J, (rb, rb), (23, 23), 20.0, SPEED, shaft, 1.0, 0.05)).channels
        if more:
            assert std(b, "inertia3_angular_acceleration") > 1.2 * std(a, "inertia1_angular_acceleration")
            assert std(b, "stage2_dynamic_mesh_force") > 1.2 * std(a, "dynamic_mesh_force")
        else:
            assert std(b, "stage1_dte") == pytest.approx(std(a, "dte"), rel=1e-2)


def test_train_rejects_bad_input(pair_23_84):
    mesh = MeshInterface(ConstantStiffness(3e8), 84 / 23)
    rb = pair_23_84.base_radius
    with pytest.raises(JGearError, match="train.inertia"):
        two_inertia_pair(mesh, (0.0, 1e-3), rb, 20.0, SPEED, 23)
    with pytest.raises(JGearError, match="train.shaft_damping"):
        two_inertia_pair(mesh, J, rb, 20.0, SPEED, 23, 0.05, (1e3, 1e3), (-1.0, 0.0))
    with pytest.raises(JGearError, match="stage.damping_ratio"):
        two_inertia_pair(mesh, J, rb, 20.0, SPEED, 23, -0.1)
    with pytest.raises(JGearError, match="drive.shaft_stiffness"):
        ApproximateConstraintDrive((1.0, 1.0, 1.0, 1.0), (0.1, 0.2), (10, 20), (1e6, 0.0), (1.0, 1.0))


# --- Lees, Friswell & Litak 2011: the four-inertia drive ---------------------------------------------------------

P = BOILER_FEED_PUMP
RB = tuple(0.5 * P["module"] * z * math.cos(math.radians(20.0)) for z in P["teeth"])
# samples per hunting period 113/45 s: an integer, so every line of the periodic response is bin-centred
FS = 45 * 128.0
HUNT = 113 / 45.0  # gear 2 turns 113 times and gear 3 57 times: the period of the whole response


def _lines(response, channel="shaft1_twist"):
    x = np.asarray(response.channels[channel])
    amp = np.abs(np.fft.rfft(x - x.mean())) * 2 / x.size
    return lambda f: amp[int(round(f * HUNT))]


def _common(errors, parametric=True):
    return dict(inertia=P["inertia"], base_radius=RB, teeth=P["teeth"], shaft_stiffness=P["shaft_stiffness"],
                shaft_damping=P["shaft_damping"], errors=errors, torque=P["torque"], speed=2 * np.pi * 45.0,
                ground_damping=P["ground_damping"], parametric=parametric)


def test_constraint_form_without_parametric_terms_is_the_seed_linear_model():
    """b = R₂/R₃ constant: the linearised state matrix is M⁻¹[K C] of the paper's eq. (4), γ = R₂/R₃."""
    m = boiler_feed_pump("constraint", parametric=False)
    g = RB[0] / RB[1]
    i1, i2, i3, i4 = P["inertia"]
    k1, k2 = P["shaft_stiffness"]
    c1, c2 = P["shaft_damping"]
    g1, g4 = P["ground_damping"]
    # in own-sense angles (θ₄ = −q₄) the paper's +γk₂ coupling reads −γk₂
    M = np.diag([i1, i2 + g**2 * i3, i4])
    K = np.array([[k1, -k1, 0], [-k1, k1 + g**2 * k2, -g * k2], [0, -g * k2, k2]])
    C = np.array([[c1 + g1, -c1, 0], [-c1, c1 + g**2 * c2, -g * c2], [0, -g * c2, c2 + g4]])
    m0 = eqx.tree_at(lambda d: d.errors, m, ())
    a = np.asarray(jax.jacfwd(lambda y: m0(0.3, y))(jnp.zeros(6)))
    np.testing.assert_allclose(a[3:, :3], -np.linalg.solve(M, K), rtol=1e-12)
    np.testing.assert_allclose(a[3:, 3:], -np.linalg.solve(M, C), rtol=1e-12, atol=1e-14)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_constraint_form_matches_the_finite_stiffness_form_with_a_stiff_mesh():
    """Lees' linearised constraint (derived here by Lagrange with a rheonomic constraint) against the independent
    finite-stiffness form (errors at the actual angles, potential ½k w²): the combination lines agree within 2 %
    when the mesh mode (3.6 kHz) is far above the error harmonics."""
    errors = tuple(FourierGearError.from_tooth_phase(mem, (1, 3), [0.05, 0.02], [0.0, 0.7], r, n)
                   for mem, r, n in zip(("pinion", "gear"), RB, P["teeth"]))
    constraint = ApproximateConstraintDrive(**_common(errors))
    finite = four_inertia_drive(mesh_stiffness=2e10, mesh_damping_ratio=0.05, **_common(errors))
    run = eqx.filter_jit(lambda m: simulate(m, HUNT, FS, transient=1.0, stepping=AdaptiveStepping(max_steps=400_000)))
    a, b = _lines(run(constraint)), _lines(run(finite))
    f2, f3 = 45.0, 45.0 * 57 / 113
    for f in (f2, f3, 3 * f3, f2 - f3, f2 + f3, f2 + 3 * f3):
        assert a(f) == pytest.approx(b(f), rel=2e-2), f
    assert a(f2 + f3) > 1e-4 * a(f2)  # a real line (8.5e-4 of the 45 Hz line), far above the solver noise (1e-12)


@pytest.mark.slow  # end-to-end, minutes: the second tier (pytest -m slow)
def test_boiler_feed_pump_combination_frequencies_need_the_parametric_terms():
    """Lees, Friswell & Litak 2011, Figs. 5 and 6: lines at the shaft speeds 45 Hz and 22.7 Hz both ways; combination
    frequencies (m·45 ± n·22.7 Hz, not harmonics of either shaft) with the parametric terms on, none with them off."""
    # long adaptive runs (hundreds of thousands of steps): compiled with XLA's full optimisation, which the suite's
    # conftest otherwise turns off to save compile time
    stepping = AdaptiveStepping(controller=diffrax.PIDController(rtol=1e-8, atol=1e-12), max_steps=400_000)
    run = eqx.filter_jit(lambda m: simulate(m, HUNT, FS, transient=1.0, stepping=stepping),
                         compiler_options={"xla_backend_optimization_level": 3})
    f2, f3 = 45.0, 45.0 * 57 / 113
    assert f3 == pytest.approx(22.7, abs=5e-3)
    levels = {}
    for parametric in (True, False):
        line = _lines(run(boiler_feed_pump("constraint", parametric)))
        levels[parametric] = line
        assert line(f2) > 1e-5 and line(f3) > 3e-6  # the shaft lines dominate the low-frequency spectrum
    for f in (f2 - f3, f2 + f3):
        assert levels[True](f) > 1e-4 * levels[True](f2)  # present
        assert levels[False](f) < 1e-7 * levels[False](f2)  # absent (solver noise)
