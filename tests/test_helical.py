"""Helical mesh stiffness (the pitted-helical-gear paper, docs/references.md): slicing, contact-line length,
load-dependent Hertz contact, foundation coupling, pits on helical teeth, compound gear–shaft stiffness, bad input.

References: closed forms (contact-line length, compound stiffness, linear load sharing), the β = 0 spur case of the
same code, central finite differences, and the paper's published trends (Table 2) and contact ratio. The whole file
jits a handful of functions once each and uses small node and slice counts (it must run in well under a minute).
"""

import math
import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jgear import CaseError, GearPair, GeometryError
from jgear.faults import EllipsoidPit, IrregularPit, ToothGeometry
from jgear.geometry import contact_line_length, total_contact_line_length
from jgear.stiffness import (
    MeshStiffness,
    compound_stiffness,
    hertz_compliance,
    laser_angle,
    lever_torque,
    load_dependent_hertz_stiffness,
    measured_compound_stiffness,
    shaft_torsional_stiffness,
    tabulate,
    torsional_mesh_stiffness,
    twist_angles,
)
from jgear.stiffness._helical import slice_stiffness

TORQUE = 100.0  # N·m, the paper's Table 1


def seed_pair(mn=2e-3, beta=15.0, b=12e-3, an=20.0, rint=15e-3):
    """The pitted-helical-gear paper's Table 1: 34/52, E 200 GPa, ν 0.3, inner radius 15 mm (angles in degrees; traced
    values allowed)."""
    return GearPair((34, 52), mn, jnp.radians(an), b, jnp.radians(beta), young=2e11,
                    bore_radius=jnp.stack([rint, rint]) if not isinstance(rint, float) else rint)


call = eqx.filter_jit(lambda m, t: m(t))  # one compilation per mesh structure (slices, options, fault types)
mean16 = eqx.filter_jit(lambda m: m.mean(16))
N_SLICES = 12
THETA = (np.arange(64) + 0.5) * 2 * math.pi / 34 / 64  # one mesh pitch of the 34-tooth pinion


# ---- geometry -------------------------------------------------------------------------------------------
def test_seed_total_contact_ratio():
    p = seed_pair()
    assert round(float(p.total_contact_ratio), 4) == 2.1321
    assert float(p.overlap_ratio) < float(p.transverse_contact_ratio)


@pytest.mark.parametrize("b, beta", [(12e-3, 15.0), (60e-3, 30.0)], ids=["eps_beta<eps_alpha", "eps_beta>eps_alpha"])
def test_contact_line_length_matches_slice_count(b, beta):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = seed_pair(b=b, beta=beta)
    eb, ea = float(p.overlap_ratio), float(p.transverse_contact_ratio)
    assert (eb < ea) == (beta == 15.0)
    m = 4000  # slices: count in contact × slice width → Δz (first order in 1/m)
    mesh = MeshStiffness(p, n_slices=m)
    start, end = (float(v) for v in p.contact_window)
    offsets = np.asarray(mesh.slice_offsets)
    theta_loc = np.linspace(start - 0.05, end + offsets[-1] + 0.05, 701)
    local = theta_loc[:, None] - offsets
    counted = ((local >= start) & (local < end)).sum(-1) * b / m / math.cos(float(p.base_helix_angle))
    closed = np.asarray(contact_line_length(p, theta_loc))
    np.testing.assert_allclose(closed, counted, atol=2.01 * b / m)
    # plateau of the right regime: b / cos β_b, or g_α / sin β_b when ε_β ≥ ε_α
    bb = float(p.base_helix_angle)
    plateau = b / math.cos(bb) if eb <= ea else float(p.path_of_contact) / math.sin(bb)
    assert closed.max() == pytest.approx(plateau, rel=1e-12)
    # the total over the cycle averages ε_α b / cos β_b; a pair lasts ε_γ pitches
    theta = (np.arange(4096) + 0.5) * float(p.pitch_angle[0]) / 4096
    total = np.asarray(total_contact_line_length(p, theta, max_pairs=8))
    assert total.mean() == pytest.approx(ea * b / math.cos(bb), rel=1e-3)
    span = (end - start) + b * math.tan(bb) / float(p.base_radius[0])
    assert span / float(p.pitch_angle[0]) == pytest.approx(float(p.total_contact_ratio), rel=1e-12)


def test_spur_contact_line_is_the_face():
    p = seed_pair(beta=0.0)
    start, end = (float(v) for v in p.contact_window)
    L = np.asarray(contact_line_length(p, np.array([start - 1e-3, start, 0.5 * (start + end), end])))
    np.testing.assert_array_equal(L, [0.0, 12e-3, 12e-3, 0.0])


# ---- slicing ----------------------------------------------------------------------------------------------
def test_zero_helix_slicing_equals_spur():
    p = seed_pair(beta=0.0)
    F = TORQUE / float(p.base_radius[0])
    for opts in ({}, {"hertz": "load", "load": F}):
        spur = call(MeshStiffness(p, **opts), THETA)
        sliced = call(MeshStiffness(p, n_slices=N_SLICES, **opts), THETA)
        np.testing.assert_allclose(sliced, spur, rtol=1e-9)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_slices_converge_to_the_face_integral():
    # m → ∞: k(θ) = Σ_pairs ∫₀^b k'(θ_loc − z tan β_b / r_b1) dz with k' the stiffness per unit face width (every
    # compliance of the plain model ∝ 1/width); Gauss–Legendre in z between the contact edges (k' is smooth there).
    # The slices are the midpoint rule of this integral, first order because a slice enters contact whole.
    p = seed_pair()
    one = MeshStiffness(p)
    start, end = (float(v) for v in p.contact_window)
    rate = math.tan(float(p.base_helix_angle)) / float(p.base_radius[0])  # rad per m of face
    theta_loc, _ = (np.asarray(v) for v in one.candidates(THETA))  # (64, P)
    z_lo = np.clip((theta_loc - end) / rate, 0.0, 12e-3)
    z_hi = np.clip((theta_loc - start) / rate, 0.0, 12e-3)
    x, w = np.polynomial.legendre.leggauss(16)
    z = z_lo[..., None] + 0.5 * (z_hi - z_lo)[..., None] * (x + 1)
    per_width = eqx.filter_jit(lambda m, t: m.components(t, 1.0).stiffness)(one, theta_loc[..., None] - z * rate)
    limit = (0.5 * (z_hi - z_lo)[..., None] * w * np.asarray(per_width)).sum((-1, -2))
    err = {m: np.asarray(call(MeshStiffness(p, n_slices=m), THETA)) / limit - 1 for m in (N_SLICES, 4 * N_SLICES)}
    rms = {m: float(np.sqrt(np.mean(e**2))) for m, e in err.items()}
    assert rms[48] < 0.4 * rms[12] and rms[48] < 6e-3  # ~1/m
    assert np.max(np.abs(err[48])) < 2e-2
    # the exact mean does not depend on the slicing and equals the mean of the face integral
    means = [float(mean16(MeshStiffness(p, n_slices=m))) for m in (1, N_SLICES)]
    assert means[1] == pytest.approx(means[0], rel=1e-12)
    assert float(limit.mean()) == pytest.approx(means[0], rel=1e-4)  # 64-point grid mean of a kinked curve


# ---- load-dependent Hertz, foundation coupling, direction ------------------------------------------------------
def test_load_dependent_hertz_formula_and_units():
    # SI: Pa^0.9 m^0.8 N^0.1 = N/m; doubling E multiplies by 2^0.9, the load by 2^0.1
    k = float(load_dependent_hertz_stiffness(2e11, 0.012, 3000.0))
    assert k == pytest.approx((2e11) ** 0.9 * 0.012**0.8 * 3000.0**0.1 / 1.275, rel=1e-14)
    assert float(load_dependent_hertz_stiffness(4e11, 0.012, 3000.0)) / k == pytest.approx(2**0.9, rel=1e-13)
    # much softer than the load-independent π E L / 4(1 − ν²) at the paper's load (documented ratio 0.36)
    ratio = (float(load_dependent_hertz_stiffness(2e11, 0.012, TORQUE / 0.032939))
             * float(hertz_compliance(2e11, 0.3, 0.012)))
    assert ratio == pytest.approx(0.364, abs=2e-3)


def test_load_sharing_fixed_point_and_coupling_closed_form():
    rng = np.random.default_rng(1)
    shape = (3, 2, 5)  # positions, pairs, slices
    rest = rng.uniform(2e-9, 4e-9, shape)
    found = rest * rng.uniform(0.2, 0.4, shape)
    touching = rng.uniform(size=shape) > 0.2
    width = 2e-3
    left = np.where(rng.uniform(size=shape) > 0.8, 0.5 * width, width)
    kw = dict(coupling=0.4, n_slices=5, load=3000.0, young=2e11, base_helix_angle=0.25)
    k = np.asarray(slice_stiffness(rest, found, 1e-9, width, left, touching, hertz="constant", **kw))
    # independent check: solve the linear system δ = c_s F_s + g_s (F − F_P), Σ F_s = F for every position
    for i in range(shape[0]):
        c = (rest + 1e-9 * width / left)[i]
        on = touching[i].ravel()
        g = (0.4 * found[i] / 5).ravel()
        n = on.sum()
        idx = np.flatnonzero(on)
        pair = np.repeat(np.arange(2), 5)[idx]
        A = np.zeros((n + 1, n + 1))
        rhs = np.zeros(n + 1)
        for r, s in enumerate(idx):  # c_s F_s + g_s (F − Σ_{P} F) − δ = 0 with F = 3000
            A[r, r] += c.ravel()[s]
            A[r, :n] -= g[s] * (pair == pair[r])
            A[r, n] = -1.0
            rhs[r] = -g[s] * 3000.0
        A[n, :n] = 1.0
        rhs[n] = 3000.0
        sol = np.linalg.solve(A, rhs)
        np.testing.assert_allclose(k[i].ravel()[idx], sol[:n] / sol[n], rtol=1e-10)
        assert np.all(k[i].ravel()[~on] == 0)
    # load-dependent: the loads F k/Σk sum to F and the slice compliance uses the Hertz law at those loads
    kl = np.asarray(slice_stiffness(rest, found, 1e-9, width, left, touching, hertz="load", **kw))
    assert np.all(kl.sum((-1, -2)) > 0) and np.all(kl[~touching] == 0)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_helical_options_on_the_seed_pair():
    p = seed_pair()
    F = TORQUE / float(p.base_radius[0])
    theta = THETA
    base = np.asarray(call(MeshStiffness(p, n_slices=N_SLICES), theta))
    load = np.asarray(call(MeshStiffness(p, n_slices=N_SLICES, hertz="load", load=F), theta))
    mesh = MeshStiffness(p, n_slices=N_SLICES, hertz="load", load=F, foundation_coupling=0.3)
    coupled = np.asarray(call(mesh, theta))
    assert 0.8 < load.mean() / base.mean() < 0.95  # documented: −12 %
    assert np.all(coupled < load)  # C_f* ≥ 1 in multi-tooth contact
    normal = MeshStiffness(p, n_slices=N_SLICES, direction="normal")
    assert float(normal.direction_factor) == pytest.approx(1 / math.cos(float(p.base_helix_angle)) ** 2, rel=1e-15)
    # the dynamics' table applies the same options
    np.testing.assert_allclose(call(tabulate(mesh, 65), theta), coupled, rtol=1e-5)


# ---- the paper's Table 2 trends ---------------------------------------------------------------------------------
def _stats(mn, beta, b, an, rint, per_pitch=32):
    p = GearPair((34, 52), mn, jnp.radians(an), b, jnp.radians(beta), young=2e11, bore_radius=jnp.stack([rint, rint]))
    mesh = MeshStiffness(p, n_slices=12, max_pairs=4, hertz="load", load=TORQUE / p.base_radius[0])
    theta = (jnp.arange(per_pitch) + 0.5) * p.pitch_angle[0] / per_pitch
    _, kp = mesh.pair_stiffnesses(theta)  # (positions, pairs)
    k = kp.sum(-1)
    return jnp.stack([kp.max(), k.mean(), k.max()])  # single-tooth (peak pair), mean and peak mesh stiffness


BASE = dict(mn=2e-3, beta=15.0, b=12e-3, an=20.0, rint=15e-3)
SWEEPS = {"mn": (2e-3, 4e-3, 6e-3), "beta": (10.0, 15.0, 20.0), "b": (10e-3, 20e-3, 30e-3), "an": (15.0, 20.0, 25.0),
          "rint": (10e-3, 13e-3, 16e-3)}


@pytest.fixture(scope="module")
def table2():
    cases = [dict(BASE, **{k: v}) for k, vals in SWEEPS.items() for v in vals]
    arr = {k: jnp.asarray([c[k] for c in cases]) for k in BASE}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = np.asarray(jax.jit(jax.vmap(lambda a: _stats(**a)))(arr))
    return {k: out[3 * i : 3 * i + 3] for i, k in enumerate(SWEEPS)}


def test_table2_trends(table2):
    single = lambda k, j: table2[k][:, j]
    inc = lambda x: np.all(np.diff(x) > 0)
    dec = lambda x: np.all(np.diff(x) < 0)
    # module ↑: single-tooth and total ↓
    assert dec(single("mn", 0)) and dec(single("mn", 1))
    # helix angle ↑: single-tooth ↓ slightly (< 1 % per 5°), total nearly unchanged (< 4 % per 5°)
    s, t = single("beta", 0), single("beta", 1)
    assert dec(s) and np.all(np.abs(np.diff(s) / s[:-1]) < 0.01) and np.all(np.abs(np.diff(t) / t[:-1]) < 0.04)
    # face width ↑: both ↑ significantly (more than in proportion to ε_γ alone: ×2.9 for b ×3)
    assert inc(single("b", 0)) and inc(single("b", 1)) and single("b", 1)[-1] / single("b", 1)[0] > 2.5
    # pressure angle ↑: single-tooth ↑ and the peak mesh stiffness ↑ (the mean falls ~3 % per 5°: docs/helical.md)
    assert inc(single("an", 0)) and inc(single("an", 2))
    # inner radius ↑ (10, 13, 16 mm; Sainsot's fit): both ↑
    assert inc(single("rint", 0)) and inc(single("rint", 1))


# ---- pits on helical teeth -------------------------------------------------------------------------------------------
def _active(p):
    g = ToothGeometry.of(p, 0)
    sap, tip = (float(v) for v in g.active_heights)
    return sap, tip


def test_seed_special_ellipsoid_pits():
    p = seed_pair()
    sap, tip = _active(p)
    span, mid = (tip - sap) * (1 - 1e-6), 0.5 * (sap + tip)
    # the angles over which pinion tooth 0 is in mesh (any slice), 64 of them as everywhere in this file
    start, end = (float(v) for v in p.contact_window)
    theta = np.linspace(start, end + 12e-3 * math.tan(float(p.base_helix_angle)) / float(p.base_radius[0]), 64)
    kmin = [float(call(MeshStiffness(p, n_slices=N_SLICES), theta).min())]
    for length in (4e-3, 8e-3):  # the paper's "length" along the contact line = jgear's width; the pit spans the flank
        pit = EllipsoidPit("pinion", 0, mid, 6e-3, span, length, 0.3e-3)
        kmin.append(float(call(MeshStiffness(p, n_slices=N_SLICES, faults=(pit,)), theta).min()))
    assert kmin[0] > kmin[1] > kmin[2]
    assert (kmin[1] - kmin[2]) / kmin[1] > 0.158  # seed: 15.8 % apart; jgear's lost contact gives more (docs)


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
def test_general_and_irregular_pits_and_pit_outside_face():
    p = seed_pair()
    sap, tip = _active(p)
    mid = 0.5 * (sap + tip)
    healthy = MeshStiffness(p, n_slices=N_SLICES)
    general = MeshStiffness(p, n_slices=N_SLICES,
                            faults=(EllipsoidPit("pinion", 0, mid, 6e-3, 2.5e-3, 4e-3, 0.2e-3, math.radians(10)),))
    # irregular boundary: z = a(u), b(u) polynomials (m) from u = sap to u = tip − 0.3 mm, constant depth
    u0, u1 = sap + 0.2e-3, tip - 0.3e-3
    irregular = MeshStiffness(p, n_slices=N_SLICES,
                              faults=(IrregularPit("pinion", 0, [0.5, 4.1e-3 - 0.5 * u0], [-0.3, 8e-3 + 0.3 * u0],
                                                   0.2e-3, u0, u1),))
    k0, kg, ki = (float(mean16(m)) for m in (healthy, general, irregular))
    assert kg < k0 and ki < k0
    with pytest.raises(CaseError, match=r"fault.width: .* must lie in \[0, 0.012\] m"):
        MeshStiffness(p, n_slices=N_SLICES, faults=(EllipsoidPit("pinion", 0, mid, 10e-3, 2e-3, 6e-3, 0.2e-3),))


@pytest.mark.slow  # moved to the second tier to keep the default pytest under 10 minutes (2 cores)
# ---- gradients ----------------------------------------------------------------------------------------------------
def test_gradients_match_central_differences():
    sap, tip = _active(seed_pair())
    mid = 0.5 * (sap + tip)

    def mean_beta(beta):
        return MeshStiffness(seed_pair(beta=beta, rint=jnp.asarray(15e-3)), n_slices=N_SLICES, max_pairs=4).mean(16)

    def mean_pit(length):  # pit across the face [6 − l/2, 6 + l/2] mm (off the slice boundaries: no kink there)
        pit = EllipsoidPit("pinion", 0, mid, 6e-3, 2.5e-3, length, 0.2e-3)
        return MeshStiffness(seed_pair(), n_slices=N_SLICES, faults=(pit,)).mean(16)

    for f, x, h in ((mean_beta, 15.0, 1e-3), (mean_pit, 4.5e-3, 1e-6)):
        vg = jax.jit(jax.value_and_grad(f))  # one compilation gives the gradient and the values for the differences
        g = float(vg(x)[1])
        fd = (float(vg(x + h)[0]) - float(vg(x - h)[0])) / (2 * h)
        assert g == pytest.approx(fd, rel=1e-5)
        assert abs(fd) > 0


# ---- compound gear–shaft stiffness (the paper's Tables 4–5) ----------------------------------------------------
def compound_pair(z, mn):
    return GearPair(z, mn, math.radians(20), 45e-3, young=2e11, bore_radius=(25e-3, 30e-3))


def test_compound_stiffness_tables_4_5():
    G = 2e11 / (2 * 1.3)
    k1 = float(shaft_torsional_stiffness(G, 0.050, 0.070))
    k2 = float(shaft_torsional_stiffness(G, 0.060, 0.085))
    assert k1 == pytest.approx(G * math.pi * 0.05**4 / 32 / 0.07, rel=1e-14)
    totals = []
    for z, mn in (((40, 60), 2.5e-3), ((20, 30), 5e-3)):
        p = compound_pair(z, mn)
        kn = float(torsional_mesh_stiffness(p.base_radius[0], MeshStiffness(p).mean()))
        i = z[1] / z[0]
        k = float(compound_stiffness(k1, kn, k2, i))
        t1, tpg, t2, total = (float(v) for v in twist_angles(100.0, k1, kn, k2, i))
        assert total == pytest.approx(100.0 / k, rel=1e-13)  # θ_total = T / k_total
        assert k < min(k1, kn, k2 / i**2)
        totals.append(k)
    # both pairs have a 100 mm pinion pitch diameter (same r_b1); the values are listed in docs/helical.md
    assert totals[0] == pytest.approx(totals[1], rel=0.05)
    # the lever–laser relations: T = F L, θ = atan(ΔL/L) ≈ ΔL/L, the paper's θ_total and the mesh-including variant
    assert float(lever_torque(200.0, 0.5)) == 100.0
    assert float(laser_angle(1e-3, 2.0)) == pytest.approx(5e-4, rel=1e-7)
    th, k = measured_compound_stiffness(100.0, 4e-4, 1e-4, 5e-5, 0.0, 1.5)
    assert float(th) == pytest.approx(3e-4 + 7.5e-5) and float(k) == pytest.approx(100.0 / float(th))
    th_m, _ = measured_compound_stiffness(100.0, 4e-4, 1e-4, 5e-5, 0.0, 1.5, include_mesh=True)
    assert float(th_m) == pytest.approx(4e-4)


# ---- bad input -------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("beta", [-1.0, 45.0, 50.0])
def test_helix_angle_bound(beta):
    with pytest.raises(GeometryError, match=r"pair.helix_angle_deg: must lie in \[0, 45\) degrees"):
        GearPair((34, 52), 2e-3, math.radians(20), 12e-3, math.radians(beta))


@pytest.mark.parametrize("n", [0, -3, 2.5])
def test_slice_count_bound(n):
    with pytest.raises(GeometryError, match=r"MeshStiffness.n_slices: must be an integer >= 1"):
        MeshStiffness(seed_pair(), n_slices=n)


def test_option_errors():
    p = seed_pair()
    with pytest.raises(CaseError, match="hertz='load' needs the load"):
        MeshStiffness(p, hertz="load")
    with pytest.raises(CaseError, match="MeshStiffness.hertz"):
        MeshStiffness(p, hertz="palmgren")
    with pytest.raises(GeometryError, match=r"foundation_coupling: must lie in \[0, 1\)"):
        MeshStiffness(p, foundation_coupling=1.0)
