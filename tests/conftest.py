import math

import jax
import pytest

import jgear  # noqa: F401  (float64)

jax.config.update("jax_numpy_rank_promotion", "allow")


@pytest.fixture
def pair_23_84():
    return jgear.GearPair((23, 84), 2e-3, math.radians(20.0), 0.02, bore_radius=(0.008, 0.030))
