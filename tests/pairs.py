"""Shared test geometry (imported by conftest.py's fixtures and by tests that need a variant)."""

import math

import jgear


def make_pair_23_84(**changes):
    """The 23/84 spur pair of the cylindrical-gear fault study (m = 2 mm, 20°, b = 20 mm, bores 8/30 mm), with
    ``changes`` to its keyword arguments."""
    kw = {"pressure_angle": math.radians(20.0), "face_width": 0.02, "bore_radius": (0.008, 0.030), **changes}
    return jgear.GearPair((23, 84), 2e-3, **kw)
