"""The differentiable-layer example (its own file: pytest-xdist schedules per file, and this is one of the
longest)."""

import math
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.slow  # end-to-end, minutes: the second tier (pytest -m slow)
def test_crack_depth_is_recovered_through_the_differentiable_chain():
    """jgear as a differentiable layer. The back-propagated derivative of the sideband misfit matches a
    central difference, and Levenberg–Marquardt through the solver recovers a 1.7 mm crack from a 30 dB record
    (0.2 s at 3600 rpm, oversampling 4, here; the example runs 0.3 s at 3000 rpm) to within three standard
    deviations of what the record determines (σ from the fit's own Jacobian and residual, Cramér–Rao), and the record
    must determine it to better than 6 % (1σ). With the FE-checked root crack model σ = 0.078 mm (4.6 %) and the
    estimate 1.740 mm (+0.5σ); a fixed 2 % bound, tighter than 1σ, held by chance with the section model."""
    import sys

    import jax
    import jax.numpy as jnp
    import numpy as np

    sys.path.insert(0, str(EXAMPLES))
    from crack_depth_from_signal import check_gradient, layer, recover, residual_fn

    kw = dict(rpm=3600.0, duration=0.2, oversampling=4)
    measured = jax.jit(layer(snr_db=30.0, seed=7, **kw))(1.7e-3)
    f = layer(**kw)
    rev, fd = check_gradient(measured, f, 1.2e-3)
    assert rev == pytest.approx(fd, rel=1e-3)
    depth, noise, steps, result = recover(measured, f, 1.2e-3)
    assert result == 0 and noise > 0
    r = residual_fn(measured, f)
    p = jnp.array([depth * 1e3, np.log10(noise)])  # the residual's parameters: depth (mm), log10 N
    res, jac = np.asarray(r(p)), np.asarray(jax.jacfwd(r)(p))
    sigma = 1e-3 * math.sqrt((res @ res) / (res.size - 2) * np.linalg.inv(jac.T @ jac)[0, 0])  # m
    assert sigma < 0.06 * 1.7e-3
    assert abs(depth - 1.7e-3) < 3.0 * sigma
