"""The differentiable-layer example (its own file: pytest-xdist schedules per file, and this is one of the
longest)."""

from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.slow  # end-to-end, minutes: the second tier (pytest -m slow)
def test_crack_depth_is_recovered_through_the_differentiable_chain():
    """jgear as a differentiable layer. The back-propagated derivative of the sideband misfit matches a
    central difference, and Levenberg–Marquardt through the solver recovers a 1.7 mm crack from a 30 dB record
    (0.2 s at 3600 rpm, oversampling 4, here; the example runs 0.3 s at 3000 rpm)."""
    import sys

    import jax

    sys.path.insert(0, str(EXAMPLES))
    from crack_depth_from_signal import check_gradient, layer, recover

    kw = dict(rpm=3600.0, duration=0.2, oversampling=4)
    measured = jax.jit(layer(snr_db=30.0, seed=7, **kw))(1.7e-3)
    f = layer(**kw)
    rev, fd = check_gradient(measured, f, 1.2e-3)
    assert rev == pytest.approx(fd, rel=1e-3)
    depth, noise, steps, result = recover(measured, f, 1.2e-3)
    assert result == 0 and noise > 0
    assert depth == pytest.approx(1.7e-3, rel=0.02)
