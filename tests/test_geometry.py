"""Geometry: contact ratios (published and closed-form), the generated profile, input checks."""

import math
import warnings

import jax.numpy as jnp
import numpy as np
import pytest

from jgear import GearPair, GeometryError, SainsotRangeWarning
from jgear.geometry import _pair as pair_module
from jgear.geometry import fillet_profile, inverse_involute, involute, tooth_profile


def helical(z=(34, 52), mn=2e-3, b=12e-3, an=20.0, beta=15.0):
    return GearPair(z, mn, math.radians(an), b, math.radians(beta))


def test_spur_contact_ratio_23_84(pair_23_84):
    assert round(float(pair_23_84.transverse_contact_ratio), 3) == 1.712


# The pitted-helical-gear paper's Table 1/2 pair and its stated contact ratio (ε_γ to 4 decimals; ε_α, ε_β of the base
# case).
@pytest.mark.parametrize(
    "kwargs, eps",
    [
        ({}, 2.1321),
        ({"mn": 6e-3}, 1.8026),
        ({"b": 10e-3}, 2.0497),
        ({"b": 30e-3}, 2.8736),
        ({"an": 15.0}, 2.4288),
        ({"an": 25.0}, 1.9379),
    ],
)
def test_helical_total_contact_ratio(kwargs, eps):
    assert round(float(helical(**kwargs).total_contact_ratio), 4) == eps


def test_helical_base_case_parts():
    p = helical()
    assert round(float(p.transverse_contact_ratio), 4) == 1.6378
    assert round(float(p.overlap_ratio), 4) == 0.4943


def test_involute_roundtrip():
    a = np.radians(np.linspace(5.0, 60.0, 101))
    np.testing.assert_allclose(inverse_involute(involute(a)), a, rtol=0, atol=1e-13)


def test_path_of_contact_closed_forms(pair_23_84):
    p = pair_23_84
    # path of contact = ε_α p_bt; the contact window spans the same length on the pinion base circle
    start, end = (float(v) for v in p.contact_window)
    assert (end - start) * float(p.base_radius[0]) == pytest.approx(float(p.path_of_contact), rel=1e-13)
    # standard centre distance for x1 + x2 = 0, SAP between base and pitch circle
    assert float(p.centre_distance) == pytest.approx(0.5 * 2e-3 * 107, rel=1e-14)
    sap = np.asarray(p.active_profile_start_radius)
    assert np.all(sap > np.asarray(p.base_radius)) and np.all(sap < np.asarray(p.pitch_radius))
    # the pinion contact angle at the pitch point is α_w − α₂... i.e. tan α − α₂ on both members
    a1 = np.asarray(p.contact_angle(0.0))
    np.testing.assert_allclose(a1, math.tan(math.radians(20)) - np.asarray(p.half_tooth_angle_base), rtol=1e-14)
    assert float(p.mesh_frequency(1500 * 2 * math.pi / 60)) == pytest.approx(23 * 25.0)


def test_profile_shift_working_centre_distance():
    # ISO/TR 6336-30 example: x = 0.145 / 0 gives a_w = 500 mm (to 0.01 mm)
    p = GearPair((17, 103), 8e-3, math.radians(20), 0.1, math.radians(15.8), (0.145, 0.0), bore_radius=(0.02, 0.2))
    assert float(p.centre_distance) == pytest.approx(0.5, abs=1e-5)


@pytest.mark.parametrize("teeth", [(17, 40), (23, 84), (50, 50), (100, 120)])
def test_fillet_profile_meets_root_circle_and_involute(teeth):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = GearPair(teeth, 2e-3, math.radians(20), 0.02)
    for m in (0, 1):
        x, y = fillet_profile(p, m, 200)
        r = np.hypot(x, y)
        # starts on the root circle at the closed-form root angle θ_f
        assert r[0] == pytest.approx(float(p.root_radius[m]), rel=1e-12)
        assert math.atan2(y[0], x[0]) == pytest.approx(float(p.root_fillet_angle[m]), rel=1e-10)
        # ends on the involute (same half-thickness angle at the same radius): C0 continuity of the profile
        rb = float(p.base_radius[m])
        half_inv = float(p.half_tooth_angle_base[m]) - float(involute(math.acos(min(rb / r[-1], 1.0))))
        assert math.atan2(y[-1], x[-1]) == pytest.approx(half_inv, abs=1e-8)
        assert r[-1] >= rb * (1 - 1e-6)
        # whole profile: radius grows monotonically root to tip
        X, Y = tooth_profile(p, m)
        assert np.all(np.diff(np.hypot(X, Y)) >= -1e-12)


def test_root_angle_is_not_mas_closed_form():
    # Ma et al.'s θ_f = [π/2 + 2 tan α (h_a* − ρ*) + 2ρ*/cos α]/z differs from the generated fillet by 2 c* tan α / z
    p = GearPair((20, 40), 3e-3, math.radians(20), 0.02)
    a, rho = math.radians(20), float(p.tip_radius_coeff)
    ma = (math.pi / 2 + 2 * math.tan(a) * (1 - rho) + 2 * rho / math.cos(a)) / 20
    assert float(p.root_fillet_angle[0]) - ma == pytest.approx(2 * 0.25 * math.tan(a) / 20, rel=1e-12)


def bad(**kw):
    base = dict(teeth=(23, 84), module=2e-3, pressure_angle=math.radians(20), face_width=0.02,
                bore_radius=(0.008, 0.03))
    base.update(kw)
    return base


@pytest.mark.parametrize(
    "kw, key, bound",
    [
        ({"module": 0.0}, "pair.module", "> 0"),
        ({"module": -1e-3}, "pair.module", "> 0"),
        ({"face_width": 0.0}, "pair.face_width", "> 0"),
        ({"teeth": (0, 84)}, "pair.teeth", ">= 5"),
        ({"teeth": (-3, 84)}, "pair.teeth", ">= 5"),
        ({"teeth": (23.5, 84)}, "pair.teeth", "integers"),
        ({"pressure_angle": math.radians(9.0)}, "pair.pressure_angle_deg", "(10, 35)"),
        ({"pressure_angle": math.radians(36.0)}, "pair.pressure_angle_deg", "(10, 35)"),
        ({"teeth": (10, 84), "bore_radius": (0.003, 0.03)}, "pair.profile_shift", ">="),
        ({"bore_radius": (0.0206, 0.03)}, "pair.bore_radius", "root radius"),
        ({"addendum_coeff": 0.4, "bore_radius": (0.008, 0.03)}, "contact ratio", ">= 1"),
    ],
)
def test_bad_geometry_names_key_and_bound(kw, key, bound):
    with pytest.raises(GeometryError) as e:
        GearPair(**bad(**kw))
    assert key in str(e.value) and bound in str(e.value)


def test_undercut_needs_profile_shift():
    with pytest.raises(GeometryError, match="undercut"):
        GearPair(**bad(teeth=(12, 40), bore_radius=(0.004, 0.01)))
    GearPair(**bad(teeth=(12, 40), bore_radius=(0.004, 0.01), profile_shift=(0.35, -0.35)))


def test_sainsot_range_warns_once(monkeypatch):
    monkeypatch.setattr(pair_module, "_warned", set())
    with pytest.warns(SainsotRangeWarning, match=r"1.4 <= r_f/r_int <= 7"):
        GearPair(**bad(bore_radius=(0.002, 0.03)))
    with warnings.catch_warnings():
        warnings.simplefilter("error", SainsotRangeWarning)
        GearPair(**bad(bore_radius=(0.002, 0.03)))  # second time: silent


def test_pair_is_a_pytree_of_leaves(pair_23_84):
    import jax

    leaves = jax.tree_util.tree_leaves(pair_23_84)
    assert all(jnp.asarray(v).dtype == jnp.float64 for v in leaves)
    assert pair_23_84.teeth == (23, 84)
