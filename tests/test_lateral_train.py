"""The multi-stage lateral–torsional train with bearings and housing (LateralTorsionalTrain, build_train), each against
something independent: hand-built M and K, the torque balance, the 6-DOF pair, finite differences."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg

import jgear
from jgear.case import build_train
from jgear.dynamics import (
    BendingTorsionPair,
    ConstantStiffness,
    GridStepping,
    Housing,
    LateralTorsionalTrain,
    MeshInterface,
    MeshStage,
    eccentricity,
    mesh_harmonic,
    natural_frequencies,
    simulate,
)
from jgear.errors import CaseError, JGearError
from jgear.stiffness import AbstractMeshStiffness, MeshStiffness, tabulate

SPEED = 2400 * 2 * math.pi / 60  # input, rad/s
RB = ((0.0150, 0.0451), (0.0226, 0.0376))  # base radii (pinion, gear) of the two stages, m
MASS = ((0.45, 4.3), (1.1, 2.9))  # kg
INERTIA = ((2.6e-4, 2.1e-2), (1.3e-3, 1.0e-2))  # kg m^2
TEETH = ((32, 96), (48, 80))


class SmoothStiffness(AbstractMeshStiffness):
    """k(θ) = k̄ (1 + ε cos zθ): a time-varying mesh without jumps, so a sampled mean is spectrally exact."""

    mean_k: jax.Array
    depth: jax.Array
    teeth: int = eqx.field(static=True)

    def __init__(self, mean_k, depth, teeth):
        self.mean_k, self.depth, self.teeth = jnp.asarray(mean_k), jnp.asarray(depth), int(teeth)

    def contacts(self, theta):
        k = self.mean_k * (1.0 + self.depth * jnp.cos(self.teeth * jnp.asarray(theta)))
        return k[..., None, None], jnp.zeros(jnp.shape(theta) + (1, 1))

    def __call__(self, theta):
        return self.contacts(theta)[0][..., 0, 0]


def _two_stage(stiffness=((3.5e8, 0.0), (4.5e8, 0.0)), zeta=(0.0, 0.0), bearing=None, bearing_damping=0.0,
               housing=None, shaft=(6e4, 0.0), psi=(math.radians(70.0), math.radians(110.0)), torque=15.0,
               errors=((), ())):
    stages = []
    for k in range(2):
        kk, eps = stiffness[k]
        s = ConstantStiffness(kk) if eps == 0.0 else SmoothStiffness(kk, eps, TEETH[k][0])
        mesh = MeshInterface(s, TEETH[k][1] / TEETH[k][0], 0.0, errors[k])
        stages.append(MeshStage(mesh, RB[k], (k, k + 1), TEETH[k][0], zeta[k]))
    bearing = np.array([[[1e8, 2e7], [2e7, 1.5e8]], [[2e8, 0.0], [0.0, 1.2e8]], [[9e7, -1e7], [-1e7, 1.1e8]]]) \
        if bearing is None else bearing
    return LateralTorsionalTrain(stages, MASS, INERTIA, bearing, bearing_damping, torque, SPEED, housing=housing,
                                 shaft_stiffness=shaft[0], shaft_damping=shaft[1], line_of_action_angle=psi)


def test_natural_frequencies_match_hand_built_mass_and_stiffness_matrices():
    """Undamped two-stage train on a housing: the linearised model's frequencies = √eig(K, M)/2π with K and M put
    together by hand from the meshes (line-of-action vectors), bearings, housing plates and the intermediate shaft."""
    plate_k = np.array([[[3e8, 0.0], [0.0, 2e8]], [[1.5e8, 3e7], [3e7, 2.5e8]], [[4e8, 0.0], [0.0, 1e8]]])
    plate_m = np.array([6.0, 3.0, 8.0])
    housing = Housing(plate_m, plate_k)
    model = _two_stage(housing=housing)
    bear = np.asarray(model.bearing_stiffness)
    km, kshaft, psi = (3.5e8, 4.5e8), 6e4, (math.radians(70.0), math.radians(110.0))
    # DOF: x0 y0 θp1 | x1 y1 θg1 θp2 | x2 y2 θg2 | X0 Y0 X1 Y1 X2 Y2
    lat, rot, plate = [(0, 1), (3, 4), (7, 8)], [(2, 5), (6, 9)], [(10, 11), (12, 13), (14, 15)]
    n = 16
    kmat, mvec = np.zeros((n, n)), np.zeros(n)
    for k in range(2):
        g = np.zeros(n)
        nk = np.array([math.cos(psi[k]), math.sin(psi[k])])
        g[list(lat[k])] += nk
        g[list(lat[k + 1])] -= nk
        g[rot[k][0]], g[rot[k][1]] = RB[k][0], -RB[k][1]
        kmat += km[k] * np.outer(g, g)
    for j in range(3):
        a, b = list(lat[j]), list(plate[j])
        kmat[np.ix_(a, a)] += bear[j]
        kmat[np.ix_(b, b)] += bear[j] + plate_k[j]
        kmat[np.ix_(a, b)] -= bear[j]
        kmat[np.ix_(b, a)] -= bear[j]
        mvec[b] = plate_m[j]
    s = np.zeros(n)
    s[rot[0][1]], s[rot[1][0]] = 1.0, -1.0
    kmat += kshaft * np.outer(s, s)
    mvec[list(lat[0])] = MASS[0][0]
    mvec[list(lat[1])] = MASS[0][1] + MASS[1][0]
    mvec[list(lat[2])] = MASS[1][1]
    for k in range(2):
        mvec[rot[k][0]], mvec[rot[k][1]] = INERTIA[k]
    lam = scipy.linalg.eigh(kmat, np.diag(mvec), eigvals_only=True)
    assert abs(lam[0]) < 1e-6 * lam[1]  # the rigid rotation of the free train
    ref = np.sqrt(lam[1:]) / (2 * np.pi)
    modes = natural_frequencies(model)
    assert modes.frequencies.size == n - 1
    np.testing.assert_allclose(modes.frequencies, ref, rtol=1e-9)
    # the static start is a fixed point of the constant-stiffness train
    y0 = model.initial_state()
    assert float(jnp.abs(model(0.0, y0)[n:]).max()) < 1e-8 * 15.0 / INERTIA[0][0]


def test_mean_mesh_forces_equal_the_torque_balance():
    """A simulated steady state of a two-stage train with time-varying meshes (k̄ (1 + 0.2 cos zθ)) and a 1 µm
    tooth-meshing error on each stage's gear, damped bearings and housing: each stage's mean mesh force over whole
    common periods (1/640 s) is T_k / r_pk, T₂ = T₁ r_g1/r_p1. The meshes are smooth so that the sampled mean is
    exact to rounding (a tabulated stiffness jumps; its sampled mean carries an aliasing error of ~1e-3 at 128
    samples per period)."""
    housing = Housing(5.0, 2e8, 2e4)
    model = _two_stage(stiffness=((3.5e8, 0.2), (4.5e8, 0.2)), zeta=(0.1, 0.1), bearing=1e8, bearing_damping=2e4,
                       housing=housing, shaft=(6e4, 2.0),
                       errors=[(mesh_harmonic("gear", z[1], 1e-6, 0.4),) for z in TEETH])
    np.testing.assert_allclose(model.mesh_frequencies, [1280.0, 640.0], rtol=1e-13)
    period = 1 / 640.0
    jumps = model.jump_times(0.07 + 8 * period)  # none: the meshes are smooth
    r = eqx.filter_jit(lambda m: simulate(m, 8 * period, 640.0 * 64, transient=0.07,
                                          stepping=GridStepping(steps_per_sample=2, jump_ts=jumps)))(model)
    t1 = 15.0
    t2 = t1 * RB[0][1] / RB[0][0]
    expected = (t1 / RB[0][0], t2 / RB[1][0])
    for k in range(2):
        f = np.asarray(r.channels[f"stage{k + 1}_mesh_force"])
        assert np.ptp(f) > 0.01 * expected[k]  # a dynamic response, not a static one
        np.testing.assert_allclose(f.mean(), expected[k], rtol=1e-10)  # 2e-13, 4e-13 when written
    np.testing.assert_allclose(model.mean_mesh_forces, expected, rtol=1e-14)


@pytest.mark.slow  # 13-16 s: the end-to-end checks of the train; the default tier keeps the matrices and forces
def test_one_stage_train_reproduces_the_six_dof_pair(pair_23_84):
    """One stage, no housing, the line of action along y: the 6-DOF BendingTorsionPair with the same tabulated
    (jumping) stiffness, gear eccentricity, cross-coupled supports and backlash, solved on the same jump-aligned grid.
    The DOF are the pair's, with the gear rotation counted in its running sense (θ_g = −θ_g of the pair)."""
    rb = np.asarray(pair_23_84.base_radius)
    table = eqx.filter_jit(tabulate)(MeshStiffness(pair_23_84))
    mesh = MeshInterface(table, 84 / 23, 1e-6, (eccentricity("gear", 5e-6, 0.3),))
    support = np.array([[[1e8, 2e7], [1e7, 1.2e8]], [[1.3e8, -1e7], [0.0, 0.9e8]]])
    damping = np.array([[[1e3, 0.0], [0.0, 2e3]], [[1.5e3, 1e2], [1e2, 1e3]]])
    speed, load = 1500 * 2 * math.pi / 60, 925.0
    pair = BendingTorsionPair(mesh, (0.22, 1.9), (4.86e-5, 3.51e-3), rb, support, damping, load, speed, 0.05,
                              0.0, 23)
    train = LateralTorsionalTrain((MeshStage(mesh, rb, (0, 1), 23, 0.05),), (0.22, 1.9), (4.86e-5, 3.51e-3),
                                  support, damping, load * rb[0], speed)
    flip = np.ones(12)
    flip[[5, 11]] = -1.0
    y0 = pair.initial_state()  # the pair's start leaves the gear error out; the train's holds it (e₀ at t = 0)
    healthy = eqx.tree_at(lambda x: x.stages[0].mesh.errors, train, ())
    np.testing.assert_allclose(healthy.initial_state(), y0 * flip, rtol=0, atol=1e-12 * np.abs(y0).max())
    duration = 6 / float(pair.mesh_frequency)
    jumps = pair.jump_times(duration)
    np.testing.assert_array_equal(train.jump_times(duration), jumps)
    on_grid = GridStepping(steps_per_sample=2, jump_ts=jumps)
    run = eqx.filter_jit(lambda m, y: simulate(m, duration, 40960.0, stepping=on_grid, y0=y))
    a, b = run(pair, y0), run(train, y0 * flip)
    pairs = [("dte", "stage1_dte", 1), ("dynamic_mesh_force", "stage1_mesh_force", 1),
             ("pinion_x_displacement", "shaft_input_x_displacement", 1),
             ("pinion_y_acceleration", "shaft_input_y_acceleration", 1),
             ("gear_x_acceleration", "shaft_output_x_acceleration", 1),
             ("gear_y_velocity", "shaft_output_y_velocity", 1),
             ("pinion_angular_acceleration", "stage1_pinion_angular_acceleration", 1),
             ("gear_angular_acceleration", "stage1_gear_angular_acceleration", -1)]
    for ours, theirs, sign in pairs:
        ref = np.asarray(a.channels[ours])
        np.testing.assert_allclose(sign * np.asarray(b.channels[theirs]), ref, rtol=0,
                                   atol=1e-8 * np.abs(ref).max(), err_msg=theirs)
    assert np.ptp(np.asarray(a.channels["dynamic_mesh_force"])) > 0.1 * load


@pytest.mark.slow  # 13-16 s: the end-to-end checks of the train; the default tier keeps the matrices and forces
def test_jit_vmap_and_grad_wrt_a_bearing_stiffness():
    """The RMS housing acceleration of a short record: jit, vmap over the bearing stiffness = a loop, and its gradient
    with respect to the input bearing's stiffness = central finite differences."""
    housing = Housing(5.0, 2e8, 2e3)
    base = _two_stage(stiffness=((3.5e8, 0.2), (4.5e8, 0.2)), zeta=(0.05, 0.05), bearing=1e8, bearing_damping=1e3,
                      housing=housing, shaft=(6e4, 1.0))

    def rms(kb):
        model = eqx.tree_at(lambda m: m.bearing_stiffness, base, base.bearing_stiffness.at[0].set(kb * jnp.eye(2)))
        r = simulate(model, 2e-3, 40960.0, transient=2e-3, stepping=GridStepping(steps_per_sample=2))
        return jnp.sqrt(jnp.mean(r.channels["housing_input_y_acceleration"] ** 2))

    kb, h = 1e8, 1e4
    kbs = jnp.array([0.8e8, 1.3e8, kb + h, kb - h])
    batch = eqx.filter_jit(jax.vmap(rms))(kbs)
    value_and_grad = eqx.filter_jit(jax.value_and_grad(rms))
    np.testing.assert_allclose(batch[:2], [value_and_grad(k)[0] for k in kbs[:2]], rtol=1e-12)
    fd = (batch[2] - batch[3]) / (2 * h)
    assert abs(float(fd)) * kb > 1e-3 * float(batch[0])  # the response does depend on it
    np.testing.assert_allclose(value_and_grad(kb)[1], fd, rtol=1e-5)


@pytest.mark.slow  # 13-16 s: the end-to-end checks of the train; the default tier keeps the matrices and forces
def test_build_train_from_gear_pairs():
    """Two stages of the design's example (32/96, 48/80: a reverted train), a crack on stage 2's pinion: steel-disc
    masses (ρπ(r² − r_i²)b, m(r² + r_i²)/2) with a note, the lines of action from the pressure angle and the layout,
    the stage torques, the union of the stages' jump times, and the housing channels of a short record."""
    p1 = jgear.GearPair((32, 96), 2e-3, math.radians(20.0), 0.02, bore_radius=(0.010, 0.020))
    p2 = jgear.GearPair((48, 80), 2e-3, math.radians(20.0), 0.02, bore_radius=(0.010, 0.020))
    crack = {"kind": "crack", "member": "pinion", "tooth": 3, "depth": 1.0e-3}
    model, notes = build_train((p1, p2), 2400.0, 15.0, faults_per_stage=[None, [crack]],
                               housing=Housing(5.0, 2e8, 2e3))
    assert sum("steel disc" in n for n in notes) == 4 and any("reverted" in n for n in notes)
    r, ri = 0.048, 0.010  # stage 2 pinion
    m = 7850.0 * math.pi * (r**2 - ri**2) * 0.02
    np.testing.assert_allclose(model.mass[1, 0], m, rtol=1e-12)
    np.testing.assert_allclose(model.inertia[1, 0], 0.5 * m * (r**2 + ri**2), rtol=1e-12)
    alpha = float(p1.working_pressure_angle)
    np.testing.assert_allclose(model.line_of_action_angle, [math.pi / 2 - alpha, math.pi + alpha - math.pi / 2])
    np.testing.assert_allclose(model.stage_torques, [15.0, 45.0], rtol=1e-12)
    assert model.shaft_names == ("input", "idler", "output")
    t1 = 0.01
    jumps = model.jump_times(t1)
    for k, s in enumerate(model.stages):
        assert np.isin(s.mesh.jump_times(float(model.speeds[k]), t1), jumps).all()
    theta = jnp.linspace(0.0, 2 * math.pi, 2000)
    k2 = model.stages[1].mesh.stiffness
    assert float(jnp.min(k2(theta) - k2(theta + 2 * math.pi * 20 / 48))) < -1e6  # tooth 3 against tooth 23
    names = ("housing_input_y_acceleration", "housing_idler_x_acceleration", "housing_output_y_acceleration",
             "stage2_mesh_force", "stage2_dte")
    jumps = model.jump_times(2.1e-3)
    rec = eqx.filter_jit(lambda m: simulate(m, 2e-3, 51200.0, stepping=GridStepping(steps_per_sample=2, jump_ts=jumps),
                                    channels=names))(model)
    assert all(bool(jnp.all(jnp.isfinite(v))) for v in rec.channels.values())
    assert float(jnp.std(rec.channels["housing_output_y_acceleration"])) > 0.0


def test_bad_input_names_the_parameter():
    mesh = MeshInterface(ConstantStiffness(3e8), 3.0)
    stages = [MeshStage(mesh, RB[k], (k, k + 1), 32) for k in range(2)]
    args = dict(shaft_stiffness=6e4)
    with pytest.raises(JGearError, match=r"train\.mass: must be finite and > 0"):
        LateralTorsionalTrain(stages, ((0.45, -4.3), (1.1, 2.9)), INERTIA, 1e8, 1e3, 15.0, SPEED, **args)
    with pytest.raises(JGearError, match=r"train\.mass: expected \[pinion, gear\] for each of the 2 stages"):
        LateralTorsionalTrain(stages, ((0.45, 4.3),), INERTIA, 1e8, 1e3, 15.0, SPEED, **args)
    with pytest.raises(JGearError, match=r"train\.bearing_stiffness: expected .* \(3,\)"):
        LateralTorsionalTrain(stages, MASS, INERTIA, [1e8, 1e8], 1e3, 15.0, SPEED, **args)
    with pytest.raises(JGearError, match=r"train\.shaft_stiffness: missing"):
        LateralTorsionalTrain(stages, MASS, INERTIA, 1e8, 1e3, 15.0, SPEED)
    with pytest.raises(JGearError, match=r"train\.stages: stage 2 must mesh shaft 1 with shaft 2"):
        LateralTorsionalTrain([stages[0], stages[0]], MASS, INERTIA, 1e8, 1e3, 15.0, SPEED, **args)
    with pytest.raises(JGearError, match=r"housing\.mass"):
        LateralTorsionalTrain(stages, MASS, INERTIA, 1e8, 1e3, 15.0, SPEED, housing=Housing((5.0, 5.0), 1e8), **args)
    with pytest.raises(JGearError, match=r"train\.shaft_names: expected 3 different names"):
        LateralTorsionalTrain(stages, MASS, INERTIA, 1e8, 1e3, 15.0, SPEED, shaft_names=("a", "b"), **args)
    p = jgear.GearPair((32, 96), 2e-3, math.radians(20.0), 0.02, bore_radius=(0.010, 0.020))
    with pytest.raises(CaseError, match=r"build_train\.faults_per_stage: 1 entries for 2 stages"):
        build_train((p, p), 2400.0, 15.0, faults_per_stage=[[]])
    with pytest.raises(CaseError, match=r"build_train\.mass: must be > 0"):
        build_train((p,), 2400.0, 15.0, mass=(0.4, -1.0))
    with pytest.raises(CaseError, match=r"build_train\.inertia: expected \[pinion, gear\] for each of the 2 stages"):
        build_train((p, p), 2400.0, 15.0, inertia=(2e-4, 2e-2))
    with pytest.raises(CaseError, match=r"build_train\.input_torque: must be > 0"):
        build_train((p,), 2400.0, -1.0)
    with pytest.raises(CaseError, match=r"build_train\.stages: expected one or more GearPair"):
        build_train((), 2400.0, 15.0)
