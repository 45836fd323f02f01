"""The learning-pipeline examples of issue #5 (their own file, so that pytest-xdist's per-file scheduling puts them on
a different worker from the other examples)."""

from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_fault_learning_names_the_kind_and_regresses_the_severity_on_held_out_severities(tmp_path):
    """Issue #5: the database example at reduced size (16 Latin-hypercube cases per kind, oversampling 4): the
    classifier names healthy / crack / pitting / tip profile error on held-out severity bands and the crack depth
    regression has R² ≥ 0.9. The full-size run (48 per kind, ``python examples/fault_learning.py``) is in the note."""
    import sys

    sys.path.insert(0, str(EXAMPLES))
    from fault_learning import build_database, learn

    ds, spec = build_database(tmp_path / "db.zarr", samples=16, oversampling=4, progress=False)
    assert ds.attrs["oversampling"] == 4 and ds.sizes["case"] == 64
    res = learn(ds, spec)
    assert res["n_test"] >= 12
    assert res["accuracy"] >= 0.95, res
    assert res["r2"]["crack"] >= 0.9, res


def test_crack_depth_is_recovered_through_the_differentiable_chain():
    """Issue #5: jgear as a differentiable layer. The back-propagated derivative of the sideband misfit matches a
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
