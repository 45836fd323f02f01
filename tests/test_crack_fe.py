"""The "root" crack model: the cracked root as an edge-cracked strip (Tada), its closed form, its
limits, gradients, and its agreement with the project's FE (``jgear.fe``) on the cracked/healthy compliance ratio."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from pairs import make_pair_23_84
from reference_fault_quad import tooth_compliance_ref
from scipy.integrate import quad

from jgear.faults import RootCrack, ToothGeometry
from jgear.faults import _crack as C
from jgear.geometry import GearPair
from jgear.stiffness import MeshStiffness
from jgear.stiffness._single import single_tooth_compliance
from jgear.tooth._foundation import load_line_distance

_pair = make_pair_23_84


def _tooth(pair, member, depth, n=7, **kw):
    kw.setdefault("model", "root")
    faults = () if depth is None else (RootCrack(("pinion", "gear")[member], 0, depth, **kw),)
    return np.asarray(single_tooth_compliance(MeshStiffness(pair, faults=faults), member, 0, n)["tooth_compliance"])


def _tada_ref(s, w, arm, a1, young, width):
    """Independent closed form: ΔC = (2/(E B)) ∫₀^a π a' [(σ_M F_M + σ_N F_N)² + η (τ F_V)²] da' (Tada's edge crack,
    per B; F_V = 1.122 g)."""
    def f(x):
        g = 0.5 * math.pi * x
        base = math.sqrt(math.tan(g) / g) / math.cos(g)
        fm = base * (0.923 + 0.199 * (1 - math.sin(g)) ** 4)
        fn = base * (0.752 + 2.02 * x + 0.37 * (1 - math.sin(g)) ** 3)
        return fm, fn, 1.122 * base

    sm, sn, tv = 6 * math.cos(a1) * arm / w**2, -math.sin(a1) / w, math.cos(a1) / w

    def integrand(a):
        fm, fn, fv = f(a / w)
        return math.pi * a * (C.CRACK_ROOT_FACTOR * (sm * fm + sn * fn) ** 2 + C.CRACK_SHEAR_FACTOR * (tv * fv) ** 2)

    val = quad(integrand, 0.0, s * w, epsabs=0, epsrel=1e-12)[0]
    return 2.0 * val / (young * width)


def _mouth_ref(pair, member, angle_deg=30.0, n=20001):
    """The fillet's 30° tangent point from a dense sampling of the generated fillet (finite-difference tangents)."""
    from jgear.geometry import fillet_profile

    x, y = (np.asarray(v) for v in fillet_profile(pair, member, n))
    ang = np.degrees(np.arctan2(np.abs(np.gradient(y)), np.gradient(x)))
    i = int(np.argmax(ang <= angle_deg))
    w = (ang[i - 1] - angle_deg) / (ang[i - 1] - ang[i])
    return x[i - 1] + w * (x[i] - x[i - 1]), y[i - 1] + w * (y[i] - y[i - 1])


@pytest.mark.parametrize("teeth, module", [((23, 84), 2e-3), ((30, 60), 3e-3)])
def test_crack_mouth_is_the_fillets_30_degree_point(teeth, module):
    from jgear.geometry import fillet_point_at_tangent

    pair = GearPair(teeth, module)
    for member in (0, 1):
        got = [float(v) for v in fillet_point_at_tangent(pair, member)]
        assert got == pytest.approx(_mouth_ref(pair, member), abs=2e-9)  # m
        geom = ToothGeometry.of(pair, member)
        assert float(geom.mouth_height) == pytest.approx(got[0] - float(pair.root_radius[member]), abs=1e-15)
        assert 0.0 < float(geom.mouth_height) < 0.5 * module  # on the fillet, above the root circle
    # differentiable in the pair's leaves: d(mouth)/d(module) against central differences
    f = lambda m: fillet_point_at_tangent(GearPair(teeth, m), 0)[1]
    h = 1e-7
    assert float(jax.grad(f)(module)) == pytest.approx((float(f(module + h)) - float(f(module - h))) / (2 * h),
                                                       rel=1e-5)


@pytest.mark.parametrize("member", [0, 1])
@pytest.mark.parametrize("depth", [5e-4, 2e-3, 3e-3])
def test_root_term_matches_its_closed_form(member, depth):
    pair = _pair()
    geom = ToothGeometry.of(pair, member)
    crack = RootCrack(("pinion", "gear")[member], 0, depth, model="root")
    a1 = np.array([0.02, 0.2, 0.4])
    z_lo, z_hi = jnp.zeros(1), jnp.full(1, float(pair.face_width))
    got = np.asarray(crack.root_change(geom, jnp.asarray(a1)[:, None], z_lo, z_hi))[:, 0]
    x_m, y_m = _mouth_ref(pair, member)
    w = 2 * y_m
    s = depth * math.sin(math.radians(45)) / w
    for i, a in enumerate(a1):
        uf = float(load_line_distance(a, geom.alpha2, geom.base_radius, geom.root_radius))
        arm = (uf - (x_m - float(pair.root_radius[member])) + C.CRACK_PIVOT_FACTOR * y_m
               + C.CRACK_ARM_FACTOR * depth * math.cos(math.radians(45)))
        ref = _tada_ref(s, w, arm, a, float(pair.young), float(pair.face_width))
        assert got[i] == pytest.approx(ref, rel=1e-7)


@pytest.mark.parametrize("depth", [2e-4, 1e-3, 2e-3, 3e-3])
def test_section_part_matches_quadrature(pair_23_84, depth):
    """model="section" (and the "root" model's section part when it has no zone) is Tian's section, as before."""
    p = pair_23_84
    geom = ToothGeometry.of(p, 0)
    mesh = MeshStiffness(p)
    a1 = np.array([-0.05, 0.1, 0.3, 0.45])
    crack = RootCrack("pinion", 0, depth, model="section")
    args = [float(v) for v in (p.base_radius[0], p.root_radius[0], p.half_tooth_angle_base[0])]
    healthy = [np.asarray(v) for v in
               __import__("jgear.tooth._tooth", fromlist=["x"]).tooth_compliance(
                   a1, p.half_tooth_angle_base[0], p.base_radius[0], p.root_radius[0], p.young, p.poisson,
                   p.face_width, mesh.n_nodes)]
    change = crack.compliance_change(geom, jnp.asarray(a1)[:, None], *mesh.slice_bounds, mesh.n_nodes)
    ref_crack = dict(depth=depth, angle=math.radians(45), reference_thickness=float(crack.reference_thickness(geom)))
    for i, a in enumerate(a1):
        ref = tooth_compliance_ref(*args, a, float(p.young), float(p.poisson), float(p.face_width), crack=ref_crack)
        for h, c, r in zip(healthy, change[:3], ref):
            assert h[i] + float(c[i, 0]) == pytest.approx(r, rel=2e-7, abs=1e-22)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_root_model_zero_depth_is_healthy_bit_for_bit():
    pair = _pair()
    for member in (0, 1):
        assert np.array_equal(_tooth(pair, member, 0.0), _tooth(pair, member, None))
    mesh = MeshStiffness(pair)
    z = MeshStiffness(pair, faults=(RootCrack("pinion", 0, 0.0, crack_width=0.01, front_exponent=0.5, model="root"),))
    assert np.array_equal(np.asarray(z.revolution(16)), np.asarray(mesh.revolution(16)))


@pytest.mark.parametrize("member", [0, pytest.param(1, marks=pytest.mark.slow)])  # ~17-22 s each
def test_root_model_monotone_in_depth_past_the_centre_line(member):
    pair = _pair()
    geom = ToothGeometry.of(pair, member)
    qmax = float(RootCrack("pinion", 0, 1e-3).max_depth(geom))
    depths = np.linspace(0.0, 0.97 * qmax, 14)
    c = np.array([_tooth(pair, member, float(q)) for q in depths])
    assert np.all(np.isfinite(c))
    assert np.all(np.diff(c, axis=0) > 0)
    assert depths[-1] * math.sin(math.radians(45)) > float(RootCrack("pinion", 0, 1e-3).reference_thickness(geom))


@pytest.mark.slow  # 16-20 s: in the slow tier to keep the default pytest under 10 minutes
def test_root_model_gradient_against_central_differences():
    pair = _pair()

    def f(q):
        mesh = MeshStiffness(pair, faults=(RootCrack("pinion", 0, q, crack_width=0.012, front_exponent=0.5,
                                                      model="root"),),
                             n_slices=4)
        return single_tooth_compliance(mesh, 0, 0, 5)["tooth_compliance"].sum()

    for q in (0.6e-3, 2.8e-3):
        g = float(jax.grad(f)(q))
        h = 1e-7
        fd = (float(f(q + h)) - float(f(q - h))) / (2 * h)
        assert g == pytest.approx(fd, rel=1e-5)
    def gear(q):
        mesh = MeshStiffness(pair, faults=(RootCrack("gear", 0, q, model="root"),))
        return single_tooth_compliance(mesh, 1, 0, 5)["tooth_compliance"].sum()

    g = float(jax.grad(gear)(1.2e-3))
    fd = (float(gear(1.2e-3 + 1e-7)) - float(gear(1.2e-3 - 1e-7))) / 2e-7
    assert g == pytest.approx(fd, rel=1e-5)


def test_partial_crack_across_the_face_is_between():
    pair = _pair()
    full = _tooth(pair, 0, 1.5e-3)
    partial = RootCrack("pinion", 0, 1.5e-3, crack_width=0.01, front_exponent=0.5, model="root")
    part = np.asarray(single_tooth_compliance(MeshStiffness(pair, faults=(partial,), n_slices=8), 0, 0, 7)
                      ["tooth_compliance"])
    healthy = _tooth(pair, 0, None)
    assert np.all(healthy < part) and np.all(part < full)


# ---- against the project's FE (cracked compliance, and the ratio cracked/healthy) ---------------------------------

def _fe_errors(pair, member, depths, n=4):
    """Per depth (mm): jgear's cracked tooth compliance against the FE's (jgear/FE − 1, the issue's measure) and the
    error of the cracked/healthy ratio (which leaves the healthy tooth's own error out)."""
    pytest.importorskip("skfem")
    pytest.importorskip("triangle")
    from jgear.fe import CrackSpec, fe_tooth_compliance
    from jgear.stiffness._single import active_contact_angles

    a1 = np.asarray(active_contact_angles(MeshStiffness(pair), member, n))
    fe0 = fe_tooth_compliance(pair, member, a1).compliance
    jg0 = _tooth(pair, member, None, n)
    out = {}
    for q in depths:
        fe = fe_tooth_compliance(pair, member, a1, crack=CrackSpec(q, 45.0)).compliance
        jg = _tooth(pair, member, q * 1e-3, n)
        out[q] = (jg / fe - 1.0, (jg / jg0) / (fe / fe0) - 1.0)
    return out


@pytest.mark.slow  # 20 s
def test_root_model_against_fe_23_tooth_pinion():
    """The fit geometry's slenderest member (r_f < r_b): within 10 % of the FE at 1 and 2 mm (measured 2.9 % and
    8.8 %; the section model: -27…+37 % at 2 mm)."""
    for q, (err, ratio) in _fe_errors(_pair(), 0, (1.0, 2.0)).items():
        assert np.all(np.abs(err) < 0.10), (q, err)
        assert np.all(np.abs(ratio) < 0.12), (q, ratio)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_root_model_against_fe_held_out_60_teeth_module_3():
    """A geometry the model was not fitted on (z = 60, m = 3 mm, r_f > r_b): measured 3.1 % at 2 mm."""
    pair = GearPair((30, 60), 3e-3, bore_radius=(0.015, 0.030))
    for q, (err, ratio) in _fe_errors(pair, 1, (2.0,)).items():
        assert np.all(np.abs(err) < 0.10), (q, err)
        assert np.all(np.abs(ratio) < 0.12), (q, ratio)


@pytest.mark.slow
@pytest.mark.parametrize("teeth, module, bores, member", [
    ((23, 84), 2e-3, (0.008, 0.030), 0), ((23, 84), 2e-3, (0.008, 0.030), 1), ((45, 60), 2e-3, (0.014, 0.019), 0),
    ((45, 60), 2e-3, (0.014, 0.019), 1), ((30, 60), 3e-3, (0.015, 0.030), 0), ((30, 60), 3e-3, (0.015, 0.030), 1)])
def test_root_model_against_fe_every_depth(teeth, module, bores, member):
    """Every member of docs/faults.md's tables, 7 positions, q₀ = 0.5…2 mm: within 10 % (measured worst 8.8 %)."""
    pair = GearPair(teeth, module, bore_radius=bores)
    for q, (err, ratio) in _fe_errors(pair, member, (0.5, 1.0, 1.5, 2.0), n=7).items():
        assert np.all(np.abs(err) < 0.10), (teeth, member, q, err)
        assert np.all(np.abs(ratio) < 0.12), (teeth, member, q, ratio)
