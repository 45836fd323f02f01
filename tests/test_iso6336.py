"""ISO 6336-1 method B against the ISO/TR 6336-30 example, and the energy method beside ISO and ROSS."""

import math

import pytest

from jgear import GearPair
from jgear.stiffness import MeshStiffness, iso6336_stiffness


def test_iso_tr_6336_30_example():
    # m_n 8 mm, z 17/103, b 100 mm, x 0.145/0, β 15.8°, rack D (h_fP = 1.4 m_n); reference column of the example.
    p = GearPair((17, 103), 8e-3, math.radians(20), 0.1, math.radians(15.8), (0.145, 0.0), bore_radius=(0.02, 0.2))
    # the example's c_γα implies ε_α = 1.5491 (its tip diameters are not in our sources; ours gives 1.5479)
    r = iso6336_stiffness(p, rack_dedendum_coeff=1.4, transverse_contact_ratio=1.549095)
    assert float(r.normal_teeth[0]) == pytest.approx(18.905, abs=5e-4)
    assert float(r.normal_teeth[1]) == pytest.approx(114.543, abs=5e-4)
    assert float(r.theoretical_single) == pytest.approx(17.85584, rel=5e-6)
    assert float(r.single) == pytest.approx(12.37047, rel=5e-6)
    assert float(r.mesh_alpha) == pytest.approx(17.46485, rel=5e-6)
    assert float(r.mesh_beta) == pytest.approx(14.84512, rel=5e-6)
    assert float(p.transverse_contact_ratio) == pytest.approx(1.5491, rel=2e-3)


# Energy-method mean against ISO c_γα·b (±20 %); values reported in README.
@pytest.mark.parametrize("teeth, m", [((23, 84), 2e-3), ((30, 60), 3e-3), ((20, 40), 3e-3), ((50, 50), 2e-3)])
def test_energy_mean_within_20_percent_of_iso(teeth, m):
    p = GearPair(teeth, m, math.radians(20), 0.02)
    ratio = float(MeshStiffness(p).mean()) / float(iso6336_stiffness(p).mesh_stiffness)
    assert 0.8 <= ratio <= 1.2, ratio


# ROSS (ross-rotordynamics GearElementTVMS/Mesh) means: 3.88e8 (23/84 m2 b20) and
# 3.92e8 N/m (30/60 m3 b20); the benchmark recomputes ROSS live. Differences: ROSS integrates the trochoid fillet
# instead of the constant-thickness root segment, uses the radial u_f and Ma's θ_f (see README).
@pytest.mark.parametrize("teeth, m, ross_mean", [((23, 84), 2e-3, 3.88e8), ((30, 60), 3e-3, 3.92e8)])
def test_energy_mean_within_15_percent_of_ross(teeth, m, ross_mean):
    p = GearPair(teeth, m, math.radians(20), 0.02)
    assert abs(float(MeshStiffness(p).mean()) / ross_mean - 1) <= 0.15
