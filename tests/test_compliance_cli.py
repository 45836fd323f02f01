"""``jgear compliance``: the CSV contract of design.md ("Single-tooth compliance"), the components against independent
quadrature and the Sainsot formula, the case's crack on its tooth (and only there), the mouth key, bad input."""

import csv
import math

import numpy as np
import pytest
from reference_fault_quad import tooth_compliance_ref
from reference_quad import contact_zone, tooth_parts

from jgear.case import example_case_path, load_case
from jgear.cli import main
from jgear.faults import RootCrack, ToothGeometry

GOOD = example_case_path().read_text()
COLUMNS = ["load_radius", "roll_angle_deg", "load_angle_deg", "bending", "shear", "axial", "foundation", "hertz",
           "contact_zone", "tooth_compliance"]
# Sainsot, Velex & Duverger (2004) coefficients (their fillet-foundation table), rows L*, M*, P*, Q*
SAINSOT = [[-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
           [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
           [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
           [-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904]]


SECTION = '"section"'


def crack(depth, tooth=3, **extra):
    keys = "".join(f"{k} = {v}\n" for k, v in extra.items())
    return f'\n[[fault]]\nkind = "crack"\nmember = "pinion"\ntooth = {tooth}\ndepth = {depth}\n{keys}'


def run(tmp_path, text, *extra, name="c.csv"):
    case = tmp_path / "case.toml"
    case.write_text(text)
    out = tmp_path / name
    code = main(["compliance", str(case), "--out", str(out), *extra])
    return code, out


def read(out):
    lines = [ln for ln in out.read_text().splitlines() if not ln.startswith("#")]
    rows = list(csv.DictReader(lines))
    return list(rows[0]), {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def _sainsot(pair, m, a1):
    h, tf = float(pair.root_radius[m] / pair.bore_radius[m]), float(pair.root_fillet_angle[m])
    L, M, P, Q = (c[0] / tf**2 + c[1] * h**2 + c[2] * h / tf + c[3] / tf + c[4] * h + c[5] for c in SAINSOT)
    rb, rf, a2 = (float(v[m]) for v in (pair.base_radius, pair.root_radius, pair.half_tooth_angle_base))
    xc, hc = rb * (math.cos(a1) + (a1 + a2) * math.sin(a1)), rb * ((a1 + a2) * math.cos(a1) - math.sin(a1))
    u = (xc - hc * math.tan(a1) - rf) / (2 * rf * tf)
    return (math.cos(a1) ** 2 / float(pair.young * pair.face_width)
            * (L * u**2 + M * u + P * (1 + Q * math.tan(a1) ** 2)))


@pytest.mark.parametrize("member", ["pinion", "gear"])
def test_csv_contract_and_healthy_components(tmp_path, member):
    code, out = run(tmp_path, GOOD, "--member", member)
    assert code == 0
    header, c = read(out)
    assert header == COLUMNS
    pair, m = load_case(example_case_path()).pair, ("pinion", "gear").index(member)
    assert len(c["load_radius"]) == 64
    assert c["load_radius"][0] == pytest.approx(float(pair.active_profile_start_radius[m]), rel=1e-9)
    assert c["load_radius"][-1] == pytest.approx(float(pair.tip_radius[m]), rel=1e-9)
    assert np.allclose(np.diff(c["roll_angle_deg"]), np.diff(c["roll_angle_deg"])[0], rtol=1e-6)
    a2 = float(pair.half_tooth_angle_base[m])
    assert np.allclose(c["roll_angle_deg"] - c["load_angle_deg"], math.degrees(a2), rtol=1e-9)
    total = c["bending"] + c["shear"] + c["axial"] + c["foundation"]
    assert np.allclose(c["tooth_compliance"], total, rtol=1e-9)
    E, nu, L = float(pair.young), float(pair.poisson), float(pair.face_width)
    assert np.allclose(c["hertz"], 4 * (1 - nu**2) / (math.pi * E * L), rtol=1e-9)
    rb, rf = float(pair.base_radius[m]), float(pair.root_radius[m])
    for i in (0, 21, 42, 63):
        a1 = math.radians(c["load_angle_deg"][i])
        ref = tooth_parts(a1, a2, rb, rf, E, nu, L)
        for key, r in zip(("bending", "shear", "axial"), ref):
            assert c[key][i] == pytest.approx(r, rel=1e-6)
        assert c["foundation"][i] == pytest.approx(_sainsot(pair, m, a1), rel=1e-9)
        # the strip between the contact and the crossing point: not in tooth_compliance, in the mesh's pair
        assert c["contact_zone"][i] == pytest.approx(contact_zone(a1, a2, rb, rf, E, nu, L), rel=1e-6, abs=1e-22)
        textbook = sum(tooth_parts(a1, a2, rb, rf, E, nu, L, from_contact=True))
        assert c["bending"][i] + c["shear"][i] + c["axial"][i] + c["contact_zone"][i] == pytest.approx(textbook,
                                                                                                     rel=1e-6)
    assert np.all(c["contact_zone"] >= 0.0) and c["contact_zone"].max() > 0.01 * c["tooth_compliance"].max()


def test_the_case_crack_on_its_tooth(tmp_path):
    """The crack's tooth by default: the default ("root") model adds the cracked root's compliance to the bending
    column only; with ``model = "section"`` the section terms follow the cracked quadrature; foundation and Hertz are
    unchanged, the compliance grows; another tooth and a zero-depth crack are healthy bit for bit."""
    assert run(tmp_path, GOOD, "--member", "pinion", name="h.csv")[0] == 0
    _, healthy = read(tmp_path / "h.csv")
    assert run(tmp_path, GOOD + crack(1e-3), "--member", "pinion", name="r.csv")[0] == 0
    _, root = read(tmp_path / "r.csv")
    for key in ("shear", "axial", "foundation", "hertz", "contact_zone", "load_radius"):
        assert np.array_equal(root[key], healthy[key]), key
    assert np.all(root["bending"] > healthy["bending"])
    assert np.allclose(root["tooth_compliance"] - healthy["tooth_compliance"], root["bending"] - healthy["bending"],
                       rtol=1e-6, atol=0)  # the CSV's digits
    assert run(tmp_path, GOOD + crack(1e-3, model='"section"'), "--member", "pinion")[0] == 0
    _, cracked = read(tmp_path / "c.csv")
    for key in ("foundation", "hertz", "load_radius"):
        assert np.array_equal(cracked[key], healthy[key])
    ratio = cracked["tooth_compliance"] / healthy["tooth_compliance"]
    assert np.all(ratio > 1.0) and ratio[-1] > ratio[0]
    pair = load_case(example_case_path()).pair
    geom = ToothGeometry.of(pair, 0)
    ref_crack = dict(depth=1e-3, angle=math.radians(45),
                     reference_thickness=float(RootCrack("pinion", 3, 1e-3).reference_thickness(geom)))
    args = [float(v[0]) for v in (pair.base_radius, pair.root_radius, pair.half_tooth_angle_base)]
    for i in (0, 30, 63):
        a1 = math.radians(cracked["load_angle_deg"][i])
        ref = tooth_compliance_ref(*args, a1, float(pair.young), float(pair.poisson), float(pair.face_width),
                                   crack=ref_crack)
        for key, r in zip(("bending", "shear", "axial"), ref):
            assert cracked[key][i] == pytest.approx(r, rel=1e-6)
    for text, extra in ((GOOD + crack(1e-3), ("--tooth", "0")), (GOOD + crack(0.0), ())):
        assert run(tmp_path, text, "--member", "pinion", *extra, name="o.csv")[0] == 0
        _, other = read(tmp_path / "o.csv")
        for key in COLUMNS:
            assert np.array_equal(other[key], healthy[key]), key


def test_crack_mouth_radius(tmp_path):
    """(Tian's section model.) A mouth on the fillet is the beam's root crack (the default, the 30° tangent point, is
    on the fillet); on the
    involute it starts at that point's height (loads crossing the centre line below it see nothing); both keys, or a
    radius off the flank, are refused."""
    pair = load_case(example_case_path()).pair
    rf = float(pair.root_radius[0])
    assert run(tmp_path, GOOD + crack(1e-3, model=SECTION), "--member", "pinion", name="d.csv")[0] == 0
    _, default = read(tmp_path / "d.csv")
    assert run(tmp_path, GOOD + crack(1e-3, mouth_radius=rf + 3e-4, model=SECTION), "--member", "pinion")[0] == 0
    _, fillet = read(tmp_path / "c.csv")
    assert np.array_equal(fillet["tooth_compliance"], default["tooth_compliance"])
    geom = ToothGeometry.of(pair, 0)
    r = 0.0225
    u = float(geom.height(geom.alpha_at_radius(r)))
    assert run(tmp_path, GOOD + crack(5e-4, mouth_radius=r, model=SECTION), "--member", "pinion", name="m.csv")[0] == 0
    assert run(tmp_path, GOOD + crack(5e-4, start_height=u, model=SECTION), "--member", "pinion", name="s.csv")[0] == 0
    _, by_mouth = read(tmp_path / "m.csv")
    _, by_height = read(tmp_path / "s.csv")
    assert np.allclose(by_mouth["tooth_compliance"], by_height["tooth_compliance"], rtol=1e-12)
    # loads whose line crosses the centre line (x_C = r_b / cos α₁, where the energies stop) below the mouth's section
    x_cross = float(pair.base_radius[0]) / np.cos(np.radians(by_mouth["load_angle_deg"]))
    below = x_cross < rf + u - 1e-8
    assert run(tmp_path, GOOD, "--member", "pinion", name="h.csv")[0] == 0
    _, healthy = read(tmp_path / "h.csv")
    assert below.sum() > 10 and np.array_equal(by_mouth["tooth_compliance"][below], healthy["tooth_compliance"][below])
    assert np.all(by_mouth["tooth_compliance"][~below] > healthy["tooth_compliance"][~below])
    for bad in (crack(1e-3, mouth_radius=0.03), crack(1e-3, mouth_radius=rf + 3e-4, start_height=0.0)):
        code, out = run(tmp_path, GOOD + bad, "--member", "pinion", name="bad.csv")
        assert code == 2 and not out.exists()


def test_bad_input(tmp_path, capsys):
    for extra in (("--member", "pinion", "--positions", "10"), ("--member", "gear", "--tooth", "84")):
        code, out = run(tmp_path, GOOD, *extra, name="bad.csv")
        assert code == 2 and not out.exists()
    assert "--tooth" in capsys.readouterr().err
