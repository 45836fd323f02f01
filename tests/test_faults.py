"""Tooth faults in the mesh stiffness: cracks and pits against an independent quadrature, zero severity, locality,
monotonicity, composition, sweeps and gradients."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference_fault_quad import tooth_compliance_ref

from jgear.faults import EllipsoidPit, IrregularPit, RectangularPit, RootCrack, ToothGeometry
from jgear.stiffness import MeshStiffness, severity_sweep

rev = eqx.filter_jit(lambda m: m.revolution(64))
call = eqx.filter_jit(lambda m, t: m(t))
mean = eqx.filter_jit(lambda m: m.mean())


def _pit(member="pinion", tooth=3, **kw):
    args = dict(position=3.0e-3, length=1.0e-3, width=5e-3, depth=2e-4, face_position=0.01)
    args.update(kw)
    return RectangularPit(member, tooth, **args)


def _tooth_terms(mesh, fault, alpha1):
    """healthy + fault change of the pinion tooth (single slice) at contact angles α₁ (bend, shear, axial)."""
    p = mesh.pair
    geom = ToothGeometry.of(p, 0)
    theta_loc = alpha1 + p.half_tooth_angle_base[0] - jnp.tan(p.working_pressure_angle)
    comp = mesh.components(theta_loc)
    change = fault.compliance_change(geom, jnp.asarray(alpha1)[:, None], *mesh.slice_bounds, mesh.n_nodes)
    healthy = [np.asarray(getattr(comp.teeth, n)[:, 0]) for n in ("bending", "shear", "axial")]
    return [h + np.asarray(c[:, 0]) for h, c in zip(healthy, change[:3])], geom


def _zone_terms(mesh, fault, alpha1):
    """(healthy, faulty) contact-zone strip of the pinion tooth (single slice) at contact angles α₁, and the faulty
    tooth's change of bending + shear + axial with the strip (the pair compliance's change)."""
    p = mesh.pair
    geom = ToothGeometry.of(p, 0)
    theta_loc = alpha1 + p.half_tooth_angle_base[0] - jnp.tan(p.working_pressure_angle)
    zone = np.asarray(mesh.components(theta_loc).teeth.contact_zone[:, 0])
    change = fault.compliance_change(geom, jnp.asarray(alpha1)[:, None], *mesh.slice_bounds, mesh.n_nodes,
                                     contact_zone=True)
    assert len(change) == 5
    plain = fault.compliance_change(geom, jnp.asarray(alpha1)[:, None], *mesh.slice_bounds, mesh.n_nodes)
    for a, b in zip(plain, change):  # the tooth's terms do not depend on the flag
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    return zone, zone + np.asarray(change[4][:, 0])


@pytest.mark.parametrize("depth", [2e-4, 1e-3, 2e-3, 3e-3])
def test_crack_compliance_matches_quadrature_in_x(pair_23_84, depth):
    """The cracked section integrated in α with a split at the limit line = scipy quad in x (reference_fault_quad)."""
    mesh = MeshStiffness(pair_23_84)
    crack = RootCrack("pinion", 0, depth, model="section")  # Tian's section: what the quadrature integrates
    alpha1 = np.array([-0.05, 0.1, 0.3, 0.45])
    got, geom = _tooth_terms(mesh, crack, alpha1)
    p = pair_23_84
    args = [float(v) for v in (p.base_radius[0], p.root_radius[0], p.half_tooth_angle_base[0])]
    ref_crack = dict(depth=depth, angle=math.radians(45), reference_thickness=float(crack.reference_thickness(geom)))
    _, zone = _zone_terms(mesh, crack, alpha1)
    for i, a1 in enumerate(alpha1):
        ref = tooth_compliance_ref(*args, a1, float(p.young), float(p.poisson), float(p.face_width), crack=ref_crack)
        for g, r in zip(got, ref):
            assert g[i] == pytest.approx(r, rel=2e-7, abs=1e-22)
        # the cracked contact-zone strip (between the contact and the crossing point) and the pair's textbook sum
        strip = sum(tooth_compliance_ref(*args, a1, float(p.young), float(p.poisson), float(p.face_width),
                                         crack=ref_crack, part="strip"))
        assert zone[i] == pytest.approx(strip, rel=2e-7, abs=1e-22)
        full = sum(tooth_compliance_ref(*args, a1, float(p.young), float(p.poisson), float(p.face_width),
                                        crack=ref_crack, part="contact"))
        assert sum(g[i] for g in got) + zone[i] == pytest.approx(full, rel=2e-7)


def test_pit_compliance_matches_quadrature_in_x(pair_23_84):
    mesh = MeshStiffness(pair_23_84)
    pit = _pit(tooth=0, position=2.5e-3, length=1.2e-3, width=6e-3, depth=3e-4)
    # the load line's crossing point with the centre line (where the tooth's energies stop) below, on and above the
    # pit; at 0.25 the crossing point lies below the pit and the contact on it (only the contact-zone strip changes)
    alpha1 = np.array([0.05, 0.25, 0.3, 0.45])
    got, _ = _tooth_terms(mesh, pit, alpha1)
    zone0, zone = _zone_terms(mesh, pit, alpha1)
    p = pair_23_84
    args = [float(v) for v in (p.base_radius[0], p.root_radius[0], p.half_tooth_angle_base[0])]
    ref_pit = dict(length=1.2e-3, width=6e-3, depth=3e-4, centre=2.5e-3)
    changed, strip_changed = 0, 0
    for i, a1 in enumerate(alpha1):
        ref = tooth_compliance_ref(*args, a1, float(p.young), float(p.poisson), float(p.face_width), pit=ref_pit)
        healthy = tooth_compliance_ref(*args, a1, float(p.young), float(p.poisson), float(p.face_width))
        changed += ref[0] > healthy[0] * (1 + 1e-9)
        for g, r in zip(got, ref):
            assert g[i] == pytest.approx(r, rel=1e-9, abs=1e-22)
        strip = sum(tooth_compliance_ref(*args, a1, float(p.young), float(p.poisson), float(p.face_width),
                                         pit=ref_pit, part="strip"))
        strip0 = sum(tooth_compliance_ref(*args, a1, float(p.young), float(p.poisson), float(p.face_width),
                                          part="strip"))
        assert zone[i] == pytest.approx(strip, rel=1e-9, abs=1e-22)
        assert zone0[i] == pytest.approx(strip0, rel=1e-9, abs=1e-22)
        strip_changed += zone[i] > zone0[i] * (1 + 1e-9)
        full = sum(tooth_compliance_ref(*args, a1, float(p.young), float(p.poisson), float(p.face_width),
                                        pit=ref_pit, part="contact"))
        assert sum(g[i] for g in got) + zone[i] == pytest.approx(full, rel=1e-9)
    assert changed == 2  # the pit lies below the crossing point for the two upper positions only
    assert strip_changed == 2  # and in the strip above it at 0.25 and 0.3 (the contact on or above the pit)


ZERO_FAULTS = [  # 8-25 s each: two in the default tier, the others in the second (the default one's 10 minutes)
    RootCrack("pinion", 3, 0.0),
    _pit(depth=0.0),
    pytest.param(RootCrack("gear", 10, 0.0, crack_width=0.01, front_exponent=0.5), marks=pytest.mark.slow),
    pytest.param(RootCrack("pinion", 3, 0.0, model="section"), marks=pytest.mark.slow),
    pytest.param(_pit("gear", 10, width=0.0), marks=pytest.mark.slow),
    pytest.param(EllipsoidPit("pinion", 3, 3e-3, 0.01, 1e-3, 5e-3, 0.0, 0.2), marks=pytest.mark.slow),
    pytest.param(IrregularPit("gear", 10, [0.5, 0.004], [1.0, 0.012], [0.0], 2.0e-3, 3.0e-3), marks=pytest.mark.slow),
]


@pytest.mark.parametrize("fault", ZERO_FAULTS, ids=lambda f: type(f).__name__)
def test_zero_severity_is_healthy_bit_for_bit(pair_23_84, fault):
    healthy = MeshStiffness(pair_23_84)
    faulty = MeshStiffness(pair_23_84, faults=(fault,))
    theta = jnp.linspace(0.0, 2 * math.pi * 12 / 23, 40)  # covers pinion tooth 3 and gear tooth 10 (eager: no fusion)
    np.testing.assert_array_equal(np.asarray(faulty(theta)), np.asarray(healthy(theta)))
    # compiled, the two programs fuse differently: equal to the last few ulps
    np.testing.assert_allclose(rev(faulty)[1], rev(healthy)[1], rtol=1e-15, atol=0)


def test_reduction_confined_to_the_faulty_teeth(pair_23_84):
    """Δk ≠ 0 exactly where pinion tooth 3 or gear tooth 10 is in contact (local angle within the contact window)."""
    p = pair_23_84
    mesh = MeshStiffness(p, faults=(RootCrack("pinion", 3, 1.5e-3), _pit("gear", 10)))
    theta, k, _ = rev(mesh)
    _, k0, _ = rev(MeshStiffness(p))
    start, end = (float(v) for v in p.contact_window)
    pitch = 2 * math.pi / 23
    th = np.asarray(theta)

    def engaged(n):  # pair n (and its repeats one revolution apart) in contact
        loc = (th - n * pitch - start) % (2 * math.pi) + start
        return (loc >= start) & (loc < end)

    pit_h = np.asarray(mesh.member_geometry(1).contact_height(p.contact_angle(th - 10 * pitch)[:, 1]))
    on_pit = engaged(10) & (pit_h > 3e-3 - 0.5e-3)  # bending changes only once the contact is above the pit bottom
    expected = engaged(3) | on_pit
    changed = np.abs(np.asarray(k - k0)) > 1e-9 * float(k0.max())
    np.testing.assert_array_equal(changed, expected)
    assert np.all(np.asarray(k) <= np.asarray(k0) * (1 + 1e-14))


@pytest.mark.slow  # minutes of compilation: the second tier (pytest -m slow)
def test_revolution_equals_direct_evaluation_and_turns(pair_23_84):
    p = pair_23_84
    mesh = MeshStiffness(p, faults=(RootCrack("pinion", 3, 2.5e-3), _pit("gear", 50), _pit("pinion", 7)))
    for turn in (0, 2):
        theta, k, _ = eqx.filter_jit(lambda m, turn=turn: m.revolution(64, turn))(mesh)
        np.testing.assert_allclose(k, call(mesh, theta), rtol=1e-13)
    # gear tooth 50 meets at pinion angle 2π·50/23, in the third pinion revolution only
    k0 = rev(MeshStiffness(p))[1]
    k_first = rev(MeshStiffness(p, faults=(_pit("gear", 50),)))[1]
    k_third = eqx.filter_jit(lambda m: m.revolution(64, 2))(MeshStiffness(p, faults=(_pit("gear", 50),)))[1]
    assert np.array_equal(np.asarray(k_first), np.asarray(k0)) or np.allclose(k_first, k0, rtol=1e-15)
    assert float(jnp.min(k_third - k0)) < -1e-4 * float(k0.max())


def test_faults_compose_on_different_teeth(pair_23_84):
    p = pair_23_84
    a, b = RootCrack("pinion", 3, 1.5e-3), _pit("gear", 10)
    k0 = rev(MeshStiffness(p))[1]
    ka = rev(MeshStiffness(p, faults=(a,)))[1]
    kb = rev(MeshStiffness(p, faults=(b,)))[1]
    kab = rev(MeshStiffness(p, faults=(a, b)))[1]
    # pinion tooth 3 and gear tooth 10 never share a pair: the changes add
    np.testing.assert_allclose(kab - k0, (ka - k0) + (kb - k0), atol=1e-6 * float(k0.max()))


def _sweep_min_mean(mesh, where, values):
    theta, k = severity_sweep(mesh, where, values)
    return np.asarray(k.min(-1)), np.asarray(k.mean(-1))


@pytest.mark.parametrize(
    "fault, where, upper",
    [
        (RootCrack("pinion", 3, 1e-3), lambda m: m.faults[0].depth, 4.5e-3),
        pytest.param(_pit(), lambda m: m.faults[0].length, 1.8e-3, marks=pytest.mark.slow),
        pytest.param(_pit(), lambda m: m.faults[0].width, 0.02, marks=pytest.mark.slow),
        (_pit(), lambda m: m.faults[0].depth, 8e-4),
        pytest.param(EllipsoidPit("pinion", 3, 3e-3, 0.01, 1.5e-3, 8e-3, 3e-4, 0.3), lambda m: m.faults[0].width,
                     0.011, marks=pytest.mark.slow),
    ],
    ids=["crack depth", "pit length", "pit width", "pit depth", "ellipsoid width"],
)
def test_stiffness_decreases_monotonically_with_severity(pair_23_84, fault, where, upper):
    rng = np.random.default_rng(3)
    values = np.sort(rng.uniform(0.0, upper, 24))
    mesh = MeshStiffness(pair_23_84, faults=(fault,))
    theta, k = severity_sweep(mesh, where, values)
    k = np.asarray(k)
    assert np.all(np.diff(k, axis=0) <= 1e-12 * k.max())  # pointwise non-increasing
    assert np.all(np.diff(k.mean(-1)) < 0)  # and the mean strictly decreasing
    # the sweep is the same function as the single case
    one = eqx.tree_at(where, mesh, jnp.asarray(values[7]))
    np.testing.assert_allclose(k[7], rev(one)[1], rtol=1e-14)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_crack_across_the_face_and_slices(pair_23_84):
    p = pair_23_84
    full = mean(MeshStiffness(p, faults=(RootCrack("pinion", 0, 2e-3),)))
    sliced = mean(MeshStiffness(p, n_slices=8, faults=(RootCrack("pinion", 0, 2e-3),)))
    assert float(sliced) == pytest.approx(float(full), rel=1e-12)  # uniform crack: slicing changes nothing
    healthy = float(mean(MeshStiffness(p)))
    half = float(mean(MeshStiffness(p, n_slices=8, faults=(RootCrack("pinion", 0, 2e-3, crack_width=0.01),))))
    para = float(mean(MeshStiffness(p, n_slices=8, faults=(RootCrack("pinion", 0, 2e-3, 0.7853981634, 0.02, 0.5),))))
    assert healthy > half > float(full)
    assert healthy > para > float(full)
    # half the face cracked uniformly removes about half the loss (slices are in parallel, compliances differ)
    assert (healthy - half) / (healthy - float(full)) == pytest.approx(0.5, abs=0.08)


def test_crack_past_the_centre_line_is_continuous_and_bounded(pair_23_84):
    p = pair_23_84
    mesh = MeshStiffness(p, faults=(RootCrack("pinion", 0, 1e-3),))
    hc = float(mesh.faults[0].reference_thickness(mesh.member_geometry(0)))
    q_centre = hc / math.sin(math.radians(45))
    values = q_centre + np.array([-1e-7, 0.0, 1e-7])
    kmin, kmean = _sweep_min_mean(mesh, lambda m: m.faults[0].depth, values)
    # no jump where the crack crosses the centre line: both one-sided differences follow the same slope
    left, right = kmean[1] - kmean[0], kmean[2] - kmean[1]
    assert left < 0 and right < 0 and abs(right - left) < 0.3 * abs(left)
    with pytest.raises(ValueError, match=r"fault\.depth: .*must be < 2 (h_c|min\(h_c, y_m\)) / sin\(angle\)"):
        MeshStiffness(p, faults=(RootCrack("pinion", 0, 2.01 * q_centre),))


@pytest.mark.slow  # minutes of compilation: the second tier (pytest -m slow)
def test_mean_is_exact_integral_of_the_faulty_curve(pair_23_84):
    p = pair_23_84
    pinion = MeshStiffness(p, faults=(RootCrack("pinion", 3, 1.5e-3), EllipsoidPit(
        "pinion", 7, 3e-3, 0.01, 1.5e-3, 8e-3, 3e-4, 0.3)))
    gear = MeshStiffness(p, faults=(_pit("gear", 10),))
    # over the curve's period (one pinion revolution, 23 pitches, for pinion faults; 84 pitches for a gear tooth),
    # the midpoint rule on the single- and double-contact pieces of every pitch (the jumps at cell boundaries)
    start, end = (float(v) for v in p.contact_window)
    pitch = 2 * math.pi / 23
    per = 1500
    u = (np.arange(per) + 0.5) / per
    for mesh, pitches in ((pinion, 23), (gear, 84)):
        j = np.arange(pitches)[:, None] * pitch
        double = start + j + u * (end - pitch - start)
        single = end - pitch + j + u * (start + pitch - (end - pitch))
        k2, k1 = (np.asarray(call(mesh, x.ravel())).reshape(x.shape) for x in (double, single))
        integral = (k2.mean(1) * (end - pitch - start) + k1.mean(1) * (start + pitch - end + pitch)).sum()
        assert float(mean(mesh)) == pytest.approx(integral / (pitches * pitch), rel=2e-7)


@pytest.mark.parametrize(
    "fault, where, value",
    [
        (RootCrack("pinion", 3, 1e-3), lambda m: m.faults[0].depth, 1.3e-3),
        # ~15-20 s each: the crack angle and the deep crack run in the slow tier (the default one's 10 minutes)
        pytest.param(RootCrack("pinion", 3, 1e-3), lambda m: m.faults[0].angle, 0.9, marks=pytest.mark.slow),
        pytest.param(RootCrack("pinion", 3, 3e-3), lambda m: m.faults[0].depth, 3.1e-3, marks=pytest.mark.slow),
        pytest.param(RootCrack("pinion", 3, 1e-3, model="section"), lambda m: m.faults[0].depth, 1.3e-3,
                     marks=pytest.mark.slow),
        pytest.param(_pit(), lambda m: m.faults[0].depth, 3e-4, marks=pytest.mark.slow),
        pytest.param(_pit(), lambda m: m.faults[0].length, 1.1e-3, marks=pytest.mark.slow),
        pytest.param(_pit(), lambda m: m.faults[0].width, 6e-3, marks=pytest.mark.slow),
        pytest.param(EllipsoidPit("pinion", 3, 3e-3, 0.01, 1.5e-3, 8e-3, 3e-4, 0.3), lambda m: m.faults[0].length,
                     1.6e-3, marks=pytest.mark.slow),
    ],
    ids=["crack depth", "crack angle", "deep crack", "section crack depth", "pit depth", "pit length", "pit width",
         "ellipsoid length"],
)
def test_gradients_match_finite_differences(pair_23_84, fault, where, value):
    base = MeshStiffness(pair_23_84, faults=(fault,))

    @jax.jit
    def stats(v):
        m = eqx.tree_at(where, base, v)
        return jnp.stack([m.mean(), m.revolution(64)[1].min()])

    g = jax.jacfwd(stats)(jnp.asarray(value))
    h = 1e-6 * value
    fd = (stats(value + h) - stats(value - h)) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-9 * float(jnp.abs(fd).max()))
    assert float(jnp.abs(g[0])) > 0


def test_vmap_jit_grad_over_pairs_of_severities(pair_23_84):
    mesh = MeshStiffness(pair_23_84, faults=(RootCrack("pinion", 3, 1e-3), _pit("gear", 10)))

    def loss(depth, pit_depth):
        m = eqx.tree_at(lambda m: (m.faults[0].depth, m.faults[1].depth), mesh, (depth, pit_depth))
        return m.mean()

    vals = jax.jit(jax.vmap(loss))(jnp.array([1e-3, 2e-3]), jnp.array([1e-4, 2e-4]))
    assert vals[1] < vals[0]
    gd, gp = jax.jit(jax.grad(loss, argnums=(0, 1)))(1.5e-3, 1.5e-4)
    assert float(gd) < 0 and float(gp) < 0


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_table_carries_every_fault_to_the_dynamics(pair_23_84):
    from jgear.faults import ProfileError, TipRelief
    from jgear.stiffness import tabulate

    F = 20.0 / float(pair_23_84.base_radius[0])
    theta = np.random.default_rng(0).uniform(-1.0, 8.0, 3000)
    for faults, load in [
        ((RootCrack("pinion", 3, 1.5e-3), _pit("gear", 10)), None),
        ((EllipsoidPit("pinion", 5, 3e-3, 0.01, 1.5e-3, 8e-3, 3e-4, 0.3),), None),
        ((TipRelief("pinion", 10e-6, 1e-3), ProfileError("gear", 5e-6, "convex")), F),
    ]:
        mesh = MeshStiffness(pair_23_84, faults=faults, load=load)
        table = eqx.filter_jit(tabulate)(mesh)
        np.testing.assert_allclose(call(table, theta), call(mesh, theta), rtol=1e-5)


def test_crack_start_position(pair_23_84):
    """A crack starting on the flank changes only sections above its start: loads whose line crosses the centre line
    below it (or whose contact lies below it, where that is lower) see nothing; zero depth is healthy for any start; a
    crack starting at the root's height equals the root crack."""
    mesh = MeshStiffness(pair_23_84)
    geom = mesh.member_geometry(0)
    alpha1 = np.linspace(-0.08, 0.48, 57)
    rb, rf = float(geom.base_radius), float(geom.root_radius)
    u_c = np.minimum(np.asarray(geom.contact_height(alpha1)), rb / np.cos(alpha1) - rf)
    start = 1.5e-3
    crack = RootCrack("pinion", 0, 8e-4, start_height=start, model="section")
    d = [np.asarray(v[:, 0])
         for v in crack.compliance_change(geom, jnp.asarray(alpha1)[:, None], *mesh.slice_bounds, 16)]
    below = u_c < start - 1e-9
    assert below.any() and (~below).any()
    assert np.all(d[0][below] == 0) and np.all(d[0][~below] > 0)
    zero = RootCrack("pinion", 0, 0.0, start_height=start, model="section").compliance_change(
        geom, jnp.asarray(alpha1)[:, None], *mesh.slice_bounds, 16)
    assert all(float(jnp.abs(v).max()) == 0.0 for v in zero)
    root = RootCrack("pinion", 0, 8e-4, model="section").compliance_change(
        geom, jnp.asarray(alpha1)[:, None], *mesh.slice_bounds, 16)
    same = RootCrack("pinion", 0, 8e-4, start_height=1e-6, model="section").compliance_change(
        geom, jnp.asarray(alpha1)[:, None], *mesh.slice_bounds, 16)
    for a, b in zip(root, same):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="fault.start_height"):
        MeshStiffness(pair_23_84, faults=(RootCrack("pinion", 0, 1e-3, start_height=0.01),))


@pytest.mark.slow  # compiles the cracked mesh's geometry gradient (30-80 s on 2 cores): the second tier
def test_geometry_gradients_with_a_crack_are_finite_and_right(pair_23_84):
    """d(mean k)/d(module, pressure angle) of a cracked mesh match central differences (no 0/0 at the base circle)."""
    crack = RootCrack("pinion", 3, 1.5e-3)

    def mean_k(module, angle):
        p = eqx.tree_at(lambda p: (p.module, p.pressure_angle), pair_23_84, (module, angle))
        return MeshStiffness(p, faults=(crack,)).mean()

    m0, a0 = 2e-3, math.radians(20)
    g = jax.jit(jax.grad(mean_k, argnums=(0, 1)))(m0, a0)
    f = jax.jit(mean_k)
    for i, h in enumerate((1e-9, 1e-6)):  # steps in the module and the pressure angle
        args_up = [m0, a0]
        args_dn = [m0, a0]
        args_up[i] += h
        args_dn[i] -= h
        fd = (f(*args_up) - f(*args_dn)) / (2 * h)
        assert np.isfinite(float(g[i])) and float(g[i]) == pytest.approx(float(fd), rel=1e-5)
